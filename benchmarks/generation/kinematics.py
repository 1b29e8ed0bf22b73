"""Study 5: kinematic plausibility of whole generated sequences on the committed evaluation pairs
(benchmarks/pairs.json x seeds), with held-out mocap (every D_R take of 120 frames or more) as the
reference row and, with --clips-dir, a folder of the user's own clips as one more row."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from benchmarks.lib.generation_metrics import junctions_of, seam_jerk
from benchmarks.lib.intervals import BOOTSTRAP_SEED, bootstrap_ci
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


#: The measures whose 95 % intervals and paired differences to COSMO the page shows.
HEADLINE = ("skate_mm_per_frame", "goal_root_mm", "seam_jerk_mm")
REFERENCE = "cosmo"
"""The row the others are compared with, pair by pair."""


def unit_means(per: list[dict], units: list) -> dict:
    """{unit: {measure: mean}} over the sequences of each unit (a pair, its seeds averaged)."""
    groups: dict = {}
    for u, m in zip(units, per):
        groups.setdefault(u, []).append(m)
    return {u: {k: float(np.nanmean([m[k] for m in ms])) for k in ms[0]} for u, ms in groups.items()}


def summarise(per: list[dict], units: list, rng: np.random.Generator) -> dict:
    """Mean and std over sequences of every measure, their count, and per HEADLINE measure the 95 %
    interval of the mean bootstrapped over `units` (the pair of each sequence; a clip of its own for mocap)."""
    means = unit_means(per, units)
    return ({k: float(np.nanmean([p[k] for p in per])) for k in per[0]} | {k + "_std": float(np.nanstd([p[k] for p in per])) for k in per[0]}
            | {"sequences": len(per), "units": len(means),
               "ci95": {k: bootstrap_ci(np.array([m[k] for m in means.values()]), rng) for k in HEADLINE}})


def paired_to_reference(per_row: dict[str, tuple[list[dict], list]], rng: np.random.Generator) -> dict[str, dict[str, dict]]:
    """Per row other than REFERENCE with pairs: per HEADLINE measure the mean over the pairs both have of
    (REFERENCE's pair mean - the row's), its 95 % interval bootstrapped over those pairs, and their count."""
    if REFERENCE not in per_row:
        return {}
    ref = unit_means(*per_row[REFERENCE])
    out = {}
    for name, (per, units) in per_row.items():
        if name == REFERENCE:
            continue
        other = unit_means(per, units)
        shared = [u for u in ref if u in other]
        out[name] = {}
        for k in HEADLINE:
            d = np.array([ref[u][k] - other[u][k] for u in shared])
            out[name][k] = {"difference": float(np.nanmean(d)) if np.isfinite(d).any() else float("nan"), "ci95": bootstrap_ci(d, rng),
                            "pairs": len(shared)}
    return out


def kinematic_study(data: Path, folder: Path, ds: MotionDataset, pairs: list[Pair], seeds: int,
                    user: tuple[str, list] | None = None) -> dict:
    """Per method row (benchmarks.lib.rows; weights from --models `folder`): the mean and std over the
    pairs x seeds 0..seeds-1 of the kinematic metrics, goal error and seam jerk, with 95 % intervals over
    the pairs; `user` (its name and benchmarks.lib.user_clips.read_folder's clips) next; held-out mocap
    last (every D_R take of 120 frames or more). Returns {"rows": ..., "paired": paired_to_reference's}."""
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    per_row: dict[str, tuple[list[dict], list]] = {}
    rows = {}
    for row in method_rows():
        per, units = [], []
        for k, pair in enumerate(pairs):
            for s in range(seeds):
                c = generate(GenerateConfig(start=pair.start, end=pair.end, data=data, models=folder, method=row.method, seed=s,
                                            variant=row.variant))
                per.append(clip_measures(c.positions.astype(np.float64), c.meta))
                units.append(k)
        per_row[row.name] = (per, units)
        rows[row.name] = summarise(per, units, rng)
        print(f"[plausibility] {row.name}: {rows[row.name]}")
    if user is not None:
        name, clips = user
        per, units = [clip_measures(clip.positions.astype(np.float64), {}) for _, _, _, clip in clips], [p for p, _, _, _ in clips]
        per_row[name] = (per, units)
        rows[name] = summarise(per, units, rng)
    real = [clip_measures(ds.clip_positions(i).astype(np.float64), {}) for i in ds.indices("ref") if len(ds.clip_positions(i)) >= 120]
    rows["mocap (D_R)"] = summarise(real, list(range(len(real))), rng)
    return {"rows": rows, "paired": paired_to_reference(per_row, rng)}
