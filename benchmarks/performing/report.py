"""The performed-motion benchmark's table and page (benchmarks/performed.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from benchmarks.lib.common import provenance, table_head
from benchmarks.lib.generation_metrics import apd
from cosmo.data.clip import load_clip

KINEMATIC_COSMO = "COSMO, kinematic"


def _mean(values: list) -> float | None:
    finite = [float(v) for v in values if v is not None and np.isfinite(v)]
    return float(np.mean(finite)) if finite else None


def _apd_per_pair(rows: list[dict], work: Path, frames: dict[int, int] | None = None) -> dict[int, tuple[float, int]]:
    """{pair: (APD over the seeds' clips on their common first frames, those frames)}; `frames` caps each pair's."""
    by_pair: dict[int, list[np.ndarray]] = {}
    for r in rows:
        if r.get("clip_file"):
            by_pair.setdefault(r["pair"], []).append(np.asarray(load_clip(work / r["clip_file"]).positions, np.float64))
    out = {}
    for pair, seqs in by_pair.items():
        if len(seqs) < 2:
            continue
        n = min(len(s) for s in seqs)
        if frames is not None and pair in frames:
            n = min(n, frames[pair])
        out[pair] = (apd([s[:n] for s in seqs]), n)
    return out


def summarize(results: list[dict], work: Path) -> list[dict]:
    """One summary dict per row, in the results' row order."""
    order = list(dict.fromkeys(r["row"] for r in results))
    kinematic = [r for r in results if r["row"] == KINEMATIC_COSMO]
    table = []
    for row in order:
        mine = [r for r in results if r["row"] == row]
        measured = [r for r in mine if "measures" in r]
        performed = [r for r in mine if "performed" in r]
        whole = [r for r in performed if r["performed"]["whole"]]
        judged = whole if performed else measured
        s: dict = {"row": row, "requests": len(mine) if row != "real mocap" else None, "clips": len(measured)}
        s["whole_share"] = len(whole) / len(performed) if performed else None
        s["judge_exact_whole"] = _mean([r["measures"]["judge"]["exact_whole"] for r in judged if "measures" in r])
        s["judge_perturbed_whole"] = _mean([r["measures"]["judge"]["perturbed_whole"] for r in judged if "measures" in r])
        s["judged_clips"] = len([r for r in judged if "measures" in r])
        for key in ("root_force_ratio", "skate_mm_per_frame", "jerk_mm", "seam_jerk_mm"):
            s[key] = _mean([r["measures"][key] for r in measured])
        s["plan_deviation_mm"] = _mean([r["performed"]["plan_deviation"]["root_relative_mpjpe_mm"] for r in performed if "plan_deviation" in r["performed"]])
        s["goal_root_m"] = _mean([r["performed"]["goal_error"]["root_m"] for r in whole])
        s["goal_heading_deg"] = _mean([r["performed"]["goal_error"]["heading_deg"] for r in whole])
        s["seconds_per_clip"] = _mean([r.get("seconds") for r in mine])
        if row != "real mocap" and any(r.get("clip_file") for r in mine):
            own = _apd_per_pair(mine, work)
            base = _apd_per_pair(kinematic, work, {p: n for p, (_, n) in own.items()})
            shared = [p for p in own if p in base]
            s["apd_m"] = _mean([own[p][0] for p in shared])
            s["apd_vs_kinematic_cosmo"] = (float(np.sum([own[p][0] for p in shared]) / np.sum([base[p][0] for p in shared]))
                                           if shared and np.sum([base[p][0] for p in shared]) > 0 else None)
        table.append(s)
    return table


def fmt(v: float | None, nd: int) -> str:
    return "-" if v is None or not np.isfinite(v) else f"{v:.{nd}f}"


def _share(v: float | None) -> str:
    return "-" if v is None else f"{100 * v:.0f} %"


def markdown(record: dict) -> str:
    partial = record["n_pairs_in_file"] > len(record["pairs"])
    lines = [
        "# Performed motion: kinematic and performed clips, judged by a tracker that took no part",
        "",
        provenance(record),
        "",
        f"Benchmark protocol {record['protocol']}: {len(record['pairs'])} of the {record['n_pairs_in_file']} committed pairs "
        f"(benchmarks/pairs.json) x {record['seeds']} seeds, {record['frames']} frames, walking content"
        + (" (a partial run)" if partial else "") + f". The loop's performer: `{record['tracker']}`; the judge: `{record['judge']}`, "
        f"from frame 0, exactly and from {record['perturbed']} starts perturbed by 0.02 rad/s. Real mocap: every held-out (D_R) walk.",
        "",
        *table_head("row", "requests", "whole", "judge: whole from frame 0", f"judge: whole from {record['perturbed']} perturbed starts",
                    "F/mg", "skate (mm/frame)", "jerk", "seam jerk", "plan deviation (mm)", "goal error (m / deg)", "APD (m)",
                    "APD / kinematic COSMO's", "s per clip"),
    ]
    for s in record["table"]:
        goal = "-" if s["goal_root_m"] is None else f"{s['goal_root_m']:.2f} / {s['goal_heading_deg']:.0f}"
        judged = f"{_share(s['judge_exact_whole'])} of {s['judged_clips']}"
        lines.append(
            f"| {s['row']} | {s['requests'] if s['requests'] is not None else s['clips']} | {_share(s['whole_share'])} | {judged} | "
            f"{_share(s['judge_perturbed_whole'])} | {fmt(s['root_force_ratio'], 3)} | {fmt(s['skate_mm_per_frame'], 2)} | "
            f"{fmt(s['jerk_mm'], 2)} | {fmt(s['seam_jerk_mm'], 2)} | {fmt(s['plan_deviation_mm'], 0)} | {goal} | "
            f"{fmt(s.get('apd_m'), 3)} | {fmt(s.get('apd_vs_kinematic_cosmo'), 2)} | {fmt(s['seconds_per_clip'], 0)} |")
    lines += [
        "",
        "whole: requests the closed loop performed whole (every frame without early termination, s_L within 0.3 m and 15 deg). "
        "judge: performed rows over their whole clips, the other rows over all their clips. F/mg: mean residual root force over "
        "body weight (sim.metrics; kinematic clips retargeted first). jerk: mean over every frame; seam jerk: within 2 frames of "
        "each junction of the composition (mocap: the default layout's junction frames), mm/frame^3. APD: mean pairwise distance "
        "between the seeds' clips of a pair, over the frames both have.",
        "",
        "Targets (issue 50): whole >= 90 %; judge >= 90 % from frame 0 and >= 80 % from perturbed starts; F/mg and skate <= real "
        "mocap's; plan deviation <= 100 mm; goal error <= 0.3 m and 15 deg; APD >= 80 % of kinematic COSMO's; <= 180 s per clip.",
    ]
    return "\n".join(lines) + "\n"
