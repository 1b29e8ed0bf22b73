"""Which tracker should imitation.perform's closed loop perform with?

The loop's default performer is models/performer (the general tracker's stage 3, kept when stage 4 performed
generated motion less well). The tracker has moved on (models/tracker, now stage 5) and the improved variant
now retrieves references by heading. On the tuning requests (the demo's pair and
benchmarks.cleanup_ablation.draw_pairs(seed 0)'s first five: never the benchmark's committed pairs), 480
frames, walking content, each tracker performs every request through the loop (--candidates 4 --backtracks 1,
to fit the run in minutes): how many come out whole, and how many frames it performs before the loop gives up.

    python experiments/performer_choice.py [--seeds 1] [--trackers models/performer models/tracker]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from benchmarks.cleanup_ablation import draw_pairs
from benchmarks.generation.sequences import END, START
from benchmarks.lib.common import REPO, header, provenance, publish, table_head
from cosmo.data.dataset import load_dataset
from cosmo.generate import GenerateConfig
from experiments import RESULTS
from imitation.perform import PerformConfig, PerformError, perform

WALKING = "walk,walk-turn-left,walk-turn-right"


def performed_frames(args: GenerateConfig, config: PerformConfig) -> tuple[int, bool, float]:
    """(frames performed, whole, seconds) of one request."""
    try:
        r = perform(args, config).clip.meta["performed"]
    except PerformError:
        return 0, False, float("nan")
    return int(r["frames_performed"]), bool(r["whole"]), float(r["seconds"])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=1)
    p.add_argument("--trackers", nargs="+", type=Path, default=[Path("models/performer"), Path("models/tracker")])
    p.add_argument("--name", default="performer_choice", help="page name (one page per run)")
    p.add_argument("--out", type=Path, default=RESULTS)
    args = p.parse_args(argv)
    ds = load_dataset(REPO / "models" / "bank" / "bank.npz")
    pairs = [(START, END), *draw_pairs(ds, 5, seed=0)]
    rows = []
    for tracker in args.trackers:
        config = PerformConfig(tracker=tracker, candidates=4, backtracks=1)
        runs = [performed_frames(GenerateConfig(start=s0, end=sl, seed=seed, content=WALKING), config) for s0, sl in pairs for seed in range(args.seeds)]
        rows.append({"tracker": str(tracker), "frames": [r[0] for r in runs], "whole": [r[1] for r in runs], "seconds": [r[2] for r in runs]})
        print(rows[-1], flush=True)
    record = {**header(), "pairs": pairs, "seeds": args.seeds, "rows": rows}
    lines = ["# Which tracker performs COSMO's compositions in the closed loop", "", provenance(record), "",
             f"{len(pairs)} tuning pairs x {args.seeds} seed(s), 480 frames, walking content; imitation.perform with 4 draws a "
             "piece and 1 backtrack.", "", *table_head("tracker", "whole", "frames performed (mean of 480)", "past frame 150", "frames per request")]
    for r in rows:
        n = len(r["frames"])
        lines.append(f"| `{r['tracker']}` | {sum(r['whole'])} of {n} | {np.mean(r['frames']):.0f} | {sum(f > 150 for f in r['frames'])} of {n} | "
                     f"{', '.join(str(f) for f in r['frames'])} |")
    publish(args.name, record, "\n".join(lines) + "\n", args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
