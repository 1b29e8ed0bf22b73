"""How good is the COSMO generator? (issue: COSMO generator)

In one run on this machine, on the held-out reference bank D_R:
  1. local composition: reconstruction error of D_R windows (mm), and how much of a
     window's root path survives a style transfer (content preservation, mm);
  2. global composition: transition error on D_R gaps of P frames (mm) for the
     default ('convex') and the paper's coefficient formula, next to straight linear
     interpolation of positions, measured on the same gaps;
  3. long-range generation: goal reach (seams at s_0 and s_L) over seeds, APD across
     seeds, and wall time of a 480-frame composition and of a route over 1500 frames.

    python benchmarks/cosmo_quality.py [--data data/bandai2.npz] [--models models]
        [--paper-model runs/global_paper/model.pt] [--seeds 10]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch

from benchmarks.lib.common import REPO, RESULTS, cpu_label, header, made_by, write_results
from cosmo.data.clip import load_clip
from cosmo.data.dataset import load_dataset
from cosmo.generate import GenerateConfig, generate
from cosmo.models.baselines.classical import ClassicalFill
from cosmo.models.batches import window_arrays
from cosmo.models.loaded import LocalModel, TransitionNet
from cosmo.models.transition import CONTEXT

START = "dataset-2_walk_normal_004:30"
END = "dataset-2_walk_active_004:60"


def joint_err_mm(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b, axis=-1).mean() * 1000)


def local_metrics(ds, local: LocalModel) -> dict:
    win, con, _ = window_arrays(ds, "ref", 120, stride=30)
    rec = local.reconstruct(win, con)
    rng = np.random.default_rng(0)
    donors = rng.permutation(len(win))
    coeffs = local.style_coefficients(win[donors], con[donors])
    moved = local.restyle(win, con, coeffs)
    return {
        "windows": int(len(win)),
        "reconstruction_mm": joint_err_mm(rec, win),
        "style_transfer_root_path_mm": float(np.linalg.norm(moved[:, :, 0, :2] - win[:, :, 0, :2], axis=-1).mean() * 1000),
        "style_transfer_pose_change_mm": joint_err_mm(moved, rec),
    }


def transition_metrics(ds, nets: dict[str, TransitionNet], gaps=(40, 30)) -> dict:
    out = {}
    for gap in gaps:
        win, _, _ = window_arrays(ds, "ref", 2 * CONTEXT + gap, stride=20)
        truth = win[:, CONTEXT : CONTEXT + gap]
        row = {"gaps": int(len(win))}
        for name, net in nets.items():
            pred = net.fill_many(win[:, :CONTEXT], win[:, CONTEXT + gap :], gap)
            row[name] = joint_err_mm(pred, truth)
        lin = ClassicalFill("linear").fill_many(win[:, :CONTEXT], win[:, CONTEXT + gap :], gap)
        row["linear interpolation"] = joint_err_mm(lin, truth)
        out[f"P={gap}"] = row
    return out


def generation_metrics(data: Path, models: Path, seeds: int, tmp: Path) -> dict:
    clips, seams_end, seams_start, times = [], [], [], []
    for s in range(seeds):
        t0 = time.perf_counter()
        c = generate(GenerateConfig(start=START, end=END, data=data, models=models, seed=s))
        times.append(time.perf_counter() - t0)
        if s == 0:
            first_meta = c.meta
        clips.append(c.positions.astype(np.float64))
        seams_end.append(c.meta["goal_reach"]["end"])
        seams_start.append(c.meta["goal_reach"]["start"])
    x = np.stack(clips)
    flat = x.reshape(len(x), -1)
    apd = np.mean([np.linalg.norm(flat[i] - flat[j]) / np.sqrt(flat.shape[1] / 3) for i in range(len(x)) for j in range(i + 1, len(x))])

    def mean_of(rows, k):
        return float(np.mean([r[k] for r in rows]))

    cli = [sys.executable, "-m", "cosmo.generate", "--data", str(data), "--models", str(models), "--start", START]
    t0 = time.perf_counter()
    subprocess.run(cli + ["--end", END, "--out", str(tmp / "cli480.npz")], check=True, capture_output=True, cwd=REPO)
    cli480 = time.perf_counter() - t0
    t0 = time.perf_counter()
    subprocess.run(cli + ["--route", "R", "--route-height-m", "16", "--out", str(tmp / "route.npz")], check=True, capture_output=True, cwd=REPO)
    cli_route = time.perf_counter() - t0
    route = load_clip(tmp / "route.npz")
    return {
        "seeds": seeds,
        "frames": int(x.shape[1]),
        "end_seam_root_mm": mean_of(seams_end, "root_mm"),
        "end_seam_joints_mm": mean_of(seams_end, "joints_mm"),
        "end_seam_heading_deg": mean_of(seams_end, "heading_deg"),
        "start_seam_joints_mm": mean_of(seams_start, "joints_mm"),
        "median_frame_step_mm": float(first_meta["goal_reach"]["median_frame_step_mm"]),
        "apd_mm": float(apd * 1000),
        "in_process_seconds_mean": float(np.mean(times)),
        "cli_seconds_480_frames": cli480,
        "cli_seconds_route": cli_route,
        "route_frames": route.n_frames,
        "route_references": len(route.meta["references"]),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--models", type=Path, default=REPO / "models")
    ap.add_argument("--paper-model", type=Path, default=REPO / "runs" / "global_paper" / "model.pt",
                    help="the paper's coefficient variant, trained for 5 epochs at stride 20")
    ap.add_argument("--convex-budget", type=Path, default=REPO / "runs" / "global_convex_budget" / "model.pt",
                    help="the default variant trained with the same 5 epochs at stride 20")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    torch.set_num_threads(1)
    ds = load_dataset(args.data)
    local = LocalModel.load(args.models / "local" / "model.pt")
    nets = {"COSMO, convex c (shipped default, 30 epochs)": TransitionNet.load(args.models / "global" / "model.pt")}
    if args.convex_budget.is_file():
        nets["COSMO, convex c (5 epochs, stride 20)"] = TransitionNet.load(args.convex_budget)
    if args.paper_model.is_file():
        nets["COSMO, paper's c (5 epochs, stride 20)"] = TransitionNet.load(args.paper_model)
    tmp = Path(REPO / "runs" / "bench_tmp")
    tmp.mkdir(parents=True, exist_ok=True)
    record = {**header(), "local": local_metrics(ds, local), "transition": transition_metrics(ds, nets),
              "generation": generation_metrics(args.data, args.models, args.seeds, tmp)}
    lm, gm = record["local"], record["generation"]
    names = list(nets) + ["linear interpolation"]
    trans_rows = "\n".join(
        f"| {name} | " + " | ".join(f"{record['transition'][p][name]:.1f}" for p in record["transition"]) + " |" for name in names
    )
    md = f"""# COSMO generator quality

