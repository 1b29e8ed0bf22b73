"""Does retargeting keep the source's pose? Fidelity against the source clip, per rig and clip.

Every clip of benchmarks.lib.retarget_clips (20 Bandai-2 clips, the CMU BVH, 131_xx and ASF/AMC
clips, a user-map rig, generated COSMO and linear-seam clips) is retargeted with each target
recipe side by side in one run:
  * "humanoid" (the default, recipe 2): legs rooted at the hips, planted ankles at the source's
    hip -> ankle vector, swing legs along the source's thigh and shank directions;
  * "source_ankles" (recipe 1, before issue 11): pelvis and ankles at the source positions;
  * "source": the clip uniformly scaled by the leg ratio, used as is.
Measured against the source clip's own positions, never the IK's targets (sim.metrics.fidelity):
segment direction error (thigh, shank, upper arm, forearm, spine; neck and foot reported), knee
and elbow bend error, stance-foot slide of the humanoid and of the source; penetration and float
of the humanoid's foot geoms against the source's joints; joint ranges (post-retarget violations
and the demand of the motion fitted without bounds, sim.metrics.limits); IK convergence
residual; whole-pipeline frames/s on one core (process pinned, BLAS threads 1). Plot: knee angle
over time, source against the humanoid of each recipe, on a Bandai walk and a CMU walk.

Acceptance, per clip, for the default recipe: mean knee and elbow bend error <= 3 deg, mean
direction error of every judged segment <= 3 deg, humanoid stance slide <= the source's + 5
mm/frame, humanoid penetration <= the source joints' + 1 mm and float <= the source joints' + 5 mm
(no new penetration or float), no joint outside its range; and >= 1,500 frames/s overall.

    python benchmarks/retarget_quality.py [--mocap ../shared/mocap] [--data data/bandai2.npz]
        [--models models] [--generated 3] [--out benchmarks/results]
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
from matplotlib.figure import Figure

from benchmarks.lib.common import DEFAULT_MOCAP, REPO, RESULTS, cpu_label, header, made_by, pin_to_one_cpu, write_results
from benchmarks.lib.retarget_clips import generated_clips, real_clips
from cosmo.data.build import ensure_dataset
from sim import humanoid
from sim.metrics import MetricsConfig, clip_metrics
from sim.metrics.fidelity import BENDS, JUDGED_SEGMENTS, interior_angle_deg
from sim.metrics.kinematic import joint_metrics
from sim.retarget import RetargetConfig, retarget_clip
from sim.retarget.kinematics import body_positions

RECIPES = ("humanoid", "source_ankles", "source")
LIMITS = {"bend_deg": 3.0, "direction_deg": 3.0, "slide_extra_mm": 5.0, "penetration_extra_mm": 1.0,
          "float_extra_mm": 5.0, "frames_per_s": 1500.0}
PLOT_CLIPS = ("dataset-2_walk_normal_001", "12_01_walk")


def measure(name: str, kind: str, clip, model) -> dict:
    """Every recipe's retarget of one clip: fidelity, slide, ground, limits, speed."""
    joints = joint_metrics(clip.positions, clip.fps)
    row = {"clip": name, "kind": kind, "frames": clip.n_frames, "joints": joints, "recipes": {}}
    knees = {"clip": interior_angle_deg(np.asarray(clip.positions, np.float64), BENDS["knee"]).tolist()}
    for recipe in RECIPES:
        t0 = time.perf_counter()
        result = retarget_clip(clip, replace(RetargetConfig(), proportions=recipe), model=model)
        seconds = time.perf_counter() - t0
        m = clip_metrics(result.clip, MetricsConfig(limit_demand=recipe == "humanoid"), model=model)["humanoid"]
        fid = m["fidelity"]
        row["recipes"][recipe] = {
            "seconds": seconds, "direction_deg": fid["direction_deg"], "direction_max_deg": fid["direction_max_deg"],
            "bend_deg": fid["bend_deg"], "bend_max_deg": fid["bend_max_deg"],
            "source_bend_deg": fid["source_bend_deg"], "humanoid_bend_deg": fid["humanoid_bend_deg"],
            "stance_slide_mm": m["stance_slide_mm"], "source_stance_slide_mm": m["source_stance_slide_mm"],
            "penetration_mm": m["penetration_mm"], "float_mm": m["float_mm"], "skate_mm_per_frame": m["skate_mm_per_frame"],
            "limit_violation_fraction": m["limit_violation_fraction"], "ik_convergence_mm": m["ik_residual_mm"],
            "limit_demand": m.get("limit_demand"), "scale": result.clip.meta["retarget"]["targets"]["scale"],
        }
        knees[recipe] = interior_angle_deg(body_positions(model, result.clip.qpos), BENDS["knee"]).tolist()
    new = row["recipes"]["humanoid"]
    row["checks"] = {
        "knee_bend": new["bend_deg"]["knee"] <= LIMITS["bend_deg"],
        "elbow_bend": new["bend_deg"]["elbow"] <= LIMITS["bend_deg"],
        "directions": max(new["direction_deg"][s] for s in JUDGED_SEGMENTS) <= LIMITS["direction_deg"],
        "stance_slide": new["stance_slide_mm"] <= new["source_stance_slide_mm"] + LIMITS["slide_extra_mm"],
        "no_new_penetration": new["penetration_mm"] <= joints["penetration_mm"] + LIMITS["penetration_extra_mm"],
        "no_new_float": new["float_mm"] <= joints["float_mm"] + LIMITS["float_extra_mm"],
        "ranges_respected": new["limit_violation_fraction"] == 0.0,
    }
    row["knee_angles_deg"] = knees if name in PLOT_CLIPS else None
    return row


