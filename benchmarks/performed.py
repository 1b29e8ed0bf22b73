"""Motion the humanoid performs: COSMO and linear seams, kinematic and performed through imitation.perform's
closed loop, against real mocap, judged by a tracker that took no part (models/judge).

The requests are the committed evaluation pairs (benchmarks/pairs.json: 10 held-out start/end pairs of
walking content) x --seeds seeds, 480 frames, walking content. For each, the method's kinematic clip
(cosmo.generate) and the clip the humanoid performed for it (imitation.perform, the shipped loop and
performer); the real-mocap row is every held-out (D_R) walk. Per row:

  * whole: the share of requests the loop performed whole (every frame, s_L within its goal bound);
  * the independent verdict: the share of clips models/judge performs whole from frame 0, exactly, and
    the share of its rollouts from 10 perturbed starts (0.02 rad/s) that do (performed rows: over the
    whole ones);
  * root force (F/mg), foot skate (mm/frame), mean jerk and seam jerk (mm/frame^3), plan deviation
    (root-relative MPJPE against the open-loop plan, mm), goal error at s_L (m, degrees), diversity across
    seeds (APD, m, over the frames both seeds performed) against kinematic COSMO's on the same frames,
    and seconds per clip.

Every request and every clip's measures are cached under --work, so an interrupted run resumes where it
stopped; a partial run (--pairs N) writes its page as such.

    python benchmarks/performed.py [--seeds 2] [--pairs 10] [--rows ...] [--work runs/performed]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from benchmarks.lib.common import RESULTS, header, publish
from benchmarks.lib.pairs import PAIRS_FILE, PROTOCOL, load_pairs
from benchmarks.performing.measures import Judge, measured
from benchmarks.performing.report import markdown, summarize
from benchmarks.performing.requests import ROWS, run_request
from cosmo.data.clip import load_clip
from cosmo.paths import relative_paths
from imitation.perform import PerformConfig

REPO = Path(__file__).resolve().parents[1]


def mocap_clips(data: Path, work: Path) -> list[Path]:
    """Every held-out walk of `data`, written once into the work folder: the clip files."""
    from cosmo.data.clip import save_clip
    from cosmo.data.dataset import load_dataset

    ds = load_dataset(data)
    out = []
    for i in ds.indices("ref"):
        if ds.content[i] != "walk":
            continue
        path = work / "mocap" / f"{ds.names[i]}.npz"
        if not path.is_file():
            path.parent.mkdir(parents=True, exist_ok=True)
            save_clip(path, ds.to_clip(int(i), str(data)))
        out.append(path)
    return out


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=2, help="seeds per pair (0..N-1)")
    p.add_argument("--pairs", type=int, default=None, help="only the first N pairs of the pair file (a partial run; default: all)")
    p.add_argument("--pairs-file", type=Path, default=PAIRS_FILE, help="the evaluation pairs (benchmarks/pairs.json)")
    p.add_argument("--rows", nargs="+", default=list(ROWS), choices=list(ROWS), help="generated rows (real mocap is always added)")
    p.add_argument("--frames", type=int, default=480, help="frames per request, s_0 and s_L included")
    p.add_argument("--models", type=Path, default=REPO / "models", help="weights and bank (cosmo.generate --models)")
    p.add_argument("--data", type=Path, default=None, help="dataset whose D_R is the bank (default: the bank shipped in --models)")
    p.add_argument("--tracker", type=Path, default=REPO / "models" / "performer", help="the performer the closed loop uses")
    p.add_argument("--judge", type=Path, default=REPO / "models" / "judge", help="the independent judge")
    p.add_argument("--perturbed", type=int, default=10, help="judge rollouts from perturbed starts per clip")
    p.add_argument("--work", type=Path, default=REPO / "runs" / "performed", help="cache of requests and measures")
    p.add_argument("--out", type=Path, default=RESULTS, help="results folder")
    args = p.parse_args(argv)
    for name in ("seeds", "frames"):
        if getattr(args, name) < 1:
            p.error(f"--{name} must be >= 1")
    for name in ("tracker", "judge"):
        if not (getattr(args, name) / "final_model.zip").is_file():
            p.error(f"--{name} {getattr(args, name)}: no final_model.zip there (a trained run folder)")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    t0 = time.perf_counter()
    pairs = load_pairs(args.pairs_file)
    chosen = pairs[: args.pairs] if args.pairs else pairs
    config = PerformConfig(tracker=args.tracker)
    judge = Judge(args.judge, args.perturbed)
    results = []
    for index, pair in enumerate(chosen):  # pair by pair, so that a partial run has every row of its first pairs
        for seed in range(args.seeds):
            for row in args.rows:
                record = run_request(row, index, pair, seed, args.work, args.models, args.data, args.frames, config)
                if record["clip_file"] is not None:
                    path = args.work / record["clip_file"]
                    record["measures"] = measured(load_clip(path), path, judge)
                results.append(record)
                print(row, index, seed, record.get("performed", {}).get("whole"), record.get("measures", {}).get("judge"), flush=True)
    data = args.data or args.models / "bank" / "bank.npz"
    for path in mocap_clips(data, args.work):
        results.append({"row": "real mocap", "clip_file": str(path.relative_to(args.work)), "measures": measured(load_clip(path), path, judge)})
    record = {**header(), "protocol": PROTOCOL, "pairs": [vars(q) for q in chosen], "n_pairs_in_file": len(pairs), "seeds": args.seeds,
              "frames": args.frames, "tracker": str(args.tracker), "judge": str(args.judge), "perturbed": args.perturbed, "results": results}
    record["table"] = summarize(results, args.work)
    record["wall_seconds"] = time.perf_counter() - t0
    record = relative_paths(record, REPO)  # a page names files (the tracker, the judge) as a checkout beside it would
    publish("performed", record, markdown(record), args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
