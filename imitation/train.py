"""Train a PPO policy to track one clip in physics.

    python -m imitation.train --clip generated.npz [--timesteps N] [--envs K] [--out runs/NAME] [--seed S]
    python -m imitation.train --resume --out runs/NAME [--timesteps N]

stable-baselines3 PPO on K tracking environments (SubprocVecEnv; DummyVecEnv for K = 1) behind
VecNormalize; checkpoints every --checkpoint-every samples, a deterministic evaluation from the
clip start every --eval-every samples on a separate environment (EvalCallback, best model kept),
a learning-curve CSV, tensorboard logs and a progress bar. Every field of TrainConfig, EnvConfig
and PPOConfig is an option (see --help). The run folder's layout: imitation.run_folder.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Callable

import gymnasium as gym
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

from cosmo.data.clip import load_clip, save_clip
from cosmo.data.errors import ClipFormatError
from cosmo.dataclass_cli import add_arguments, from_dict, given_options, merge, to_dict
from imitation.callbacks import LearningCurveWriter, SaveVecNormalize, TrainingEpisodeStats, best_eval_return
from imitation.clip_source import ensure_retargeted, file_sha256
from imitation.config import EnvConfig, TrainConfig
from imitation.env import TrackingEnv
from imitation.errors import ImitationConfigError, ImitationError, RunFolderError
from imitation.run_folder import RunFolder, read_run_config, write_run_config
from sim.retarget import RetargetError

ACTIVATIONS: dict[str, type[torch.nn.Module]] = {
    "relu": torch.nn.ReLU,
    "elu": torch.nn.ELU,
    "tanh": torch.nn.Tanh,
    "silu": torch.nn.SiLU,
}
#: What --resume may change of a run's saved config (the rest defines the run).
RESUMABLE_FIELDS = ("timesteps", "envs", "checkpoint_every", "eval_every", "eval_episodes", "torch_threads",
                    "progress_bar", "tensorboard", "resume", "out")  # fmt: skip


def make_env_fn(clip_path: Path, config: EnvConfig, monitor: bool = True) -> Callable[[], gym.Env]:
    """A picklable factory of one (Monitor-wrapped) tracking environment."""

    def make() -> gym.Env:
        env = TrackingEnv(clip_path=clip_path, config=config)
        return Monitor(env) if monitor else env

    return make


def make_vec_env(clip_path: Path, config: EnvConfig, n_envs: int) -> VecEnv:
    fns = [make_env_fn(clip_path, config) for _ in range(n_envs)]
    return DummyVecEnv(fns) if n_envs == 1 else SubprocVecEnv(fns)


class LinearSchedule:
    """learning rate x progress_remaining (stable-baselines3 passes 1 at the start, 0 at the end)."""

    def __init__(self, initial: float) -> None:
        self.initial = float(initial)

    def __call__(self, progress_remaining: float) -> float:
        return self.initial * max(progress_remaining, 0.0)


def build_ppo(config: TrainConfig, env: VecEnv, run: RunFolder) -> PPO:
    p = config.ppo
    rollout = p.n_steps * config.envs
    if rollout % p.batch_size != 0 and rollout > p.batch_size:
        print(f"note: rollout {rollout} is not a multiple of batch_size {p.batch_size}", file=sys.stderr)
    return PPO(
        "MlpPolicy",
        env,
        learning_rate=LinearSchedule(p.learning_rate) if p.learning_rate_schedule == "linear" else p.learning_rate,
        n_steps=p.n_steps,
        batch_size=min(p.batch_size, rollout),
        n_epochs=p.n_epochs,
        gamma=p.gamma,
        gae_lambda=p.gae_lambda,
        clip_range=p.clip_range,
        ent_coef=p.ent_coef,
        vf_coef=p.vf_coef,
        max_grad_norm=p.max_grad_norm,
        policy_kwargs={
            "net_arch": {"pi": list(p.policy_layers), "vf": list(p.value_layers)},
            "activation_fn": ACTIVATIONS[p.activation],
            "log_std_init": p.log_std_init,
        },
        tensorboard_log=str(run.tensorboard) if config.tensorboard else None,
        seed=config.seed,
        device="cpu",
        verbose=0,
    )


def prepare_run(config: TrainConfig) -> tuple[TrainConfig, RunFolder]:
    """Create a new run folder: the retargeted clip, config.json with the clip's sha256."""
    if config.clip is None:
        raise ImitationConfigError("--clip is required (or --resume with --out of an existing run)")
    out = config.out if config.out is not None else Path("runs") / config.clip.stem
    run = RunFolder(out.resolve())
    if run.config_json.exists():
        raise RunFolderError(f"{run.root} already holds a run; pass --resume to continue it, or another --out")
    source = load_clip(config.clip)
    clip = ensure_retargeted(source)
    run.root.mkdir(parents=True, exist_ok=True)
    save_clip(run.clip, clip)
    config = dataclasses.replace(config, clip=config.clip.resolve(), out=run.root)
    clip_info = {
        "source_path": str(config.clip),
        "source_sha256": file_sha256(config.clip),
        "retargeted_here": source.qpos is None,
        "run_clip_sha256": file_sha256(run.clip),
        "n_frames": clip.n_frames,
        "fps": clip.fps,
        "method": clip.method,
    }
    write_run_config(run, config, clip_info)
    return config, run


