"""How fast, and how well, does sim.retarget put real mocap on the humanoid? (issue: Retargeting)

Measures, in one run, on one core (BLAS threads = 1, process pinned to one CPU):
  1. acceptance: the real clips of benchmarks.lib.retarget_clips (20 Bandai clips, every CMU clip,
     a user-map rig) retargeted with the default settings, with sim.metrics on the result (the
     pose's fidelity to the source: benchmarks/retarget_quality.py): IK residual < 30 mm, zero joint-limit violations,
     humanoid penetration < 10 mm, and float < 10 mm on walking clips (runs and jumps float
     legitimately: reported, not judged);
  2. IK speed on all those frames (IK only: targets precomputed; the ground correction, qvel and
     FK of the full pipeline are timed separately), per variant:
       - fast: stacked position task + PostureTask, DAQP with box bounds, warm start
         (constant-velocity extrapolation) + convergence test (the default);
       - fast, previous-frame warm start (no extrapolation);
       - naive baseline: same tasks and QP, cold start from home every frame (root at the
         frame's pelvis and heading), a fixed number of iterations;
       - mink: one mink.FrameTask per body + mink.build_ik + qpsolvers(daqp), warm start +
         convergence test (the same objective; identical iterates);
     with IK iterations per frame and the time split (kinematics / task Jacobians / QP).

    python benchmarks/retarget_speed.py [--mocap ../shared/mocap] [--out benchmarks/results]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # before numpy is imported: one core

import argparse
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from benchmarks.lib.common import DEFAULT_MOCAP, RESULTS, cpu_label, header, made_by, pin_to_one_cpu, publish
from benchmarks.lib.retarget_clips import BANDAI, real_clips
from sim import humanoid
from sim.metrics import MetricsConfig, clip_metrics, format_table
from sim.retarget import RetargetConfig, retarget_clip
from sim.retarget.ik import IKSolver, IKStats
from sim.retarget.kinematics import body_positions, rest_body_positions
from sim.retarget.pipeline import check_positions, initial_targets
from sim.retarget.targets import heading_yaw

#: Clips whose float is judged (< 10 mm): walking content. CMU 02_01 and 12_01 are walks; 01_01
#: jumps (pelvis up to 1.23 m), 131_01 / 131_02 crouch and kick (toes up to 0.5 m): reported only.
WALKING = tuple(f"dataset-2_{n}" for n in BANDAI if n.startswith("walk")) + ("02_01", "12_01_walk", "user_rig_dataset-2_walk_youthful_005")
NAIVE_ITERS = 30
LIMITS = {"ik_residual_mm": 30.0, "limit_violation_fraction": 0.0, "penetration_mm": 10.0, "float_mm": 10.0}


def acceptance(clips, model) -> tuple[list[dict], str, float]:
    rows, table_rows, frames, seconds = [], [], 0, 0.0
    for name, _, clip in clips:
        t0 = time.perf_counter()
        result = retarget_clip(clip, RetargetConfig(), model=model)
        seconds += time.perf_counter() - t0
        frames += clip.n_frames
        m = clip_metrics(result.clip, MetricsConfig(also_mujoco_contacts=True), model=model)
        uniform = retarget_clip(clip, replace(RetargetConfig(), proportions="source"), model=model)
        h = m["humanoid"]
        h["ik_residual_mm_uniform_scaling"] = uniform.clip.meta["retarget"]["residual_mean_mm"]
        checks = {
            "ik_residual": h["ik_residual_mm"] < LIMITS["ik_residual_mm"],
            "no_violation": h["limit_violation_fraction"] == 0.0,
            "penetration": h["penetration_mm"] < LIMITS["penetration_mm"],
            "float": (h["float_mm"] < LIMITS["float_mm"]) if name in WALKING else None,
        }
        rows.append({"clip": name, "walking": name in WALKING, "metrics": m, "checks": checks,
                     "retarget": {k: v for k, v in result.clip.meta["retarget"].items() if k not in ("config", "targets")}})
        table_rows.append((name, m))
    return rows, format_table(table_rows), frames / seconds


def _residual_mm(model, qpos, targets) -> float:
    return float(1e3 * np.linalg.norm(body_positions(model, qpos) - targets, axis=-1).mean())


def run_variant(name: str, clips_targets, model, config: RetargetConfig, naive_iters: int | None) -> dict:
    """IK over every clip's targets; returns speed, iterations, time split and residual."""
    total = IKStats()
    residuals, frames = [], 0
    for targets in clips_targets:
        solver = IKSolver(model, config)
        if naive_iters is None:
            qpos = solver.solve_sequence(targets, heading_yaw(targets[0]))
        else:
            t0 = time.perf_counter()
            qpos = np.empty((targets.shape[0], model.nq))
            for t in range(targets.shape[0]):
                solver.reset(solver.home_at(targets[t, 0], heading_yaw(targets[t])))
                solver.set_target(targets[t])
                for _ in range(naive_iters):
                    solver.step()
                solver.stats.iterations.append(naive_iters)
                solver.stats.converged.append(False)
                qpos[t] = solver.qpos
            solver.stats.time_total_s = time.perf_counter() - t0
        s = solver.stats
        total.iterations += s.iterations
        total.converged += s.converged
        total.time_kinematics_s += s.time_kinematics_s
        total.time_tasks_s += s.time_tasks_s
        total.time_qp_s += s.time_qp_s
        total.time_total_s += s.time_total_s
        residuals.append(_residual_mm(model, qpos, targets) * targets.shape[0])
        frames += targets.shape[0]
    summary = total.summary()
    return {"variant": name, "frames": frames, "frames_per_s": frames / total.time_total_s,
            "ik_residual_mm": sum(residuals) / frames, **summary}


