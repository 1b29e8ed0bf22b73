"""Evaluate a trained tracking policy: deterministic rollouts and the docs/DESIGN.md tracking metrics.

    python -m imitation.evaluate runs/NAME [--clip CLIP.npz] [--episodes N] [--random-start]
                                 [--start-velocity-noise-radps S] [--model final|best|latest]
                                 [--video out.mp4] [--json out.json]

Rolls the run's policy out on the run's clips, or on any clip or clip library given with --clip
(retargeted on the fly; models/tracker is such a run), from frame 0, or from random frames with
--random-start, optionally with every hinge's starting velocity perturbed (--start-velocity-noise-radps: the
episodes then differ, and --episodes N gives a success rate over N such starts rather than one
draw), with the observation normalisation it was trained with, and reports per episode
and on average: normalized return, normalized episode length, success rate, G-MPJPE (mm),
acceleration error (mm/frame^2), the fraction of simulated frames with a joint at its range limit,
the fraction of action components at the action space's bound and the mean reward terms. --simulated FILE.npz writes the first episode's simulated motion as a
clip (qpos, qvel and the humanoid's body positions; `python -m sim.export` takes it to BVH). --video writes the first episode, the
policy's humanoid (left) next to the reference humanoid over the same frames (right), rendered
offscreen with sim.play (MUJOCO_GL=egl unless set).
"""

from __future__ import annotations

import os

# --video renders offscreen (sim.play); on a headless machine that needs EGL (or OSMesa), and
# MuJoCo reads MUJOCO_GL when it is first imported, so the default must be set before that.
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import json
import pickle
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

from cosmo.cli import cli_main
from cosmo.data.atomic import atomic_path
from cosmo.data.clip import Clip, save_clip
from cosmo.dataclass_cli import add_arguments, from_dict, given_options, to_dict
from imitation.config import EvalConfig, ModelChoice, TrainConfig
from imitation.env import TrackingEnv
from imitation.errors import ImitationConfigError, RunFolderError
from imitation.reward import TERM_NAMES
from imitation.run_folder import RunFolder, read_run_config
from sim.metrics.limits import joint_limit_use

METRIC_KEYS = ("normalized_return", "normalized_length", "g_mpjpe_mm", "accel_error_mm_per_frame2", "joint_limit_fraction",
               "action_bound_fraction")


def load_obs_normalizer(path: Path) -> VecNormalize:
    """The VecNormalize statistics saved with a model (used standalone: normalize_obs only)."""
    with open(path, "rb") as fh:
        stats = pickle.load(fh)
    if not isinstance(stats, VecNormalize):
        raise RunFolderError(f"{path} does not hold VecNormalize statistics")
    stats.training = False
    return stats


@dataclass(frozen=True)
class LoadedPolicy:
    """A run folder's policy, ready to act: the model, the observation normalisation it was trained
    with and the run's training config (load_policy)."""

    run: RunFolder
    train_config: TrainConfig
    clip_info: dict
    """The run's clip provenance (read_run_config)."""
    model_path: Path
    model: PPO
    stats: VecNormalize

    def require_fits(self, env: TrackingEnv) -> None:
        """A clear error when the env's observations are not the shape the model was trained on."""
        if self.model.observation_space.shape != env.observation_space.shape:
            raise RunFolderError(
                f"{self.model_path} expects observations of shape {self.model.observation_space.shape}, the run's "
                f"environment gives {env.observation_space.shape}"
            )

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """The action for one observation."""
        action, _ = self.model.predict(self.stats.normalize_obs(obs[None]), deterministic=deterministic)
        return action[0]


def load_policy(run_dir: Path, choice: ModelChoice = "final", files: tuple[Path, Path] | None = None) -> LoadedPolicy:
    """The run's `choice` weights (final, best or latest), or the (model zip, VecNormalize pickle)
    `files` given (a checkpoint of the run), with their VecNormalize statistics and the run's config."""
    run = RunFolder(Path(run_dir).resolve())
    train_config, clip_info = read_run_config(run)
    model_path, stats_path = run.weight_files(choice, files, "evaluate")
    return LoadedPolicy(run, train_config, clip_info, model_path, PPO.load(str(model_path), device="cpu"), load_obs_normalizer(stats_path))


def rollout(env: TrackingEnv, model: PPO, stats: VecNormalize, deterministic: bool,
            seed: int | None, clip: int = 0) -> tuple[dict, np.ndarray, np.ndarray]:
    """One episode on the env's clip `clip`; (its tracking metrics plus the joint-limit use of the
    simulated frames and the action_bound_fraction (the share of action components at the action
    space's bound, where the policy asks for more than the action can give), (n + 1, nq) qpos and
    (n + 1, nv) qvel per frame)."""
    obs, _ = env.reset(seed=seed, options={"clip": clip})
    qpos, qvel, at_bound = [env.data.qpos.copy()], [env.data.qvel.copy()], []
    low, high = env.action_space.low, env.action_space.high
    while True:
        action, _ = model.predict(stats.normalize_obs(obs[None]), deterministic=deterministic)
        at_bound.append(np.mean((action[0] <= low) | (action[0] >= high)))
        obs, _, terminated, truncated, info = env.step(action[0])
        qpos.append(env.data.qpos.copy())
        qvel.append(env.data.qvel.copy())
        if terminated or truncated:
            qpos_arr = np.asarray(qpos)
            limits = joint_limit_use(env.model, qpos_arr[1:])
            return {**info["tracking"], **limits, "action_bound_fraction": float(np.mean(at_bound))}, qpos_arr, np.asarray(qvel)


