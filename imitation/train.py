"""Train a PPO policy to track one clip in physics.

    python -m imitation.train --clip generated.npz [--timesteps N] [--envs K] [--out runs/NAME] [--seed S]
    python -m imitation.train --clips data/bandai2.npz --content walk,walk-turn-left,walk-turn-right --split train
    python -m imitation.train --clip X.npz --init models/tracker          # fine-tune a trained policy
    python -m imitation.train ... --resume                                  # the same command continues the run

stable-baselines3 PPO on K tracking environments (SubprocVecEnv; DummyVecEnv for K = 1) behind
VecNormalize; checkpoints every --checkpoint-every samples, a deterministic evaluation from the
clip start every --eval-every samples on a separate environment (EvalCallback, best model kept),
a learning-curve CSV, tensorboard logs and a progress bar. Every field of TrainConfig, EnvConfig
and PPOConfig is an option (see --help). The run folder's layout: imitation.run_folder.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import CallbackList, EvalCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecNormalize

from cosmo.cli import cli_main
from cosmo.data.clip import load_clip, save_clip
from cosmo.dataclass_cli import add_arguments, flatten, from_dict, given_options, merge, to_dict
from imitation.callbacks import (
    AtomicCheckpoint,
    EvaluateAtStart,
    LearningCurveWriter,
    SaveVecNormalize,
    TrainingEpisodeStats,
    UpdateThreads,
    WallClockLimit,
    best_eval_return,
)
from imitation.clip_source import ensure_retargeted, file_sha256
from imitation.config import EnvConfig, TrainConfig
from imitation.env import TrackingEnv
from imitation.errors import ImitationConfigError, RunFolderError
from imitation.library import (
    ClipFilter,
    gather_clips,
    load_library,
    retarget_all,
    retarget_recipe,
    reuse_retargeted,
    save_library,
    with_content_speeds,
    with_mirrors,
    with_speeds,
)
from imitation.lineage import code_commit
from imitation.ppo import TrackingPPO
from imitation.run_folder import RunFolder, read_run_config, write_run_config
from imitation.vec_env import WorkerVecEnv

ACTIVATIONS: dict[str, type[torch.nn.Module]] = {
    "relu": torch.nn.ReLU,
    "elu": torch.nn.ELU,
    "tanh": torch.nn.Tanh,
    "silu": torch.nn.SiLU,
}
#: What --resume may change of a run's saved config (the rest defines the run).
RESUMABLE_FIELDS = ("timesteps", "target_return", "envs", "workers", "checkpoint_every", "eval_every", "eval_episodes", "torch_threads",
                    "progress_bar", "tensorboard", "resume", "out", "retarget_workers", "max_wall_s")


def make_env_fn(clip_path: Path, config: EnvConfig, monitor: bool = True) -> Callable[[], gym.Env]:
    """A picklable factory of one (Monitor-wrapped) tracking environment."""

    def make() -> gym.Env:
        env = TrackingEnv(clip_path=clip_path, config=config)
        return Monitor(env) if monitor else env

    return make


def make_vec_env(clip_path: Path, config: EnvConfig, n_envs: int, workers: int = 2) -> VecEnv:
    """n_envs environments: in this process for one (stable-baselines3's DummyVecEnv), else over
    `workers` pinned processes, each stepping its share as one batch (imitation.vec_env)."""
    if n_envs == 1:
        return DummyVecEnv([make_env_fn(clip_path, config)])
    return WorkerVecEnv([make_env_fn(clip_path, config, monitor=False) for _ in range(n_envs)], workers, pin=True)


class LinearSchedule:
    """learning rate x progress_remaining (stable-baselines3 passes 1 at the start, 0 at the end)."""

    def __init__(self, initial: float) -> None:
        self.initial = float(initial)

    def __call__(self, progress_remaining: float) -> float:
        return self.initial * max(progress_remaining, 0.0)


class WallClockLinearSchedule(LinearSchedule):
    """learning rate x the smaller of two remaining fractions: the samples' (stable-baselines3's
    progress_remaining) and the wall clock's, which falls linearly from where the run stood when
    this was made (`start_remaining`) to 0 at `limit_s` seconds after it. A budgeted run thus ends
    annealed wherever its samples stand. It pickles as a LinearSchedule (a saved model holds no
    stale clock; train() makes a new one for each invocation)."""

    def __init__(self, initial: float, limit_s: float, start_remaining: float = 1.0, clock=time.perf_counter) -> None:
        super().__init__(initial)
        if not limit_s > 0:
            raise ValueError(f"the wall-clock limit must be > 0 s, got {limit_s}")
        self.limit_s = float(limit_s)
        self.start_remaining = float(start_remaining)
        self.clock = clock
        self.start_s = clock()

    def wall_remaining(self) -> float:
        """The wall clock's remaining fraction of the schedule now."""
        return self.start_remaining * (1.0 - (self.clock() - self.start_s) / self.limit_s)

    def __call__(self, progress_remaining: float) -> float:
        return self.initial * max(min(progress_remaining, self.wall_remaining()), 0.0)

    def __reduce__(self):
        return (LinearSchedule, (self.initial,))


