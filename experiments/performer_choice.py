"""Which tracker should imitation.perform's closed loop perform with?

The loop's default performer is models/performer (the general tracker's stage 3, kept when stage 4 performed
generated motion less well). The tracker has moved on (models/tracker, now stage 5) and the improved variant
now retrieves references by heading. On the tuning requests (the demo's pair and
benchmarks.cleanup_ablation.draw_pairs(seed 0)'s first five: never the benchmark's committed pairs), 480
frames, walking content, each tracker performs every request through the loop (--candidates 4 --backtracks 1,
to fit the run in minutes): how many come out whole, and how many frames it performs before the loop gives up.
With `--pairs val` the requests are start/end states of D_T's validation takes instead
(imitation.generated_library.draw_pairs(--data, "val", --val-pairs, seed 7)), composed with --data's bank:
requests that no tuning has seen.

    python experiments/performer_choice.py [--seeds 1] [--trackers models/performer models/tracker]
    python experiments/performer_choice.py --pairs val --data data/bandai2.npz --trackers ...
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
from imitation.generated_library import draw_pairs as draw_take_pairs
from imitation.perform import PerformConfig, PerformError, perform

WALKING = "walk,walk-turn-left,walk-turn-right"
#: The draw of --pairs val (imitation.generated_library.draw_pairs' seed).
VAL_DRAW_SEED = 7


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
    p.add_argument("--pairs", choices=("tuning", "val"), default="tuning",
                   help="tuning: the demo's pair and five of the bank's; val: states of D_T's validation takes of --data")
    p.add_argument("--data", type=Path, default=None, help="with --pairs val: the dataset file (cosmo.data build) they come from")
    p.add_argument("--val-pairs", type=int, default=10, help="with --pairs val: how many pairs")
    args = p.parse_args(argv)
    if args.pairs == "val":
        if args.data is None:
            p.error("--pairs val needs --data (the dataset file whose D_T validation takes the states come from)")
        if args.val_pairs < 1:
            p.error(f"--val-pairs must be >= 1, got {args.val_pairs}")
        pairs, data = [tuple(x) for x in draw_take_pairs(args.data, "val", args.val_pairs, VAL_DRAW_SEED)], args.data
    else:
        if args.data is not None:
            p.error("--data applies to --pairs val only (the tuning pairs are composed with the shipped bank)")
        pairs, data = [(START, END), *draw_pairs(load_dataset(REPO / "models" / "bank" / "bank.npz"), 5, seed=0)], None
    rows = []
    for tracker in args.trackers:
        config = PerformConfig(tracker=tracker, candidates=4, backtracks=1)
        runs = [performed_frames(GenerateConfig(start=s0, end=sl, seed=seed, content=WALKING, data=data), config)
                for s0, sl in pairs for seed in range(args.seeds)]
        rows.append({"tracker": str(tracker), "frames": [r[0] for r in runs], "whole": [r[1] for r in runs], "seconds": [r[2] for r in runs]})
        print(rows[-1], flush=True)
    record = {**header(), "pair_set": args.pairs, "pairs": pairs, "seeds": args.seeds, "rows": rows}
    lines = ["# Which tracker performs COSMO's compositions in the closed loop", "", provenance(record), "",
             f"{len(pairs)} {'tuning pairs' if args.pairs == 'tuning' else 'pairs of D_T validation takes'} x {args.seeds} seed(s), 480 frames, walking content; imitation.perform with 4 draws a "
             "piece and 1 backtrack.", "", *table_head("tracker", "whole", "frames performed (mean of 480)", "past frame 150", "frames per request")]
    for r in rows:
        n = len(r["frames"])
        lines.append(f"| `{r['tracker']}` | {sum(r['whole'])} of {n} | {np.mean(r['frames']):.0f} | {sum(f > 150 for f in r['frames'])} of {n} | "
                     f"{', '.join(str(f) for f in r['frames'])} |")
    publish(args.name, record, "\n".join(lines) + "\n", args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
