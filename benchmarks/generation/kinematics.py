"""Study 5: kinematic plausibility of whole generated sequences, with held-out mocap as the reference row."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from benchmarks.generation.sequences import generate
from benchmarks.lib.generation_metrics import junctions_of, seam_jerk
from benchmarks.lib.rows import method_rows
from cosmo.data.dataset import MotionDataset
from sim.metrics.kinematic import joint_metrics


def kinematic_study(data: Path, folder: Path, ds: MotionDataset, samples: int) -> dict:
    """Per method row (benchmarks.lib.rows; weights from --models `folder`): the mean and std over
    `samples` seeds of the kinematic metrics, goal reach and seam jerk; held-out mocap last."""
    rows = {}
    for row in method_rows():
        per = []
        for s in range(samples):
            g = generate(data, folder, row.method, s, row.variant)
            m = joint_metrics(g["positions"], 30.0)
            # docs/DESIGN.md's goal error (NaN where a method reaches s_L by construction: the page says so)
            error = g["meta"].get("goal_error") or {"root_mm": None, "heading_deg": None}
            m["goal_root_mm"] = float("nan") if error["root_mm"] is None else error["root_mm"]
            m["goal_heading_deg"] = float("nan") if error["heading_deg"] is None else error["heading_deg"]
            m["goal_by_construction"] = float(bool(error.get("by_construction")))
            m["seam_jerk_mm"] = seam_jerk(g["positions"], junctions_of(g["meta"], len(g["positions"])))
            per.append(m)
        rows[row.name] = {k: float(np.mean([p[k] for p in per])) for k in per[0]} | {k + "_std": float(np.std([p[k] for p in per])) for k in per[0]}
        print(f"[plausibility] {row.name}: {rows[row.name]}")
    real = []
    for i in ds.indices("ref"):
        p = ds.clip_positions(i).astype(np.float64)
        if len(p) < 120:
            continue
        m = joint_metrics(p, 30.0)
        m["goal_root_mm"] = m["goal_heading_deg"] = float("nan")
        m["goal_by_construction"] = 0.0
        m["seam_jerk_mm"] = seam_jerk(p, junctions_of({}, len(p)))
        real.append(m)
    rows["mocap (D_R)"] = {k: float(np.mean([p[k] for p in real])) for k in real[0]} | {k + "_std": float(np.std([p[k] for p in real])) for k in real[0]}
    return rows
