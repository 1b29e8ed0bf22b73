"""How many PPO samples/s can this machine give at all? (issue 12, item 1: >= 2.5x)

A ceiling, measured in one run, for PPO with today's learning settings (300 Hz physics, 10
epochs, minibatch 512, MLP [512, 256]: what "equal learning per sample" keeps fixed):

  1. the physics alone: mj_step x substeps per control step from states along a real walk (its
     contacts as the policy meets them), in one process, then in one process per core at once
     (how far the cores run in parallel);
  2. the PPO update alone: its wall seconds per sample at today's defaults (torch on every core,
     the env workers idle meanwhile), from a PPO run;
  3. the ceiling: samples/s <= 1 / (physics s per sample over the parallel cores + update s per
     sample), i.e. an env with no Python, no observation, no reward and no policy forward pass,
     and no cost to hand data between processes;
  4. beside it, in the same run, the previous defaults' and today's PPO samples/s
     (benchmarks/env_speed.py's first and default lever rows), and 2.5x the previous defaults.

    python experiments/throughput_ceiling.py [--states 300] [--repeats 3] [--mocap ../shared/mocap]
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from pathlib import Path

import mujoco
import numpy as np
import torch

from benchmarks.env_speed import DEFAULTS_ROW, WALK, levers, median_measurement, ppo_samples_per_second, retargeted_walk, speed_arguments
from benchmarks.lib.common import header, publish
from experiments import RESULTS
from imitation.env import TrackingEnv
from imitation.run_folder import RunFolder

#: The issue's own figure for the previous defaults' PPO samples/s (2 envs, on the machine of the time).
ISSUE_BEFORE_SAMPLES_PER_S = 657.0


def reference_states(env: TrackingEnv, n_states: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(qpos, qvel) of the reference at `n_states` frames spread over the clip."""
    frames = np.linspace(0, env.reference.n_frames - 2, n_states).round().astype(int)
    states = []
    for f in frames:
        env.reset(options={"start_frame": int(f)})
        states.append((env.data.qpos.copy(), env.data.qvel.copy()))
    return states


def physics_seconds_per_step(env: TrackingEnv, states: list, repeats: int) -> float:
    """Wall seconds of one control step's physics (mj_step with nstep=substeps, in C), from each
    reference state with zero control, `repeats` passes over the states."""
    model, data = env.model, env.data
    t0 = time.perf_counter()
    for _ in range(repeats):
        for qpos, qvel in states:
            data.qpos[:] = qpos
            data.qvel[:] = qvel
            data.ctrl[:] = 0.0
            mujoco.mj_step(model, data, env.n_substeps)
    return (time.perf_counter() - t0) / (repeats * len(states))


def _physics_worker(clip_path: str, n_states: int, repeats: int, start, out) -> None:
    torch.set_num_threads(1)
    env = TrackingEnv(clip_path=Path(clip_path))
    states = reference_states(env, n_states)
    start.wait()
    out.put(physics_seconds_per_step(env, states, repeats))


def parallel_physics(clip_path: Path, processes: int, n_states: int, repeats: int) -> list[float]:
    """Seconds per step in each of `processes` processes stepping at the same time."""
    ctx = mp.get_context("fork")
    start, out = ctx.Barrier(processes), ctx.Queue()
    procs = [ctx.Process(target=_physics_worker, args=(str(clip_path), n_states, repeats, start, out)) for _ in range(processes)]
    for p in procs:
        p.start()
    times = [out.get(timeout=600) for _ in procs]
    for p in procs:
        p.join()
    return times


def ceiling_samples_per_s(physics_s_per_step: float, parallel_speedup: float, update_s_per_sample: float) -> float:
    """Samples/s of an env that costs nothing but its physics (spread over the cores at the measured
    parallel speed-up), followed by the PPO update: 1 / (physics / speed-up + update)."""
    return 1.0 / (physics_s_per_step / parallel_speedup + update_s_per_sample)


