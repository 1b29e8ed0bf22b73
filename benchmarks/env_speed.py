"""How fast is the tracking environment? (issue: imitation / tracking env)

Measures, in one run on this machine:
  1. environment steps/s of imitation/Tracking-v0 on a real retargeted Bandai walk and of
     gymnasium's Humanoid-v5, same loop (uniform random actions, resets counted), one process;
     also the simulated time per wall second (ours: 1/30 s a step, 10 physics steps of 1/300 s;
     Humanoid-v5: 5 physics steps of 0.003 s) and our time split (physics vs Python);
  2. PPO training samples/s (collection + updates) with the default imitation PPOConfig, on
     1 env (DummyVecEnv) and 2 envs (SubprocVecEnv).

    python benchmarks/env_speed.py [--steps 5000] [--ppo-samples 8192] [--mocap ../shared/mocap]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import torch

from benchmarks.common import DEFAULT_MOCAP, RESULTS, header, write_results
from cosmo.data.clip import save_clip
from imitation.clip_source import clip_from_motion_file, ensure_retargeted
from imitation.config import PPOConfig, TrainConfig
from imitation.env import TrackingEnv
from imitation.run_folder import RunFolder
from imitation.train import build_ppo, make_vec_env

WALK = "dataset-2_walk_normal_001"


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


def ppo_samples_per_second(clip_path: Path, run: RunFolder, n_envs: int, n_samples: int) -> float:
    """Samples/s of PPO.learn (default PPOConfig) on n_envs tracking environments."""
    from stable_baselines3.common.vec_env import VecNormalize

    config = TrainConfig(clip=clip_path, envs=n_envs, tensorboard=False, progress_bar=False)
    venv = VecNormalize(make_vec_env(clip_path, config.env, n_envs), norm_reward=False)
    try:
        model = build_ppo(config, venv, run)
        model.learn(total_timesteps=config.ppo.n_steps * n_envs)  # warm-up rollout + update
        t0 = time.perf_counter()
        model.learn(total_timesteps=n_samples, reset_num_timesteps=False)
        return n_samples / (time.perf_counter() - t0)
    finally:
        venv.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--steps", type=int, default=5000, help="environment steps per env-speed measurement")
    ap.add_argument("--ppo-samples", type=int, default=8192, help="PPO samples per throughput measurement")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--work", type=Path, default=Path("/tmp/cosmo_env_speed"), help="scratch folder for the clip")
    args = ap.parse_args()
    torch.set_num_threads(1)

    clip = ensure_retargeted(clip_from_motion_file(args.mocap / "bandai_namco_2" / f"{WALK}.bvh"))
    args.work.mkdir(parents=True, exist_ok=True)
    clip_path = save_clip(args.work / f"{WALK}.npz", clip)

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
    ppo = {n: ppo_samples_per_second(clip_path, run, n, args.ppo_samples) for n in (1, 2)}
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
        "ppo_samples_per_s": {f"{n}_envs": v for n, v in ppo.items()},
        "ppo_config": {"n_steps": defaults.n_steps, "batch_size": defaults.batch_size, "n_epochs": defaults.n_epochs,
                       "policy_layers": list(defaults.policy_layers)},  # fmt: skip
        "ppo_samples": args.ppo_samples,
    }
    t, h = record["tracking_env"], record["humanoid_v5"]
    md = f"""# Tracking environment speed

`{record['command']}` — {record['date']}, commit {record['commit']}
Machine: {record['machine']['cpu']}, {record['machine']['cores']} cores, {record['machine']['memory_gib']} GiB
(shared with other jobs while it ran: compare the ratios, which are measured in the same run, more than the absolute numbers).

Clip: `{WALK}` ({clip.n_frames} frames, retargeted). Uniform random actions, resets counted, one process,
{args.steps} steps each.

| environment | steps/s | control step | simulated s per wall s | episodes |
|---|---|---|---|---|
| imitation/Tracking-v0 (ours) | {t['steps_per_s']:.0f} | {1e3 * ours_dt:.1f} ms (10 x 3.33 ms) | {t['simulated_s_per_wall_s']:.1f} | {ours_eps} |
| gymnasium Humanoid-v5 | {h['steps_per_s']:.0f} | {1e3 * h_dt:.1f} ms (5 x 3 ms) | {h['simulated_s_per_wall_s']:.1f} | {h_eps} |
| **ratio ours / Humanoid-v5** | **{record['ratio_steps_per_s']:.2f}** | | **{record['ratio_simulated_time']:.2f}** | |

Our step: {t['physics_only_ms_per_step']:.3f} ms of physics (mj_step x 10) + {t['python_overhead_ms_per_step']:.3f} ms of
Python (kinematics refresh, contact checks every substep, reward, {t['observation_size']}-d observation, episode bookkeeping).

PPO (default PPOConfig: n_steps {defaults.n_steps}/env, batch {defaults.batch_size}, {defaults.n_epochs} epochs, MLP
{list(defaults.policy_layers)}; torch 1 thread, CPU), collection + updates, {args.ppo_samples} samples after one warm-up rollout:

| envs | samples/s |
|---|---|
""" + "\n".join(f"| {n} ({'DummyVecEnv' if n == 1 else 'SubprocVecEnv'}) | {v:.0f} |" for n, v in ppo.items()) + f"""

At {ppo[2]:.0f} samples/s, 5M samples take {5e6 / ppo[2] / 3600:.1f} h on this machine.
"""
    j, m = write_results("env_speed", record, md, args.out)
    print(md)
    print(f"wrote {j} and {m}")


if __name__ == "__main__":
    main()
