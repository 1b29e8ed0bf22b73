"""How fast is the tracking environment? (issue: imitation / tracking env)

Measures, in one run on this machine:
  1. environment steps/s of imitation/Tracking-v0 on a real retargeted Bandai walk and of
     gymnasium's Humanoid-v5, same loop (uniform random actions, resets counted), one process;
     also the simulated time per wall second (ours: 1/30 s a step, 10 physics steps of 1/300 s;
     Humanoid-v5: 5 physics steps of 0.003 s) and our time split (physics vs Python);
  2. PPO training samples/s (collection + updates, and the split between them): the previous
     defaults, then each throughput lever added in turn, ending at today's defaults (ratios to the
     previous defaults measured in the same run).

    python benchmarks/env_speed.py [--steps 5000] [--ppo-samples 8192] [--mocap ../shared/mocap]
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import torch
from stable_baselines3 import PPO

from benchmarks.lib.common import DEFAULT_MOCAP, RESULTS, cpu_label, header, made_by, publish
from cosmo.data.clip import Clip, save_clip
from imitation.callbacks import UpdateThreads
from imitation.clip_source import clip_from_motion_file, ensure_retargeted
from imitation.config import EnvConfig, PPOConfig, TrainConfig
from imitation.env import TrackingEnv
from imitation.run_folder import RunFolder
from imitation.train import build_ppo, make_env_fn, make_vec_env

WALK = "dataset-2_walk_normal_001"


def speed_arguments(description: str, work: Path, out: Path = RESULTS) -> argparse.ArgumentParser:
    """The command line shared with experiments/throughput_ceiling.py: mocap, PPO samples and rounds,
    the results folder (default `out`) and a scratch folder (default `work`) for the walk."""
    ap = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--ppo-samples", type=int, default=8192, help="PPO samples per throughput measurement")
    ap.add_argument("--repeats", type=int, default=3, help="rounds of the measurements (the table gives each one's median)")
    ap.add_argument("--out", type=Path, default=out)
    ap.add_argument("--work", type=Path, default=work, help="scratch folder for the clip")
    return ap


def retargeted_walk(mocap: Path, work: Path) -> tuple[Clip, Path]:
    """The benchmark walk (WALK of mocap's Bandai-2 folder) retargeted, and the file it is saved to in `work`."""
    clip = ensure_retargeted(clip_from_motion_file(mocap / "bandai_namco_2" / f"{WALK}.bvh"))
    work.mkdir(parents=True, exist_ok=True)
    return clip, save_clip(work / f"{WALK}.npz", clip)


def steps_per_second(env: gym.Env, n_steps: int, seed: int) -> tuple[float, int]:
    """(steps/s, episodes) of a random-action loop with resets."""
    env.action_space.seed(seed)
    env.reset(seed=seed)
    episodes = 0
    t0 = time.perf_counter()
    for _ in range(n_steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
            episodes += 1
    return n_steps / (time.perf_counter() - t0), episodes


def physics_only_seconds_per_step(env: TrackingEnv, n_steps: int) -> float:
    """Seconds of mj_step x substeps alone per control step, from the reference start state."""
    env.reset(options={"start_frame": 0})
    t0 = time.perf_counter()
    for _ in range(n_steps):
        for _ in range(env.n_substeps):
            mujoco.mj_step(env.model, env.data)
    return (time.perf_counter() - t0) / n_steps


@dataclasses.dataclass(frozen=True)
class Lever:
    """One PPO throughput setting: a name, the TrainConfig it trains with and its vector env."""

    name: str
    config: TrainConfig
    subproc: bool = False
    """SB3's SubprocVecEnv (one process per env, the previous default) instead of WorkerVecEnv."""
    sb3_collection: bool = False
    """stable-baselines3's PPO.collect_rollouts (the learner acting on every step) instead of
    imitation.ppo.TrackingPPO's (the policy acting in the workers)."""


#: The lever row that is today's defaults (the rows after it were measured and not taken).
DEFAULTS_ROW = 4


def levers(clip_path: Path) -> list[Lever]:
    """The previous defaults, then one lever after another up to today's defaults (row 2: today's
    settings as stable-baselines3 runs them, PPO over SubprocVecEnv), then the levers measured and
    not taken."""
    old_env = EnvConfig(physics_hz=300, contact_check="substep")
    old_ppo = dataclasses.replace(PPOConfig(), n_steps=1024, n_epochs=10)
    base = TrainConfig(clip=clip_path, envs=2, torch_threads=1, tensorboard=False, progress_bar=False, env=old_env, ppo=old_ppo)
    R = dataclasses.replace
    today = R(TrainConfig(), clip=clip_path, tensorboard=False, progress_bar=False)
    hz150 = R(today.env, physics_hz=150)
    steps = [
        Lever("before: 2 envs (SubprocVecEnv), 300 Hz, contact check per substep, 10 epochs, torch 1 thread", base, subproc=True, sb3_collection=True),
        Lever("+ torch 2 threads during the update", R(base, torch_threads=2), subproc=True, sb3_collection=True),
        Lever("+ 16 envs, 128 steps each, contact check per control step: today's settings in stable-baselines3's PPO and SubprocVecEnv",
              today, subproc=True, sb3_collection=True),
        Lever("+ the 16 envs in 2 pinned worker processes, each stepping its envs as one batch (WorkerVecEnv)", today, sb3_collection=True),
        Lever("+ the policy acting in the workers, one message per worker and rollout (TrackingPPO) = today's defaults", today),
        # measured and not taken: little speed, or learning per sample lost (env_speed_curves.md)
        Lever("(not taken) + physics 150 Hz", R(today, env=hz150)),
        Lever("(not taken) + physics 150 Hz + 5 epochs", R(today, env=hz150, ppo=R(today.ppo, n_epochs=5))),
    ]
    defaults = steps[DEFAULTS_ROW]
    assert defaults.config.ppo == PPOConfig() and defaults.config.env == EnvConfig() and defaults.config.envs == TrainConfig().envs
    assert not defaults.sb3_collection and not defaults.subproc
    return steps


def ppo_samples_per_second(lever: Lever, run: RunFolder, n_samples: int) -> dict:
    """Samples/s of PPO.learn with a lever's settings, and its collection / update split."""
    from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize

    config = lever.config
    clip_path = config.clip
    assert clip_path is not None
    if lever.subproc:
        inner = SubprocVecEnv([make_env_fn(clip_path, config.env) for _ in range(config.envs)])
    else:
        inner = make_vec_env(clip_path, config.env, config.envs, config.workers)
    venv = VecNormalize(inner, norm_reward=False)
    try:
        torch.set_num_threads(config.torch_threads)
        model = build_ppo(config, venv, run, **({"algorithm": PPO} if lever.sb3_collection else {}))
        timer = CollectUpdateTimer(config.torch_threads)
        model.learn(total_timesteps=config.ppo.n_steps * config.envs, callback=UpdateThreads(config.torch_threads))  # warm-up
        t0 = time.perf_counter()
        timer.mark = t0
        model.learn(total_timesteps=n_samples, reset_num_timesteps=False, callback=timer)
        wall = time.perf_counter() - t0
    finally:
        venv.close()
    return {"lever": lever.name, "samples_per_s": n_samples / wall, "collect_s": timer.collect_s, "update_s": timer.update_s,
            "envs": config.envs, "subproc": lever.subproc, "sb3_collection": lever.sb3_collection,
            "n_steps": config.ppo.n_steps, "n_epochs": config.ppo.n_epochs,
            "physics_hz": config.env.physics_hz, "contact_check": config.env.contact_check, "torch_threads": config.torch_threads}


def median_measurement(runs: list[dict]) -> dict:
    """The run with the median samples/s of one lever's runs, with every run's samples/s beside it."""
    ordered = sorted(runs, key=lambda r: r["samples_per_s"])
    return {**ordered[(len(ordered) - 1) // 2], "samples_per_s_all": [r["samples_per_s"] for r in runs]}


class CollectUpdateTimer(UpdateThreads):
    """UpdateThreads that also adds up the wall time of collection and of the updates."""

    def __init__(self, update_threads: int) -> None:
        super().__init__(update_threads)
        self.mark = time.perf_counter()
        self.collect_s = 0.0
        self.update_s = 0.0

    def _on_rollout_start(self) -> None:
        now = time.perf_counter()
        self.update_s += now - self.mark
        self.mark = now
        super()._on_rollout_start()

    def _on_rollout_end(self) -> None:
        now = time.perf_counter()
        self.collect_s += now - self.mark
        self.mark = now
        super()._on_rollout_end()


def main() -> None:
    ap = speed_arguments(__doc__, Path("/tmp/cosmo_env_speed"))
    ap.add_argument("--steps", type=int, default=5000, help="environment steps per env-speed measurement")
    args = ap.parse_args()
    torch.set_num_threads(1)

    clip, clip_path = retargeted_walk(args.mocap, args.work)

    before = TrackingEnv(clip_path=clip_path, config=EnvConfig(physics_hz=300, contact_check="substep"))
    before_sps, _ = steps_per_second(before, args.steps, seed=0)
    ours = TrackingEnv(clip_path=clip_path)
    ours_sps, ours_eps = steps_per_second(ours, args.steps, seed=0)
    zero = TrackingEnv(clip_path=clip_path)
    physics_s = physics_only_seconds_per_step(zero, min(args.steps, 2000))
    humanoid = gym.make("Humanoid-v5")
    h_sps, h_eps = steps_per_second(humanoid, args.steps, seed=0)
    h_env = humanoid.unwrapped
    h_dt = h_env.frame_skip * h_env.model.opt.timestep
    ours_dt = ours.n_substeps * ours.model.opt.timestep
    humanoid.close()

    run = RunFolder(args.work / "run")
    lever_list = levers(clip_path)
    # rounds of every lever in turn, so that a slow spell of the machine hits all of them alike
    rounds = [[ppo_samples_per_second(lever, run, args.ppo_samples) for lever in lever_list] for _ in range(args.repeats)]
    ppo = [median_measurement([r[i] for r in rounds]) for i in range(len(lever_list))]
    round_speedups = [r[DEFAULTS_ROW]["samples_per_s"] / r[0]["samples_per_s"] for r in rounds]
    speedup = float(np.median(round_speedups))
    over_sb3 = float(np.median([r[DEFAULTS_ROW]["samples_per_s"] / r[2]["samples_per_s"] for r in rounds]))
    defaults = PPOConfig()
    record = {
        **header(),
        "clip": WALK,
        "clip_frames": clip.n_frames,
        "steps_per_measurement": args.steps,
        "tracking_env": {
            "steps_per_s": ours_sps,
            "episodes": ours_eps,
            "control_dt_s": ours_dt,
            "simulated_s_per_wall_s": ours_sps * ours_dt,
            "physics_only_ms_per_step": 1e3 * physics_s,
            "python_overhead_ms_per_step": 1e3 * (1.0 / ours_sps - physics_s),
            "observation_size": int(ours.observation_space.shape[0]),
        },
        "humanoid_v5": {
            "steps_per_s": h_sps,
            "episodes": h_eps,
            "control_dt_s": h_dt,
            "simulated_s_per_wall_s": h_sps * h_dt,
        },
        "ratio_steps_per_s": ours_sps / h_sps,
        "ratio_simulated_time": (ours_sps * ours_dt) / (h_sps * h_dt),
        "env_steps_per_s_before": before_sps,
        "ppo_levers": ppo,
        "ppo_speedup": speedup,
        "ppo_speedup_per_round": round_speedups,
        "ppo_speedup_over_sb3_same_settings": over_sb3,
        "ppo_rounds": rounds,
        "ppo_config": {"n_steps": defaults.n_steps, "batch_size": defaults.batch_size, "n_epochs": defaults.n_epochs,
                       "policy_layers": list(defaults.policy_layers)},
        "ppo_samples": args.ppo_samples,
    }
    t, h = record["tracking_env"], record["humanoid_v5"]
    md = f"""# Tracking environment speed

{made_by(record)}
Machine: {cpu_label(record['machine'])}, {record['machine']['cores']} cores, {record['machine']['memory_gib']} GiB
(shared with other jobs while it ran: compare the ratios, which are measured in the same run, more than the absolute numbers).

Clip: `{WALK}` ({clip.n_frames} frames, retargeted). Uniform random actions, resets counted, one process,
{args.steps} steps each.

| environment | steps/s | control step | simulated s per wall s | episodes |
|---|---|---|---|---|
| imitation/Tracking-v0 (ours) | {t['steps_per_s']:.0f} | {1e3 * ours_dt:.1f} ms ({ours.n_substeps} x {1e3 * ours.model.opt.timestep:.2f} ms) | {t['simulated_s_per_wall_s']:.1f} | {ours_eps} |
| gymnasium Humanoid-v5 | {h['steps_per_s']:.0f} | {1e3 * h_dt:.1f} ms (5 x 3 ms) | {h['simulated_s_per_wall_s']:.1f} | {h_eps} |
| **ratio ours / Humanoid-v5** | **{record['ratio_steps_per_s']:.2f}** | | **{record['ratio_simulated_time']:.2f}** | |

Our step: {t['physics_only_ms_per_step']:.3f} ms of physics (mj_step x {ours.n_substeps}) + {t['python_overhead_ms_per_step']:.3f} ms of
Python (kinematics refresh, contact check, reward, {t['observation_size']}-d observation, episode bookkeeping).

Before (300 Hz, the ground contact checked after every substep in Python): {before_sps:.0f} steps/s; now
({ours.config.physics_hz} Hz, checked once per control step, the substeps in C): {ours_sps:.0f} steps/s.

## PPO samples/s, lever by lever ({args.repeats} rounds of every lever in turn, {args.ppo_samples} samples each after one warm-up rollout; the median round)

| setting | samples/s | x before | collection s | update s | every round |
|---|---:|---:|---:|---:|---|
""" + "\n".join(f"| {p['lever']} | {p['samples_per_s']:.0f} | {p['samples_per_s'] / ppo[0]['samples_per_s']:.2f} | {p['collect_s']:.1f} | {p['update_s']:.1f} | {', '.join(f'{x:.0f}' for x in p['samples_per_s_all'])} |" for p in ppo) + f"""

**Today's defaults: {speedup:.2f}x the samples/s of the previous ones** (the median of the {args.repeats} rounds' ratios, each measured
within one round: {', '.join(f'{x:.2f}' for x in round_speedups)}; rollout 2048 samples either way:
16 envs x 128 steps instead of 2 x 1024; minibatch {defaults.batch_size}; MLP {list(defaults.policy_layers)}).
At {ppo[DEFAULTS_ROW]['samples_per_s']:.0f} samples/s, 5M samples take {5e6 / ppo[DEFAULTS_ROW]['samples_per_s'] / 3600:.1f} h on this machine.
**Against stable-baselines3 at the same settings** (PPO over SubprocVecEnv, row 3): {over_sb3:.2f}x
the samples/s (the median round's ratio). That is what this project's one collection path (imitation/vec_env.py, imitation/ppo.py)
adds over the field's standard: each worker process steps its share of the environments as one batch (tested
equal to stepping them one at a time, tests/imitation/test_tracking_vec_env.py), and the policy acts in the workers,
one message per worker and rollout (the rollout tested equal to stable-baselines3's collection,
tests/imitation/test_worker_actor.py). The rows marked "not taken" were measured and not made the default
(`experiments/results/env_speed_curves.md`: learning curves by samples on the same walk, 400k samples each): 5 epochs
with 150 Hz reach a training return of 0.19 against 0.30 (frame-0 return 0.14 against 0.24); 150 Hz alone saves
little time.
"""
    publish("env_speed", record, md, args.out)


if __name__ == "__main__":
    main()