def simulated_clip(env: TrackingEnv, qpos: np.ndarray, meta: dict) -> Clip:
    """A rollout as a clip file: the humanoid's canonical body origins (positions), qpos and its qvel by the
    clip format (sim.retarget.velocity.clip_qvel, not the simulator's `qvel`, which the rollout keeps), at the
    reference's frame rate (method 'simulated'); python -m sim.export takes it out as BVH."""
    from sim.retarget.kinematics import body_positions
    from sim.retarget.velocity import clip_qvel

    fps = env.reference.fps
    return Clip(body_positions(env.model, qpos).astype(np.float32), fps, "simulated", meta, qpos=qpos, qvel=clip_qvel(env.model, qpos, fps))


def write_side_by_side_video(env: TrackingEnv, qpos: np.ndarray, start_frame: int, config: EvalConfig) -> Path:
    """The rollout (left) and the reference over the same frames (right, sim.play rendering)."""
    from sim.play import render_frames, side_by_side, write_video

    assert config.video is not None
    ref_qpos = env.reference.qpos[start_frame : start_frame + qpos.shape[0]]
    size = {"width": config.video_width, "height": config.video_height}
    frames = side_by_side(render_frames(env.model, qpos, **size), render_frames(env.model, ref_qpos, **size))
    return write_video(config.video, frames, env.reference.fps)


def summarize_episodes(episodes: list[dict]) -> dict:
    """Means over episodes of the tracking metrics, the success rate and the reward terms."""
    summary = {k: float(np.nanmean([e[k] for e in episodes])) for k in METRIC_KEYS}
    summary["success_rate"] = float(np.mean([e["success"] for e in episodes]))
    summary["mean_reward_terms"] = {
        k: float(np.nanmean([e["mean_reward_terms"][k] for e in episodes])) for k in TERM_NAMES
    }
    summary["episodes"] = len(episodes)
    return summary


def evaluate(run_dir: Path, config: EvalConfig, files: tuple[Path, Path] | None = None) -> dict:
    """Roll out the run's policy (config.model, or the weights `files` of load_policy) on its own
    clips or on config.clip (each clip config.episodes times); returns {"run", "config", "summary",
    "per_clip", "episodes"}."""
    policy = load_policy(run_dir, config.model, files)
    run, clip_info, model_path, model, stats = policy.run, policy.clip_info, policy.model_path, policy.model, policy.stats
    clips_path = config.clip if config.clip is not None else run.require_clips()
    env_config = policy.train_config.env.for_evaluation(random_start=config.random_start, start_velocity_noise_radps=config.start_velocity_noise_radps)
    env = TrackingEnv(clip_path=clips_path, config=env_config)
    policy.require_fits(env)
    model.set_random_seed(config.seed)
    episodes, qpos = [], None
    for k in range(len(env.references)):
        for i in range(config.episodes):
            first = k == 0 and i == 0
            metrics, q, _ = rollout(env, model, stats, config.deterministic, config.seed if first else None, clip=k)
            episodes.append(metrics)
            if first:
                qpos = q
    per_clip = {}
    if len(env.references) > 1:
        for name in env.clip_names:
            per_clip[name] = summarize_episodes([e for e in episodes if e["clip"] == name])
    result = {
        "run": str(run.root),
        "model": str(model_path),
        "clip": clip_info if config.clip is None else {"path": str(config.clip), "n_clips": len(env.references)},
        "config": to_dict(config),
        "summary": summarize_episodes(episodes),
        "per_clip": per_clip,
        "episodes": episodes,
    }
    if config.video is not None and qpos is not None:
        env.reset(options={"clip": 0})
        result["video"] = str(write_side_by_side_video(env, qpos, episodes[0]["start_frame"], config))
    if config.simulated is not None and qpos is not None:
        meta = {"policy": str(model_path), "clip": env.clip_names[0], "start_frame": episodes[0]["start_frame"],
                "termination": episodes[0]["termination"], "normalized_length": episodes[0]["normalized_length"]}
        result["simulated"] = str(save_clip(config.simulated, simulated_clip(env, qpos, meta)))
    env.close()
    if config.json is not None:
        config.json.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(config.json) as tmp:
            tmp.write_text(json.dumps(result, indent=2) + "\n")
    return result


def format_summary(result: dict) -> str:
    s = result["summary"]
    terms = ", ".join(f"{k} {v:.3f}" for k, v in s["mean_reward_terms"].items())
    return "\n".join(
        [
            f"run {result['run']} ({Path(result['model']).name}), {s['episodes']} episode(s)",
            f"  normalized return  {s['normalized_return']:.3f}",
            f"  normalized length  {s['normalized_length']:.3f}",
            f"  success rate       {s['success_rate']:.3f}",
            f"  G-MPJPE            {s['g_mpjpe_mm']:.1f} mm",
            f"  acceleration error {s['accel_error_mm_per_frame2']:.2f} mm/frame^2",
            f"  at a joint limit   {s['joint_limit_fraction']:.3f} of simulated frames",
            f"  actions at a bound {s['action_bound_fraction']:.3f} of action components",
            f"  mean reward terms  {terms}",
        ]
    )


@cli_main
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m imitation.evaluate", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("run", type=Path, help="run folder written by python -m imitation.train")
    add_arguments(parser, EvalConfig)
    args = parser.parse_args(argv)
    given = given_options(args)
    run_dir = given.pop("run")
    result = evaluate(run_dir, from_dict(EvalConfig, given, "evaluate", ImitationConfigError))
    print(format_summary(result))
    if "video" in result:
        print(f"  video              {result['video']}")
    if "simulated" in result:
        print(f"  simulated motion   {result['simulated']} (python -m sim.export it --out FILE.bvh)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
