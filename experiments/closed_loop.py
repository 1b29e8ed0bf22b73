"""Which parts of imitation.perform's closed loop let the tracker perform COSMO's compositions?

The loop (imitation.perform.loop) performs a composition piece by piece, each transition planned from
the state the humanoid reached. Three versions, on the same requests and seeds:
  * each transition filled once, from the state at the end of the piece before (replan_every_frames 0),
    the reference cleaned up whole (the improved variant's clean-up, its warp included);
  * the transition filled again every 5 frames from the state reached (a receding horizon, the
    reference ahead moved by the humanoid's lag), the clean-up whole;
  * the same without the clean-up's warp (the shipped default, PerformConfig.cleanup_off).
Requests: the demo's pair, as a short request (2 walk references, no sideways jitter) and as the demo's
(3 references of walking content, the default jitter). Per row: the share performed whole, frames
performed, attempts, seconds, and for the whole ones the goal error and models/judge's verdict from
frame 0 (the independent tracker; issue 50 asks it to perform 90 % of them).

    python experiments/closed_loop.py [--seeds 2] [--candidates 4] [--backtracks 1]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from benchmarks.lib.common import header, provenance, write_results
from cosmo.generate import GenerateConfig
from experiments import RESULTS
from imitation.judge import TrackerJudge
from imitation.perform import PerformConfig, PerformError, perform

START, END = "dataset-2_walk_normal_004:30", "dataset-2_walk_active_004:60"
REQUESTS = {
    "short (2 walk references, no jitter)": {"refs": 2, "content": "walk", "jitter_m": 0.0},
    "the demo's (3 references, walking content)": {"refs": 3, "content": "walk,walk-turn-left,walk-turn-right"},
}
VERSIONS = {
    "filled once, clean-up whole": {"replan_every_frames": 0, "cleanup_off": ()},
    "refilled every 5 frames, clean-up whole": {"replan_every_frames": 5, "cleanup_off": ()},
    "refilled every 5 frames, no warp (default)": {},
}


def trial(request: dict, version: dict, seed: int, base: PerformConfig, judge: TrackerJudge) -> dict:
    args = GenerateConfig(start=START, end=END, seed=seed, models=Path("models"), **request)
    config = PerformConfig(**{**vars(base), **version})
    t0 = time.perf_counter()
    try:
        performed = perform(args, config)
    except PerformError as exc:  # no draw of the first piece was performed
        return {"seed": seed, "whole": False, "frames_performed": 0, "attempts": config.candidates, "seconds": time.perf_counter() - t0,
                "error": str(exc)}
    r = performed.clip.meta["performed"]
    row = {"seed": seed, "whole": r["whole"], "frames_performed": r["frames_performed"], "frames_requested": r["frames_requested"],
           "attempts": r["attempts"], "backups": r["backups"], "seconds": r["seconds"], "goal_error": r["goal_error"],
           "plan_deviation_mm": r["plan_deviation"]["root_relative_mpjpe_mm"], "root_path_mm": r["plan_deviation"]["root_path_mm"]}
    if r["whole"]:
        v = judge.verdict(performed.clip)
        row["judge"] = {"frames_tracked": v.frames_tracked, "until_frame": v.until_frame, "passed": v.passed}
    return row


def table(results: dict) -> list[str]:
    lines = ["| request | loop | whole | frames performed (mean) | attempts (mean) | s per request | goal error (whole) | judge performs (whole) |",
             "|---|---|---|---|---|---|---|---|"]
    for request, rows_by_version in results.items():
        for version, rows in rows_by_version.items():
            whole = [r for r in rows if r["whole"]]
            goal = "; ".join(f"{r['goal_error']['root_m'] * 100:.0f} cm / {r['goal_error']['heading_deg']:.0f} deg" for r in whole) or "-"
            judged = "; ".join(f"{r['judge']['frames_tracked']} of {r['judge']['until_frame']}" for r in whole) or "-"
            lines.append(f"| {request} | {version} | {len(whole)} of {len(rows)} | {np.mean([r['frames_performed'] for r in rows]):.0f} | "
                         f"{np.mean([r.get('attempts', 0) for r in rows]):.1f} | {np.mean([r.get('seconds', 0) for r in rows]):.0f} | {goal} | {judged} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=2, help="seeds per request and version")
    p.add_argument("--candidates", type=int, default=4, help="PerformConfig.candidates")
    p.add_argument("--backtracks", type=int, default=1, help="PerformConfig.backtracks")
    a = p.parse_args(argv)
    base = PerformConfig(candidates=a.candidates, backtracks=a.backtracks)
    judge = TrackerJudge(Path("models/judge"))
    results: dict = {}
    runs = [(rq, v, s) for rq in REQUESTS for v in VERSIONS for s in range(a.seeds)]
    for request, version, seed in tqdm(runs, desc="closed loop"):
        results.setdefault(request, {}).setdefault(version, []).append(trial(REQUESTS[request], VERSIONS[version], seed, base, judge))
    record = {**header(), "start": START, "end": END, "requests": REQUESTS, "versions": VERSIONS,
              "candidates": a.candidates, "backtracks": a.backtracks, "results": results}
    lines = ["# Closed loop: which parts let the tracker perform COSMO's compositions", "", provenance(record), "",
             __doc__.split("\n\n")[0], "", f"models/tracker performs, {a.candidates} draws per piece, {a.backtracks} backtrack(s); "
             f"seeds 0-{a.seeds - 1}. The judge (models/judge) tracks each whole output from frame 0.", "", *table(results)]
    write_results("closed_loop", record, "\n".join(lines) + "\n", RESULTS)
    print("\n".join(table(results)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