def speed(clips, model) -> list[dict]:
    rest_w = rest_body_positions(model)
    base = RetargetConfig()
    targets = [initial_targets(check_positions(c.positions), rest_w, base, c.contacts)[1] for _, _, c in clips]
    variants = [
        ("fast: warm start (extrapolate) + convergence [default]", base, None),
        ("fast: warm start (previous frame) + convergence", replace(base, warm_start="previous"), None),
        (f"naive: cold start from home, {NAIVE_ITERS} iterations", base, NAIVE_ITERS),
        ("mink FrameTask x21 + solve via mink.build_ik: warm start + convergence", replace(base, backend="mink"), None),
    ]
    return [run_variant(name, targets, model, cfg, iters) for name, cfg, iters in variants]


def markdown(record: dict) -> str:
    lines = [
        "# Retargeting: acceptance on real mocap, and IK speed",
        "",
        f"{made_by(record)}, "
        f"{cpu_label(record['machine'])} ({record['machine']['cores']} cores, run pinned to one: {record['cpu_pinned']}), "
        f"Python {record['machine']['python']}. Note: the machine was shared with a training job while this ran.",
        "",
        f"## Acceptance ({len(record['acceptance'])} clips, {record['acceptance_frames']} frames, default settings)",
        "",
        "Criteria: IK residual < 30 mm, no joint-limit violation, humanoid penetration < 10 mm, float < 10 mm "
        "on walking clips (runs, jumps: reported only). `h.*` are on the humanoid's foot geoms, the others on the "
        "clip's joints. F/mg, T/mgl: residual root force/torque (Coulomb contacts at the foot corners; "
        "sim.metrics.dynamics).",
        "",
        "```",
        record["acceptance_table"],
        "```",
        "",
        f"All criteria met: **{record['acceptance_pass']}**" + (f" (failing: {record['acceptance_failures']})" if record["acceptance_failures"] else ""),
        "",
        "Residual root force with MuJoCo's soft contacts evaluated at the retargeted pose as is "
        "(mj_inverse, qfrc_inverse[:6]) for comparison — the feet touch z = 0 without penetrating, so the "
        "contacts carry ~nothing and real walks 'need' about their weight:",
        "",
        "| clip | F/mg (Coulomb, reported) | F/mg (MuJoCo soft contacts as is) | IK residual mm | IK residual mm, uniform scaling only |",
        "|---|---:|---:|---:|---:|",
    ]
    for row in record["acceptance"]:
        h = row["metrics"]["humanoid"]
        lines.append(
            f"| {row['clip']} | {h['root_force_ratio']:.3f} | {h['root_force_ratio_mujoco']:.3f} | "
            f"{h['ik_residual_mm']:.1f} | {h['ik_residual_mm_uniform_scaling']:.1f} |"
        )
    lines += [
        "",
        "The last column retargets with `proportions='source'`: the clip uniformly scaled by the leg ratio and "
        "used as is. The default (`proportions='humanoid'`) keeps that scale, the root path and the ankles, and "
        "rebuilds trunk, arms, hips, knees and toes with the humanoid's own bone lengths along the source's "
        "directions (sim.retarget.targets).",
    ]
    lines += [
        "",
        f"Whole pipeline (targets, IK, toes, ground correction, qvel, FK for the residual): "
        f"**{record['pipeline_frames_per_s']:.0f} frames/s**.",
        "",
        f"## IK speed, one core ({record['speed'][0]['frames']} frames; IK only)",
        "",
        "| variant | frames/s | IK iterations/frame (mean, max) | converged | ms/frame: kinematics | Jacobians+errors | QP (assembly + DAQP) | other | IK residual mm |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for v in record["speed"]:
        lines.append(
            f"| {v['variant']} | {v['frames_per_s']:.0f} | {v['iterations_mean']:.2f}, {v['iterations_max']} | "
            f"{v['converged_fraction']:.1%} | {v['ms_per_frame_kinematics']:.3f} | {v['ms_per_frame_tasks']:.3f} | "
            f"{v['ms_per_frame_qp']:.3f} | {v['ms_per_frame_other']:.3f} | {v['ik_residual_mm']:.2f} |"
        )
    default, naive = record["speed"][0], record["speed"][2]
    lines += [
        "",
        f"Warm start + convergence test vs the naive baseline: **{default['frames_per_s'] / naive['frames_per_s']:.1f}x** "
        f"the frames/s ({default['iterations_mean']:.1f} vs {naive['iterations_mean']:.0f} QP solves per frame), "
        f"at IK residual {default['ik_residual_mm']:.2f} vs {naive['ik_residual_mm']:.2f} mm. "
        f"Target 500 frames/s: default {default['frames_per_s']:.0f} frames/s. The per-body mink.FrameTask path "
        f"gives the same iterates (same qpos up to round-off) but spends its time in 21 SE(3) frame tasks.",
        "",
        "Convergence test: stop when no body origin moved more than 0.1 mm in the last iteration, or every body "
        "origin is within 1 mm of its target, or after 20 iterations (200 on the first frame).",
    ]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    pinned = pin_to_one_cpu()
    model = humanoid.load_model(scene=True)
    with tempfile.TemporaryDirectory() as scratch:
        clips = real_clips(args.mocap, Path(scratch))
    rows, table, pipeline_fps = acceptance(clips, model)
    failures = [f"{r['clip']}:{k}" for r in rows for k, ok in r["checks"].items() if ok is False]
    record = {
        **header(),
        "cpu_pinned": pinned,
        "acceptance": rows,
        "acceptance_frames": int(sum(c.n_frames for _, _, c in clips)),
        "acceptance_table": table,
        "acceptance_pass": not failures,
        "acceptance_failures": failures,
        "pipeline_frames_per_s": pipeline_fps,
        "speed": speed(clips, model),
        "config": RetargetConfig().to_dict(),
    }
    publish("retarget_speed", record, markdown(record), args.out)


if __name__ == "__main__":
    main()