def resume_run(overrides: dict) -> tuple[TrainConfig, RunFolder]:
    """The saved config of the run in --out, with the resumable options given on the command line."""
    if "out" not in overrides:
        raise ImitationConfigError("--resume needs --out, the run folder to continue")
    run = RunFolder(Path(overrides["out"]).resolve())
    saved, clip_info = read_run_config(run)
    fixed = sorted(k for k in overrides if k not in RESUMABLE_FIELDS)
    if fixed:
        raise ImitationConfigError(
            f"--resume continues a run with its saved settings; it cannot change {fixed} "
            f"(resumable: {list(RESUMABLE_FIELDS)})"
        )
    if file_sha256(run.clip) != clip_info["run_clip_sha256"]:
        raise RunFolderError(f"{run.clip} changed since the run started (sha256 differs from config.json)")
    config = from_dict(TrainConfig, merge(to_dict(saved), overrides), "train", ImitationConfigError)
    return dataclasses.replace(config, out=run.root, resume=True), run


def train(config: TrainConfig, overrides: dict | None = None) -> RunFolder:
    """Run (or, with config.resume, continue) a training; returns the run folder."""
    if config.resume:
        config, run = resume_run(overrides if overrides is not None else {"out": config.out, "resume": True})
        write_run_config(run, config, read_run_config(run)[1])
    else:
        config, run = prepare_run(config)
    torch.set_num_threads(config.torch_threads)
    clip_frames = load_clip(run.clip).n_frames

    venv = make_vec_env(run.clip, config.env, config.envs)
    eval_env_config = dataclasses.replace(config.env, random_start=False)
    eval_venv = VecNormalize(
        DummyVecEnv([make_env_fn(run.clip, eval_env_config)]),
        training=False,
        norm_obs=config.ppo.normalize_observations,
        norm_reward=False,
        clip_obs=config.ppo.clip_observations,
    )
    latest = run.latest_checkpoint() if config.resume else None
    if latest is not None:
        model_path, stats_path, _ = latest
        venv = VecNormalize.load(str(stats_path), venv)
        venv.training = True
        model = PPO.load(str(model_path), env=venv, device="cpu")
        if config.tensorboard:
            model.tensorboard_log = str(run.tensorboard)
    else:
        if config.resume:
            print(f"note: {run.root} has no checkpoint yet; starting from scratch", file=sys.stderr)
        venv = VecNormalize(
            venv,
            norm_obs=config.ppo.normalize_observations,
            norm_reward=config.ppo.normalize_rewards,
            clip_obs=config.ppo.clip_observations,
            gamma=config.ppo.gamma,
        )
        model = build_ppo(config, venv, run)
    eval_venv.seed(config.seed + 10_000)

    stats = TrainingEpisodeStats()
    curve = LearningCurveWriter(run.learning_curve, clip_frames - 1, stats)
    eval_callback = EvalCallback(
        eval_venv,
        n_eval_episodes=config.eval_episodes,
        eval_freq=max(config.eval_every // config.envs, 1),
        best_model_save_path=str(run.best_dir),
        log_path=str(run.eval_log),
        deterministic=True,
        callback_after_eval=curve,
        callback_on_new_best=SaveVecNormalize(run.best_vecnormalize),
        verbose=0,
    )
    if latest is not None:  # a resumed run keeps its best model unless an evaluation beats it
        eval_callback.best_mean_reward = best_eval_return(run.learning_curve, clip_frames - 1)
    callbacks = CallbackList(
        [
            stats,
            CheckpointCallback(
                save_freq=max(config.checkpoint_every // config.envs, 1),
                save_path=str(run.checkpoints),
                name_prefix="rl_model",
                save_vecnormalize=True,
            ),
            eval_callback,
        ]
    )
    remaining = config.timesteps - model.num_timesteps
    t0 = time.perf_counter()
    try:
        if remaining > 0:
            model.learn(
                total_timesteps=remaining,
                callback=callbacks,
                progress_bar=config.progress_bar,
                reset_num_timesteps=latest is None,
                tb_log_name="ppo",
            )
        model.save(str(run.final_model))
        venv.save(str(run.final_vecnormalize))
    finally:
        venv.close()
        eval_venv.close()
    wall = time.perf_counter() - t0
    print(f"trained {max(remaining, 0)} samples in {wall:.1f} s ({max(remaining, 0) / max(wall, 1e-9):.0f} samples/s); run: {run.root}")
    return run


def parse_args(argv: list[str] | None = None) -> tuple[TrainConfig, dict]:
    """(TrainConfig from defaults + options, the options given) of a command line."""
    parser = argparse.ArgumentParser(
        prog="python -m imitation.train",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_arguments(parser, TrainConfig)
    given = given_options(parser.parse_args(argv))
    return from_dict(TrainConfig, given, "train", ImitationConfigError), given


def main(argv: list[str] | None = None) -> int:
    try:
        config, given = parse_args(argv)
        train(config, given if config.resume else None)
    except (ImitationError, ClipFormatError, RetargetError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
