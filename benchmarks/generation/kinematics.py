"""Study 5: kinematic plausibility of whole generated sequences on the committed evaluation pairs
(benchmarks/pairs.json x seeds), with held-out mocap (every D_R take of 120 frames or more) as the
reference row and, with --clips-dir, a folder of the user's own clips as one more row."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from benchmarks.lib.generation_metrics import junctions_of, seam_jerk
from benchmarks.lib.pairs import Pair
from benchmarks.lib.rows import method_rows
from cosmo.data.dataset import MotionDataset
from cosmo.generate import GenerateConfig, generate
from sim.metrics.kinematic import joint_metrics


def clip_measures(positions: np.ndarray, meta: dict) -> dict:
    """Foot skate, skating ratio, penetration, float, goal error and seam jerk of one sequence (30 fps)."""
    m = joint_metrics(positions, 30.0)
    # docs/DESIGN.md's goal error (NaN where a method reaches s_L by construction, or has no s_L: the page says so)
    error = meta.get("goal_error") or {"root_mm": None, "heading_deg": None}
    m["goal_root_mm"] = float("nan") if error["root_mm"] is None else error["root_mm"]
    m["goal_heading_deg"] = float("nan") if error["heading_deg"] is None else error["heading_deg"]
    m["goal_by_construction"] = float(bool(error.get("by_construction")))
    m["seam_jerk_mm"] = seam_jerk(positions, junctions_of(meta, len(positions)))
    return m


def summarise(per: list[dict]) -> dict:
    """Mean and std over sequences of every measure, and their count."""
    return ({k: float(np.nanmean([p[k] for p in per])) for k in per[0]} | {k + "_std": float(np.nanstd([p[k] for p in per])) for k in per[0]}
            | {"sequences": len(per)})


def kinematic_study(data: Path, folder: Path, ds: MotionDataset, pairs: list[Pair], seeds: int,
                    user: tuple[str, list] | None = None) -> dict:
    """Per method row (benchmarks.lib.rows; weights from --models `folder`): the mean and std over the
    pairs x seeds 0..seeds-1 of the kinematic metrics, goal error and seam jerk; `user` (its name and
    benchmarks.lib.user_clips.read_folder's clips) next; held-out mocap last."""
    rows = {}
    for row in method_rows():
        per = []
        for pair in pairs:
            for s in range(seeds):
                c = generate(GenerateConfig(start=pair.start, end=pair.end, data=data, models=folder, method=row.method, seed=s,
                                            variant=row.variant))
                per.append(clip_measures(c.positions.astype(np.float64), c.meta))
        rows[row.name] = summarise(per)
        print(f"[plausibility] {row.name}: {rows[row.name]}")
    if user is not None:
        name, clips = user
        rows[name] = summarise([clip_measures(clip.positions.astype(np.float64), {}) for _, _, _, clip in clips])
    real = []
    for i in ds.indices("ref"):
        p = ds.clip_positions(i).astype(np.float64)
        if len(p) >= 120:
            real.append(clip_measures(p, {}))
    rows["mocap (D_R)"] = summarise(real)
    return rows