def plot_knees(rows: list[dict], path: Path) -> Path:
    """Left-knee interior angle over time: source against each recipe's humanoid."""
    shown = [r for r in rows if r["knee_angles_deg"]]
    fig = Figure(figsize=(12, 3.4 * len(shown)), constrained_layout=True)
    axes = fig.subplots(len(shown), 1, squeeze=False)[:, 0]
    styles = {"clip": {"color": "black", "lw": 2.4, "label": "source clip"},
              "humanoid": {"color": "tab:green", "lw": 1.6, "label": "humanoid, recipe 2 (default)"},
              "source_ankles": {"color": "tab:red", "lw": 1.2, "ls": "--", "label": "humanoid, recipe 1 (source ankles)"}}
    for ax, row in zip(axes, shown):
        t = np.arange(row["frames"]) / 30.0
        for key, style in styles.items():
            ax.plot(t, np.asarray(row["knee_angles_deg"][key])[:, 0], **style)
        r = row["recipes"]
        ax.set_title(f"{row['clip']}: left knee (mean bend error {r['humanoid']['bend_deg']['knee']:.1f} deg "
                     f"with recipe 2, {r['source_ankles']['bend_deg']['knee']:.1f} deg with recipe 1)")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("interior knee angle (deg, 180 = straight)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    return path


def _fmt_dirs(d: dict) -> str:
    return " / ".join(f"{d[s]:.1f}" for s in (*JUDGED_SEGMENTS, "neck", "foot"))


def markdown(record: dict) -> str:
    rows = record["rows"]
    lines = [
        "# Retargeting quality: does the humanoid keep the source's pose?",
        "",
        f"{made_by(record)}, {cpu_label(record['machine'])} "
        f"({record['machine']['cores']} cores, run pinned to one: {record['cpu_pinned']}), Python {record['machine']['python']}.",
        "",
        f"{len(rows)} clips: {record['real_clips']} real ones on {len(record['rigs'])} rigs ({', '.join(record['rigs'])}) and "
        f"{len(rows) - record['real_clips']} generated. Every figure is measured against the source clip's joint "
        "positions (sim.metrics.fidelity), not against the IK's targets.",
        "",
        "## Recipes side by side (means over clips)",
        "",
        "| recipe | knee bend error (deg) | elbow bend error (deg) | direction error thigh / shank / upper arm / forearm / spine (deg) | humanoid - source stance slide (mm/frame) | frames/s (one core, whole pipeline) |",
        "|---|---:|---:|---|---:|---:|",
    ]
    for recipe in RECIPES:
        rs = [r["recipes"][recipe] for r in rows]
        dirs = " / ".join(f"{np.mean([x['direction_deg'][s] for x in rs]):.1f}" for s in JUDGED_SEGMENTS)
        slide = np.mean([x["stance_slide_mm"] - x["source_stance_slide_mm"] for x in rs])
        fps = sum(r["frames"] for r in rows) / sum(x["seconds"] for x in rs)
        label = {"humanoid": "**humanoid (recipe 2, default)**", "source_ankles": "source_ankles (recipe 1, before)",
                 "source": "source (uniform scaling)"}[recipe]
        lines.append(f"| {label} | {np.mean([x['bend_deg']['knee'] for x in rs]):.1f} | "
                     f"{np.mean([x['bend_deg']['elbow'] for x in rs]):.1f} | {dirs} | {slide:+.1f} | {fps:.0f} |")
    lines += [
        "",
        f"![knee angle over time]({record['plot']})",
        "",
        "## Every clip, default recipe",
        "",
        "Direction errors: thigh / shank / upper arm / forearm / spine / neck / foot (deg; the foot's rest pitch is "
        "calibrated to the humanoid's, so it is reported, not judged). Slide: stance-foot slide, humanoid (source), "
        "mm/frame. pen / float: humanoid foot geoms (source joints), mm. Demand: frames on which the source motion "
        "asks a joint more than 2 deg beyond the humanoid's range, and the worst joint and excess (fitted without "
        "bounds). Recipe 1's knee error beside for comparison.",
        "",
        "| clip | rig / kind | frames | knee (recipe 1) | elbow | directions | slide | pen | float | demand | IK conv. (mm) | pass |",
        "|---|---|---:|---:|---:|---|---:|---:|---:|---|---:|---|",
    ]
    for r in rows:
        n, o, j = r["recipes"]["humanoid"], r["recipes"]["source_ankles"], r["joints"]
        d = n["limit_demand"]
        demand = f"{d['fraction']:.0%}" + (f" {d['worst_joint']} {d['max_excess_deg']:.0f}°" if d["worst_joint"] else "")
        failed = [k for k, ok in r["checks"].items() if not ok]
        lines.append(
            f"| {r['clip']} | {r['kind']} | {r['frames']} | {n['bend_deg']['knee']:.1f} ({o['bend_deg']['knee']:.1f}) | "
            f"{n['bend_deg']['elbow']:.1f} | {_fmt_dirs(n['direction_deg'])} | {n['stance_slide_mm']:.1f} "
            f"({n['source_stance_slide_mm']:.1f}) | {n['penetration_mm']:.1f} ({j['penetration_mm']:.1f}) | "
            f"{n['float_mm']:.1f} ({j['float_mm']:.1f}) | {demand} | {n['ik_convergence_mm']:.1f} | "
            f"{'yes' if not failed else 'NO: ' + ', '.join(failed)} |"
        )
    failures = record["failures"]
    lines += [
        "",
        f"Whole pipeline, default recipe: **{record['frames_per_s']:.0f} frames/s** on one core "
        f"(target {LIMITS['frames_per_s']:.0f}).",
        "",
        f"All acceptance checks met: **{not failures}**" + (f" (failing: {', '.join(failures)})" if failures else ""),
        "",
        "Acceptance per clip (default recipe): knee and elbow bend error <= 3 deg, every judged segment's mean "
        "direction error <= 3 deg, stance slide <= the source's + 5 mm/frame, penetration <= the source joints' + 1 mm, "
        "float <= the source joints' + 5 mm, no joint outside its range.",
    ]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz", help="dataset for the generated clips")
    ap.add_argument("--models", type=Path, default=REPO / "models")
    ap.add_argument("--generated", type=int, default=3, help="COSMO and linear clips each (0: none)")
    ap.add_argument("--cache", type=Path, default=REPO / "runs" / "retarget_quality")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    pinned = pin_to_one_cpu()
    model = humanoid.load_model(scene=True)
    with tempfile.TemporaryDirectory() as scratch:
        clips = real_clips(args.mocap, Path(scratch))
        if args.generated:
            ensure_dataset(args.data, args.mocap)
            clips += generated_clips(args.data, args.models, args.cache, args.generated)
        rows = []
        for name, kind, clip in clips:
            rows.append(measure(name, kind, clip, model))
            n = rows[-1]["recipes"]["humanoid"]
            print(f"{name:42s} knee {n['bend_deg']['knee']:4.1f} (recipe 1 {rows[-1]['recipes']['source_ankles']['bend_deg']['knee']:4.1f})"
                  f" dirs {_fmt_dirs(n['direction_deg'])}", flush=True)
    failures = [f"{r['clip']}:{k}" for r in rows for k, ok in r["checks"].items() if not ok]
    frames_per_s = sum(r["frames"] for r in rows) / sum(r["recipes"]["humanoid"]["seconds"] for r in rows)
    if frames_per_s < LIMITS["frames_per_s"]:
        failures.append("speed")
    plot = plot_knees(rows, args.out / "retarget_quality_knees.png")
    record = {
        **header(), "cpu_pinned": pinned, "rows": rows, "rigs": sorted({r["kind"] for r in rows if r["kind"] not in ("cosmo", "linear")}),
        "real_clips": sum(r["kind"] not in ("cosmo", "linear") for r in rows), "frames_per_s": frames_per_s,
        "failures": failures, "limits": LIMITS, "plot": plot.name, "config": RetargetConfig().to_dict(),
    }
    j, m = write_results("retarget_quality", record, markdown(record), args.out)
    print(markdown(record))
    print(f"wrote {j}, {m} and {plot}")


if __name__ == "__main__":
    main()
