"""Where a tracker's hinge-velocity error comes from: which body parts, and how much of it lies inside
a control step.

The reward's velocity term r_vel = exp(-k_v sum_i (dq_sim_i - dq_ref_i)^2) compares the simulated
humanoid's 48 hinge velocities at each control step (30 Hz; the instantaneous qvel of a 300 Hz
simulation) with the reference's, which are central differences of the reference's 30 Hz qpos
(sim.retarget.velocity). Per clip (default: the held-out D_R walks), one deterministic episode from
frame 0, this reports the summed squared velocity error per body part (toes, ankles, knees, hips,
trunk, arms) twice:

1. "instantaneous": the simulated qvel, as the reward reads it;
2. "control-step": the simulated qpos differenced over control steps exactly as the reference's
   velocities are (reference_smoothness.hinge_velocities: qvel_from_qpos with the retargeting's smoothing), so both sides go through the
   same estimator: a simulation that follows the reference's qpos exactly has no error.

The part of the error that the second removes is motion inside a control step (contact impacts,
servo chatter at 300 Hz) that no 30 Hz reference can show; and the velocity term each would give.

    python experiments/tracker_velocity.py [--tracker models/tracker] [--content walk] [--split ref]
        [--every 1] [--data data/bandai2.npz] [--out experiments/results]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import mujoco
import numpy as np

from benchmarks.lib.common import DEFAULT_MOCAP, REPO, header, provenance, publish
from cosmo.data.build import ensure_dataset
from experiments import RESULTS
from experiments.reference_smoothness import PARTS, hinge_parts, hinge_velocities, hinge_velocity_dofs
from imitation.env import TrackingEnv
from imitation.evaluate import LoadedPolicy, load_policy, rollout
from imitation.library import ClipFilter, gather_clips, retarget_all, save_library
from imitation.reward import velocity_error

ESTIMATORS = ("instantaneous", "control-step")


def part_errors(model: mujoco.MjModel, sim_qpos: np.ndarray, sim_qvel: np.ndarray, ref_qvel: np.ndarray, fps: float, k_v: float) -> dict:
    """Per estimator (ESTIMATORS): the mean over frames 1.. of the summed squared hinge-velocity
    error per body part against `ref_qvel` (the reference's frames matching the simulated ones,
    all (n, nv) or (n, nq)), and the velocity term it gives. Frame 0 is the reference's own state."""
    dofs, parts = hinge_velocity_dofs(model), hinge_parts(model)
    ref = ref_qvel[1:, dofs]
    sims = {"instantaneous": sim_qvel[:, dofs], "control-step": hinge_velocities(model, sim_qpos, fps, dofs)}
    out = {}
    for name, sim in sims.items():
        d2 = (sim[1:] - ref) ** 2
        out[name] = {
            "error_by_part": {p: float(d2[:, parts == p].sum(axis=1).mean()) for p in PARTS},
            "velocity_term": float(np.mean(np.exp(-k_v * velocity_error(sim[1:], ref)))),
        }
    return out


def clip_row(env: TrackingEnv, policy: LoadedPolicy, clip: int, k_v: float) -> dict:
    """One deterministic episode from frame 0 on the env's clip `clip`, and its part_errors."""
    metrics, qpos, qvel = rollout(env, policy.model, policy.stats, True, 0, clip=clip)
    ref = env.references[clip]
    start, n = int(metrics["start_frame"]), len(qpos)
    return {"normalized_return": float(metrics["normalized_return"]), "normalized_length": float(metrics["normalized_length"]),
            "frames": n, **part_errors(env.model, qpos, qvel, np.asarray(ref.qvel)[start : start + n], ref.fps, k_v)}


def markdown(record: dict) -> str:
    rows = list(record["per_clip"].values())
    lines = [
        "# Where the tracker's hinge-velocity error comes from",
        "",
        provenance(record),
        "",
        f"Tracker `{record['tracker']}`; {len(rows)} clips ({', '.join(record['filter']['content'])}, split {record['filter']['split']}), "
        "one deterministic episode each from frame 0. Error: the summed squared hinge-velocity difference ((rad/s)^2), mean over "
        "simulated frames, per body part. Instantaneous: the simulated qvel at each control step, as the reward reads it. "
        "Control-step: the simulated qpos differenced over control steps as the reference's velocities are. "
        f"Velocity term: exp(-k_v x error) averaged over frames, k_v = {record['k_v']}. Mean normalized return "
        f"{np.mean([r['normalized_return'] for r in rows]):.3f}.",
        "",
        "| estimator | velocity term | total error | " + " | ".join(PARTS) + " | ankles' share |",
        "|---|---:|---:|" + "---:|" * len(PARTS) + "---:|",
    ]
    for name in ESTIMATORS:
        by_part = {p: np.mean([r[name]["error_by_part"][p] for r in rows]) for p in PARTS}
        total = sum(by_part.values())
        lines.append(f"| {name} | {np.mean([r[name]['velocity_term'] for r in rows]):.3f} | {total:.1f} | "
                     + " | ".join(f"{by_part[p]:.1f}" for p in PARTS) + f" | {by_part['ankles'] / total:.2f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tracker", type=Path, default=REPO / "models" / "tracker")
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--content", default="walk", help="comma-separated content names")
    ap.add_argument("--split", default="ref", choices=("train", "ref", "all"))
    ap.add_argument("--every", type=int, default=1, help="every N-th matching clip")
    ap.add_argument("--work", type=Path, default=REPO / "runs" / "tracker_velocity")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    if args.every < 1:
        raise SystemExit(f"--every must be >= 1, got {args.every}")
    ensure_dataset(args.data, args.mocap)
    selection = ClipFilter(content=tuple(args.content.split(",")), split=args.split)
    clips = retarget_all(gather_clips([args.data], selection)[:: args.every], workers=2)
    args.work.mkdir(parents=True, exist_ok=True)
    library = save_library(args.work / "clips.npz", clips)
    policy = load_policy(args.tracker)
    env = TrackingEnv(clip_path=library, config=policy.train_config.env.for_evaluation())
    policy.require_fits(env)
    k_v = policy.train_config.env.reward.velocity_scale
    record = {**header(), "tracker": str(args.tracker), "filter": {"content": list(selection.content), "split": selection.split},
              "k_v": k_v, "per_clip": {name: clip_row(env, policy, k, k_v) for k, name in enumerate(env.clip_names)}}
    env.close()
    publish("tracker_velocity", record, markdown(record), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
