"""Weight-space interpolation of a policy and its fine-tune (WiSE-FT):
`python -m imitation.interpolate models/tracker runs/tuned --alpha 0.5 --out runs/mixed`.

Writes theta = (1 - alpha) theta_start + alpha theta_tuned for every weight of the PPO policy (actor,
critic, log std), and the same mix of the observation normalisation's running mean and variance, as
a shippable run folder (imitation.export's layout: config.json, final_model.zip, vecnormalize.pkl,
learning_curve.csv/png). The mix is the product of both trainings, so its model records their
samples together, and its learning curve is the start's followed by the tuned run's (samples and
wall time offset by the start's; the plot marks where the fine-tune begins). Wortsman et al. 2022 ("Robust fine-tuning of zero-shot models")
and model soups: a fine-tune that gains on its training distribution can lose robustness under
distribution shift, and the mix of the start point and the fine-tune keeps much of both, provided
the two share one start (one loss basin). So `tuned` must be a run trained with `--init START`
(its config records the start's model sha256), with the same observation and action definition.

config.json is the tuned run's, with an "interpolation" record: both folders, their model sha256s
and alpha. Written staged and renamed into place, so an existing --out is replaced whole or not at all.
"""

from __future__ import annotations

import argparse
import json
import pickle
import sys
from pathlib import Path

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

from cosmo.cli import cli_main
from cosmo.dataclass_cli import to_dict
from imitation.clip_source import file_sha256
from imitation.errors import ImitationError, RunFolderError
from imitation.export import save_without_optimizer, staged_policy_folder, write_joined_curve
from imitation.run_folder import RunFolder, read_run_config, trained_samples

#: EnvConfig fields that define what the policy sees and what its actions mean: they must agree.
OBSERVATION_FIELDS = ("future_frames", "action_mode", "residual_scale_rad", "physics_hz")


def mix_state_dicts(start: dict[str, torch.Tensor], tuned: dict[str, torch.Tensor], alpha: float) -> dict[str, torch.Tensor]:
    """(1 - alpha) start + alpha tuned, tensor by tensor; an error naming any key or shape that differs."""
    if set(start) != set(tuned):
        raise ImitationError(f"the policies have different parameters: only in start {sorted(set(start) - set(tuned))}, "
                             f"only in tuned {sorted(set(tuned) - set(start))}")
    mixed = {}
    for key, a in start.items():
        b = tuned[key]
        if a.shape != b.shape:
            raise ImitationError(f"parameter {key!r} has shape {tuple(a.shape)} in start and {tuple(b.shape)} in tuned")
        mixed[key] = torch.lerp(a, b, alpha) if a.is_floating_point() else b.clone()
    return mixed


def mix_obs_statistics(start: VecNormalize, tuned: VecNormalize, alpha: float) -> VecNormalize:
    """The tuned statistics with their observation running mean, variance and count mixed with start's."""
    if start.obs_rms.mean.shape != tuned.obs_rms.mean.shape:
        raise ImitationError(f"observation statistics have shape {start.obs_rms.mean.shape} in start and {tuned.obs_rms.mean.shape} in tuned")
    if start.clip_obs != tuned.clip_obs or start.epsilon != tuned.epsilon:
        raise ImitationError("the observation normalisations clip or regularise differently (clip_obs, epsilon)")
    rms = tuned.obs_rms
    rms.mean = (1.0 - alpha) * start.obs_rms.mean + alpha * rms.mean
    rms.var = (1.0 - alpha) * start.obs_rms.var + alpha * rms.var
    rms.count = (1.0 - alpha) * start.obs_rms.count + alpha * rms.count
    return tuned


def _read_stats(path: Path) -> VecNormalize:
    with open(path, "rb") as fh:
        stats = pickle.load(fh)
    if not isinstance(stats, VecNormalize):
        raise RunFolderError(f"{path} does not hold VecNormalize statistics")
    return stats


def _write_stats(stats: VecNormalize, path: Path) -> None:
    """Pickle statistics read without an env: VecNormalize.__getstate__ drops the env-derived
    attributes (class_attributes, returns) that only set_venv creates, so give it placeholders."""
    stats.class_attributes = {}
    stats.returns = np.zeros(1)
    with open(path, "wb") as fh:
        pickle.dump(stats, fh)


def interpolate_policies(start_dir: Path, tuned_dir: Path, alpha: float, out: Path) -> Path:
    """Write the WiSE-FT mix of `start_dir`'s and `tuned_dir`'s final policies to `out` (module docstring)."""
    if not (np.isfinite(alpha) and 0.0 <= alpha <= 1.0):
        raise ImitationError(f"alpha must be in [0, 1] (0: the start policy, 1: the tuned one), got {alpha}")
    start, tuned = RunFolder(Path(start_dir).resolve()), RunFolder(Path(tuned_dir).resolve())
    (start_model, start_stats), (tuned_model, tuned_stats) = start.model_files("final"), tuned.model_files("final")
    start_config, _ = read_run_config(start)
    tuned_config, tuned_info = read_run_config(tuned)
    start_sha = file_sha256(start_model)
    if tuned_info.get("init_model_sha256") != start_sha:
        raise ImitationError(
            f"{tuned.root} was not fine-tuned from {start.root} (its config records init model sha256 "
            f"{tuned_info.get('init_model_sha256')}, the start's model is {start_sha}); WiSE-FT mixes a policy with its own fine-tune"
        )
    differ = [f for f in OBSERVATION_FIELDS if getattr(start_config.env, f) != getattr(tuned_config.env, f)]
    if differ:
        raise ImitationError(f"the two runs' observations or actions differ in env {differ}")
    a, b = PPO.load(str(start_model), device="cpu"), PPO.load(str(tuned_model), device="cpu")
    if a.observation_space.shape != b.observation_space.shape or a.action_space.shape != b.action_space.shape:
        raise ImitationError("the two policies have different observation or action spaces")
    b.policy.load_state_dict(mix_state_dicts(a.policy.state_dict(), b.policy.state_dict(), alpha))
    start_samples = trained_samples(start_model)
    b.num_timesteps = start_samples + trained_samples(tuned_model)
    stats = mix_obs_statistics(_read_stats(start_stats), _read_stats(tuned_stats), alpha)
    record = json.loads(tuned.config_json.read_text())
    record["interpolation"] = {"start": str(start.root), "tuned": str(tuned.root), "alpha": alpha,
                               "start_model_sha256": start_sha, "tuned_model_sha256": file_sha256(tuned_model),
                               "start_env": to_dict(start_config.env)}
    out = Path(out).resolve()
    with staged_policy_folder(out) as staged:
        save_without_optimizer(b, staged.final_model)
        _write_stats(stats, staged.final_vecnormalize)
        staged.config_json.write_text(json.dumps(record, indent=2) + "\n")
        if start.learning_curve.is_file() and tuned.learning_curve.is_file():
            write_joined_curve(start.learning_curve, tuned.learning_curve, start_samples, staged,
                               f"{out.name}: training, then the fine-tune (mixed at alpha {alpha:g})")
    return out


@cli_main
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m imitation.interpolate", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("start", type=Path, help="the policy the fine-tune started from (a run folder, e.g. models/tracker)")
    ap.add_argument("tuned", type=Path, help="its fine-tune (a run trained with --init START)")
    ap.add_argument("--alpha", type=float, required=True, help="weight of the tuned policy, in [0, 1]")
    ap.add_argument("--out", type=Path, required=True, help="folder to write (replaced if it exists)")
    args = ap.parse_args(argv)
    out = interpolate_policies(args.start, args.tuned, args.alpha, args.out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