def build_ppo(config: TrainConfig, env: VecEnv, run: RunFolder, algorithm: type[PPO] = TrackingPPO) -> PPO:
    """The PPO of a config on `env` (TrackingPPO, which collects in the workers; `algorithm=PPO` for
    stable-baselines3's own, as the throughput benchmark compares)."""
    p = config.ppo
    rollout = p.n_steps * config.envs
    if rollout % p.batch_size != 0 and rollout > p.batch_size:
        print(f"note: rollout {rollout} is not a multiple of batch_size {p.batch_size}", file=sys.stderr)
    return algorithm(
        "MlpPolicy",
        env,
        learning_rate=p.learning_rate if p.learning_rate_schedule == "constant" else LinearSchedule(p.learning_rate),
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


def _clip_library(config: TrainConfig, run: RunFolder) -> dict:
    """Gather, retarget and save the --clips library (and its evaluation subset); their provenance."""
    selection = ClipFilter(content=config.content, style=config.style, split=config.split)
    gathered = gather_clips(list(config.clips), selection)
    sources_sha256 = [file_sha256(c) if Path(c).is_file() else None for c in config.clips]
    paced = with_content_speeds(with_speeds(gathered, config.speeds), config.speeds_by_content())
    clips, reused = _init_retargeted(config, with_mirrors(paced) if config.mirror else paced, sources_sha256)
    clips = retarget_all(clips, config.retarget_workers)
    save_library(run.library, clips)
    picks = np.unique(np.linspace(0, len(clips) - 1, min(config.eval_clips, len(clips))).round().astype(int))
    save_library(run.eval_library, [clips[i] for i in picks])
    return {
        "sources": [str(Path(c).resolve()) for c in config.clips],
        "sources_sha256": sources_sha256,
        "filter": {"content": list(config.content), "style": list(config.style), "split": config.split},
        "n_clips": len(clips),
        "names": [n for n, _ in clips],
        "n_frames": int(sum(c.n_frames for _, c in clips)),
        "eval_names": [clips[i][0] for i in picks],
        "fps": clips[0][1].fps,
        "run_clip_sha256": file_sha256(run.library),
        "retarget_recipe": retarget_recipe(),
        "retargeted_by_init": reused,
    }


def _init_retargeted(config: TrainConfig, clips: list, sources_sha256: list[str | None]) -> tuple[list, int]:
    """With --init of a many-clip run whose config.json records today's retarget recipe and the same
    source files (`sources_sha256`, this run's, None for a folder: a library keeps no contact
    labels, which the retargeting reads, so the files must be the same ones), its library's
    qpos/qvel for the clips it holds with exactly these names and positions, so that a fine-tune
    (the recipe's mirror phase) retargets only its new clips; how many were taken."""
    if config.init is None:
        return clips, 0
    init = RunFolder(Path(config.init).resolve())
    if not (init.library.is_file() and init.config_json.is_file()):
        return clips, 0
    _, info = read_run_config(init)
    if info.get("retarget_recipe") != retarget_recipe() or None in sources_sha256 or info.get("sources_sha256") != sources_sha256:
        return clips, 0  # an older run, another retargeting or other sources: retarget anew
    return reuse_retargeted(clips, init.library)


def prepare_run(config: TrainConfig) -> tuple[TrainConfig, RunFolder]:
    """Create a new run folder: the retargeted clip (or clip library), config.json with sha256s."""
    if config.clip is None and not config.clips:
        raise ImitationConfigError("--clip or --clips is required (or --resume with --out of an existing run)")
    default_name = config.clip.stem if config.clip is not None else "tracker"
    out = config.out if config.out is not None else Path("runs") / default_name
    run = RunFolder(out.resolve())
    if run.config_json.exists():
        raise RunFolderError(f"{run.root} already holds a run; pass --resume to continue it, or another --out")
    created = not run.root.exists()
    run.root.mkdir(parents=True, exist_ok=True)
    try:
        return _prepare_in(config, run)
    except BaseException:
        if created:  # bad input leaves no half-made run folder behind (one that was there is left as it was)
            shutil.rmtree(run.root, ignore_errors=True)
        raise


def _prepare_in(config: TrainConfig, run: RunFolder) -> tuple[TrainConfig, RunFolder]:
    """prepare_run's work inside the (new) run folder."""
    if config.clips:
        clip_info = _clip_library(config, run)
        config = dataclasses.replace(config, clips=tuple(Path(c).resolve() for c in config.clips), out=run.root)
    else:
        assert config.clip is not None
        source = load_clip(config.clip)
        clip = ensure_retargeted(source)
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
    if config.init is not None:
        config = dataclasses.replace(config, init=config.init.resolve())
        clip_info["init_model_sha256"] = file_sha256(init_files(config.init)[0])
    clip_info["code_commit"] = code_commit(Path(__file__).resolve().parents[1])
    clip_info["started"] = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    write_run_config(run, config, clip_info)
    return config, run


def resume_run(overrides: dict) -> tuple[TrainConfig, RunFolder]:
    """The saved config of the run in --out, with the resumable options given on the command line.

    The command that started the run, with --resume appended, continues it: an option that is not
    resumable is refused only when its value differs from the saved one (old and new are named)."""
    if "out" not in overrides:
        raise ImitationConfigError("--resume needs --out, the run folder to continue")
    run = RunFolder(Path(overrides["out"]).resolve())
    saved, clip_info = read_run_config(run)
    given = flatten(to_dict(from_dict(TrainConfig, merge(to_dict(saved), overrides), "train", ImitationConfigError)))
    before = flatten(to_dict(saved))
    asked = flatten(overrides)
    changed = {}
    for key in asked:
        if key.split(".")[0] in RESUMABLE_FIELDS:
            continue
        old, new = before.get(key), given.get(key)
        if key in ("clip", "init") and new is not None:
            new = str(Path(str(new)).resolve())
        if key == "clips" and new is not None:
            new = [str(Path(str(c)).resolve()) for c in new]  # type: ignore[union-attr]
        if old != new:
            changed[key] = (old, new)
    if changed:
        what = "; ".join(f"{k}: saved {o!r}, given {n!r}" for k, (o, n) in changed.items())
        raise ImitationConfigError(
            f"--resume continues a run with its saved settings; these differ: {what} "
            f"(resumable: {list(RESUMABLE_FIELDS)})"
        )
    clips_path = run.require_clips()
    if file_sha256(clips_path) != clip_info["run_clip_sha256"]:
        raise RunFolderError(f"{clips_path} changed since the run started (sha256 differs from config.json)")
    resumable = {k: v for k, v in overrides.items() if k in RESUMABLE_FIELDS}
    config = from_dict(TrainConfig, merge(to_dict(saved), resumable), "train", ImitationConfigError)
    return dataclasses.replace(config, out=run.root, resume=True), run


def init_files(init: Path) -> tuple[Path, Path]:
    """(model zip, VecNormalize pickle) of the policy a run starts from (a run folder's final model)."""
    return RunFolder(Path(init).resolve()).model_files("final")


def with_init_defaults(config: TrainConfig, given: dict) -> TrainConfig:
    """With --init, the env and ppo settings of the init run, except those given on the command line."""
    if config.init is None or config.resume:
        return config
    init_config, _ = read_run_config(RunFolder(Path(config.init).resolve()))
    ppo = to_dict(init_config.ppo)
    if ppo["learning_rate_schedule"] == "linear-wall" and config.max_wall_s is None:
        # the init's rate decayed over its wall-clock limit or its planned samples, whichever came first;
        # a run without a limit has only its samples: the same law is 'linear' (given options still win)
        ppo["learning_rate_schedule"] = "linear"
    base = merge(to_dict(config), {"env": to_dict(init_config.env), "ppo": ppo})
    return from_dict(TrainConfig, merge(base, {k: v for k, v in given.items() if k in ("env", "ppo")}), "train", ImitationConfigError)


def _eval_possible_steps(run: RunFolder, config: TrainConfig) -> tuple[Path, int, float]:
    """(evaluation clips file, episodes per evaluation, mean possible steps per episode)."""
    if run.eval_library.is_file():
        clips = load_library(run.eval_library)
        steps = float(np.mean([c.n_frames - 1 for _, c in clips]))
        return run.eval_library, config.eval_episodes * len(clips), steps
    return run.clip, config.eval_episodes, float(load_clip(run.clip).n_frames - 1)


def train(config: TrainConfig, overrides: dict | None = None) -> RunFolder:
    """Run (or, with config.resume, continue) a training; returns the run folder. `overrides`: the
    options given on the command line (what --resume may check, what --init must not replace)."""
    if config.resume:
        config, run = resume_run(overrides if overrides is not None else {"out": config.out, "resume": True})
        write_run_config(run, config, read_run_config(run)[1])
    else:
        config = with_init_defaults(config, overrides or {})
        config, run = prepare_run(config)
    torch.set_num_threads(config.torch_threads)
    eval_path, eval_episodes, eval_steps = _eval_possible_steps(run, config)
    venv = make_vec_env(run.tracking_clips, config.env, config.envs, config.workers)
    eval_venv = VecNormalize(DummyVecEnv([make_env_fn(eval_path, config.env.for_evaluation())]), training=False,
                             norm_obs=config.ppo.normalize_observations, norm_reward=False, clip_obs=config.ppo.clip_observations)
    latest = run.latest_checkpoint() if config.resume else None
    model, venv = _model(config, run, venv, latest)
    eval_venv.seed(config.seed + 10_000)
    callbacks, clock = _callbacks(config, run, eval_venv, eval_episodes, eval_steps, latest)
    start_samples = model.num_timesteps
    if config.ppo.learning_rate_schedule == "linear-wall":  # validated: max_wall_s is set
        model.lr_schedule = WallClockLinearSchedule(config.ppo.learning_rate, config.max_wall_s, 1.0 - start_samples / config.timesteps)
    t0 = time.perf_counter()
    try:
        _learn_and_save(config, run, model, venv, callbacks, resumed=latest is not None)
    finally:
        venv.close()
        eval_venv.close()
    wall = time.perf_counter() - t0
    trained = model.num_timesteps - start_samples
    limit = stop_reason(config, model.num_timesteps, clock is not None and clock.stopped)
    print(f"trained {trained} samples in {wall:.1f} s ({trained / max(wall, 1e-9):.0f} samples/s{limit}); run: {run.root}")
    return run


def _model(config: TrainConfig, run: RunFolder, venv: VecEnv, latest: tuple | None) -> tuple[PPO, VecNormalize]:
    """(PPO model, its VecNormalize-wrapped env): the latest checkpoint's when resuming, else a new
    model, with the init's weights and frozen statistics when --init is given."""
    if latest is not None:
        model_path, stats_path, _ = latest
        venv = VecNormalize.load(str(stats_path), venv)
        venv.training = True
        model = TrackingPPO.load(str(model_path), env=venv, device="cpu")
        if config.tensorboard:
            model.tensorboard_log = str(run.tensorboard)
    else:
        if config.resume:
            print(f"note: {run.root} has no checkpoint yet; starting from scratch", file=sys.stderr)
        if config.init is not None:
            init_model, init_stats = init_files(config.init)
            venv = VecNormalize.load(str(init_stats), venv)
            venv.training = False  # frozen through the first reset: EvaluateAtStart evaluates the init as committed, then thaws it
        else:
            venv = VecNormalize(venv, norm_obs=config.ppo.normalize_observations, norm_reward=config.ppo.normalize_rewards,
                                clip_obs=config.ppo.clip_observations, gamma=config.ppo.gamma)
        model = build_ppo(config, venv, run)
        if config.init is not None:
            load_policy_weights(model, init_model)
    model.desired_kl = config.ppo.desired_kl  # a resumed model keeps its kl_lr_factor
    return model, venv


def _callbacks(config: TrainConfig, run: RunFolder, eval_venv: VecEnv, eval_episodes: int, eval_steps: float,
               latest: tuple | None) -> tuple[CallbackList, WallClockLimit | None]:
    """The training's callbacks (statistics, checkpoints, periodic evaluation with the learning curve,
    the init's evaluation at the start, the wall-clock limit) and the wall-clock limit's."""
    stats = TrainingEpisodeStats()
    curve = LearningCurveWriter(run.learning_curve, eval_steps, stats, config.target_return, start_samples=latest[2] if latest else 0)
    eval_callback = EvalCallback(
        eval_venv,
        n_eval_episodes=eval_episodes,
        eval_freq=max(config.eval_every // config.envs, 1),
        best_model_save_path=str(run.best_dir),
        log_path=str(run.eval_log),
        deterministic=True,
        callback_after_eval=curve,
        callback_on_new_best=SaveVecNormalize(run.best_vecnormalize),
        verbose=0,
    )
    if latest is not None:  # a resumed run keeps its best model unless an evaluation beats it
        eval_callback.best_mean_reward = best_eval_return(run.learning_curve, eval_steps)
    clock = WallClockLimit(config.max_wall_s) if config.max_wall_s is not None else None
    checkpoints = AtomicCheckpoint(save_freq=max(config.checkpoint_every // config.envs, 1), save_path=str(run.checkpoints),
                                     name_prefix="rl_model", save_vecnormalize=True)
    # a fine-tune's best/ starts as its init (EvaluateAtStart); a resumed run has its best already
    at_start = [EvaluateAtStart(eval_callback)] if config.init is not None and latest is None else []
    callbacks = CallbackList([UpdateThreads(config.torch_threads), stats, checkpoints, eval_callback, *at_start, *([clock] if clock else [])])
    return callbacks, clock


def _learn_and_save(config: TrainConfig, run: RunFolder, model: PPO, venv: VecNormalize, callbacks: CallbackList, resumed: bool) -> None:
    """Train up to config.timesteps and save the final model, its statistics and a last checkpoint."""
    remaining = config.timesteps - model.num_timesteps
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=callbacks, progress_bar=config.progress_bar, reset_num_timesteps=not resumed,
                    tb_log_name="ppo")
    if remaining > 0 or not (run.final_model.is_file() and run.final_vecnormalize.is_file()):
        model.save(str(run.final_model))
        venv.save(str(run.final_vecnormalize))
        # the end of training is a checkpoint too, so that --resume of a finished run continues from
        # its end (not from the last periodic checkpoint, retraining and re-logging what came after)
        run.checkpoints.mkdir(parents=True, exist_ok=True)
        for final, checkpoint in zip((run.final_model, run.final_vecnormalize), run.checkpoint_files(model.num_timesteps)):
            shutil.copyfile(final, checkpoint)


def stop_reason(config: TrainConfig, samples: int, wall_clock_stopped: bool) -> str:
    """How a training that ended after `samples` stopped, for its last line: "" when it ran its
    --timesteps, else the wall-clock limit or the target return that stopped it early."""
    if samples >= config.timesteps:
        return ""
    if wall_clock_stopped:
        return f", stopped at the {config.max_wall_s:.0f} s wall-clock limit"
    return f", stopped at the target return {config.target_return}"


def load_policy_weights(model: PPO, path: Path) -> None:
    """The policy (and value) weights of a saved PPO model into `model`; an error if the networks differ."""
    from stable_baselines3.common.save_util import load_from_zip_file

    _, params, _ = load_from_zip_file(str(path), device="cpu")
    if params is None or "policy" not in params:
        raise RunFolderError(f"{path} holds no policy weights")
    try:
        model.policy.load_state_dict(params["policy"])
    except RuntimeError as exc:
        raise RunFolderError(f"{path}: its policy network does not fit this run's ({exc})") from exc


def parse_args(argv: list[str] | None = None) -> tuple[TrainConfig, dict]:
    """(TrainConfig from defaults + options, the options given) of a command line."""
    parser = argparse.ArgumentParser(
        prog="python -m imitation.train",
        usage="python -m imitation.train (--clip FILE | --clips SOURCE ... | --out RUN --resume) [options]",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_arguments(parser, TrainConfig)
    given = given_options(parser.parse_args(argv))
    return from_dict(TrainConfig, given, "train", ImitationConfigError), given


@cli_main
def main(argv: list[str] | None = None) -> int:
    train(*parse_args(argv))
    return 0


if __name__ == "__main__":
    sys.exit(main())