{made_by(record)}
Machine: {cpu_label(record['machine'])}, {record['machine']['cores']} cores. Data: D_R of `{args.data.name}` (held out from training).

## Local composition (D_R windows of 120 frames, {lm['windows']} windows)
| measure | mm |
|---|---|
| reconstruction error (mean joint position) | {lm['reconstruction_mm']:.1f} |
| root path change under style transfer (content kept) | {lm['style_transfer_root_path_mm']:.1f} |
| pose change under style transfer (style applied) | {lm['style_transfer_pose_change_mm']:.1f} |

## Global composition: transition error on held-out D_R gaps (mean joint error, mm)
| method | """ + " | ".join(record["transition"]) + """ |
|---|""" + "---|" * len(record["transition"]) + f"""
{trans_rows}

## Long-range generation ({gm['frames']} frames, 3 references, {gm['seeds']} seeds, {START} -> {END})
| measure | value |
|---|---|
| end seam: root position error of the last generated frame vs s_L | {gm['end_seam_root_mm']:.0f} mm |
| end seam: mean joint error vs s_L | {gm['end_seam_joints_mm']:.0f} mm |
| end seam: heading error vs s_L | {gm['end_seam_heading_deg']:.1f} deg |
| start seam: mean joint error of the first generated frame vs s_0 | {gm['start_seam_joints_mm']:.0f} mm |
| median frame-to-frame joint motion (for scale) | {gm['median_frame_step_mm']:.0f} mm |
| APD across seeds (same s_0, s_L) | {gm['apd_mm']:.0f} mm |
| generation in process (mean over seeds) | {gm['in_process_seconds_mean']:.2f} s |
| `python -m cosmo.generate`, 480 frames, wall time incl. start-up | {gm['cli_seconds_480_frames']:.2f} s |
| `python -m cosmo.generate --route R`, {gm['route_frames']} frames, {gm['route_references']} references | {gm['cli_seconds_route']:.2f} s |

The output's first and last frames are s_0 and s_L exactly; the seams measure how close the
transitions bring the motion to them before that frame.
"""
    write_results("cosmo_quality", record, md, args.out)
    print(md)


if __name__ == "__main__":
    main()