def main() -> None:
    ap = speed_arguments(__doc__, Path("/tmp/cosmo_throughput_ceiling"), out=RESULTS)
    ap.add_argument("--states", type=int, default=300, help="reference states the physics is stepped from")
    ap.add_argument("--physics-repeats", type=int, default=10, help="passes over the states per physics measurement")
    args = ap.parse_args()
    torch.set_num_threads(1)
    cores = len(os.sched_getaffinity(0))

    _, clip_path = retargeted_walk(args.mocap, args.work)
    env = TrackingEnv(clip_path=clip_path)
    states = reference_states(env, args.states)
    lever_list = levers(clip_path)
    before, today = lever_list[0], lever_list[DEFAULTS_ROW]
    run = RunFolder(args.work / "run")

    rounds = []
    for _ in range(args.repeats):  # every measurement in each round, so that a slow spell hits all alike
        one = physics_seconds_per_step(env, states, args.physics_repeats)
        each = parallel_physics(clip_path, cores, args.states, args.physics_repeats)
        ppo_before = ppo_samples_per_second(before, run, args.ppo_samples)
        ppo_today = ppo_samples_per_second(today, run, args.ppo_samples)
        parallel = sum(one / t for t in each)  # steps/s of all the processes together, in single-process steps/s
        update_s = ppo_today["update_s"] / args.ppo_samples
        ceiling = ceiling_samples_per_s(one, parallel, update_s)
        rounds.append({"physics_ms_per_step": 1e3 * one, "physics_ms_per_step_parallel": [1e3 * t for t in each],
                       "parallel_speedup": parallel, "update_ms_per_sample": 1e3 * update_s,
                       "physics_ms_per_sample": 1e3 * one / parallel, "ceiling_samples_per_s": ceiling,
                       "before": ppo_before, "today": ppo_today,
                       "ceiling_over_before": ceiling / ppo_before["samples_per_s"],
                       "today_over_before": ppo_today["samples_per_s"] / ppo_before["samples_per_s"]})
    med = {k: float(np.median([r[k] for r in rounds])) for k in (
        "physics_ms_per_step", "parallel_speedup", "physics_ms_per_sample", "update_ms_per_sample",
        "ceiling_samples_per_s", "ceiling_over_before", "today_over_before")}
    before_sps = median_measurement([r["before"] for r in rounds])["samples_per_s"]
    today_sps = median_measurement([r["today"] for r in rounds])["samples_per_s"]
    record = {**header(), "clip": WALK, "states": args.states, "cores": cores, "ppo_samples": args.ppo_samples,
              "issue_before_samples_per_s": ISSUE_BEFORE_SAMPLES_PER_S, "median": med,
              "before_samples_per_s": before_sps, "today_samples_per_s": today_sps, "rounds": rounds}
    need_run, need_issue = 2.5 * before_sps, 2.5 * ISSUE_BEFORE_SAMPLES_PER_S
    c = med["ceiling_samples_per_s"]
    md = f"""# How many PPO samples/s this machine can give: a ceiling

`{record['command']}` — {record['date']}, commit {record['commit']}
Machine: {record['machine']['cpu']}, {cores} cores, {record['machine']['memory_gib']} GiB. Medians of {args.repeats} rounds;
every round measures everything below, in turn.

The learning settings held fixed (equal learning per sample): {today.config.env.physics_hz} Hz physics
({env.n_substeps} substeps per 1/30 s control step), {today.config.ppo.n_epochs} epochs, minibatch {today.config.ppo.batch_size},
MLP {list(today.config.ppo.policy_layers)}, {today.config.envs} envs in {today.config.workers} worker processes, torch on {today.config.torch_threads} threads in the update.

| what | per sample | |
|---|---:|---|
| physics of one control step, one process (mj_step x {env.n_substeps} from {args.states} states along `{WALK}`) | {med['physics_ms_per_step']:.3f} ms | |
| {cores} processes stepping at once: their steps together, in one process's steps | {med['parallel_speedup']:.2f}x | |
| physics per sample over the {cores} cores | {med['physics_ms_per_sample']:.3f} ms | |
| PPO update per sample (today's defaults, from a PPO run) | {med['update_ms_per_sample']:.3f} ms | |
| **ceiling: 1 / (physics + update)**: no Python, observation, reward, policy forward pass or hand-over | **{c:.0f} samples/s** | |

| PPO samples/s, same run | samples/s | x previous defaults |
|---|---:|---:|
| previous defaults (2 envs, SubprocVecEnv, torch 1 thread; env_speed.py's first row) | {before_sps:.0f} | 1.00 |
| today's defaults | {today_sps:.0f} | {med['today_over_before']:.2f} |
| the ceiling | {c:.0f} | {med['ceiling_over_before']:.2f} |
| 2.5x the previous defaults, this run | {need_run:.0f} | 2.50 |
| 2.5x the issue's figure for them ({ISSUE_BEFORE_SAMPLES_PER_S:.0f} samples/s) | {need_issue:.0f} | |

Every round: """ + "; ".join(f"ceiling {r['ceiling_samples_per_s']:.0f} ({r['ceiling_over_before']:.2f}x), today {r['today']['samples_per_s']:.0f} ({r['today_over_before']:.2f}x), physics x{r['parallel_speedup']:.2f}" for r in rounds) + """.

What is left between today's defaults and the ceiling is the env's Python (kinematics refresh, contact check,
reward, observation, bookkeeping), the policy's forward pass during collection and the hand-over between processes.
"""
    publish("throughput_ceiling", record, md, args.out)


if __name__ == "__main__":
    main()
