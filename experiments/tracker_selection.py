"""Which trained tracker to ship? Score candidates on the training distribution, nothing held out.

A retrain replaces models/tracker only by a rule written before it is evaluated; this benchmark is
that rule's criterion. Every candidate (a run folder or an export, its final or in-training-best
weights) is rolled out from frame 0, one deterministic episode per clip (imitation.evaluate), on
every clip of the training set that matches --content (default: all D_T walks, the training
counterpart of the held-out D_R walks that item 3's targets are on), side by side in one run. The
first candidate is the baseline: each other row gives its return minus the baseline's and whether
that difference reaches --margin. Only the winner is then evaluated held out (benchmarks/tracker.py),
so the held-out clips never choose between candidates.

Why all walks and not benchmarks/tracker.py's 20-clip D_T sample (walks and turns): on 2026-12-18 that
sample ranked a seed-0 6.5M-sample retrain above the shipped tracker (0.592 against 0.581) while the
held-out walks ranked it below (0.582 against 0.645); the 91 D_T walks put the shipped tracker above
it and above every other retrain, as the held-out walks do (tracker_selection.md). They do not order
the retrains among themselves as the held-out walks do: differences under ~0.01 are noise.

    python experiments/tracker_selection.py --candidate shipped=models/tracker \\
        --candidate retrain=runs/tracker8 [--candidate retrain-best=runs/tracker8@best] \\
        [--content walk] [--split train] [--margin 0.01] [--every 1] [--out experiments/results]
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import get_args

from benchmarks.lib.common import DEFAULT_MOCAP, REPO, header, provenance, publish
from cosmo.data.build import ensure_dataset
from experiments import RESULTS
from imitation.config import ModelChoice
from imitation.library import ClipFilter
from imitation.run_folder import RunFolder, trained_samples
from imitation.selection import score_weights, selection_library

WEIGHTS = get_args(ModelChoice)


@dataclass(frozen=True)
class Candidate:
    label: str
    run: Path
    weights: str


def parse_candidate(spec: str) -> Candidate:
    """LABEL=RUN or LABEL=RUN@WEIGHTS (WEIGHTS one of final, best, latest)."""
    label, sep, rest = spec.partition("=")
    if not sep or not label or not rest:
        raise SystemExit(f"--candidate {spec!r}: expected LABEL=RUN_DIR or LABEL=RUN_DIR@WEIGHTS")
    run, _, weights = rest.partition("@")
    weights = weights or "final"
    if weights not in WEIGHTS:
        raise SystemExit(f"--candidate {spec!r}: unknown weights {weights!r}; choose one of {', '.join(WEIGHTS)}")
    if not Path(run).is_dir():
        raise SystemExit(f"--candidate {spec!r}: no such run folder {run}")
    return Candidate(label, Path(run), weights)


def score(candidate: Candidate, library: Path) -> dict:
    model, stats = RunFolder(candidate.run.resolve()).model_files(candidate.weights)
    return {"run": str(candidate.run), "weights": candidate.weights, "samples": trained_samples(model),
            **score_weights(candidate.run, model, stats, library)}


def markdown(record: dict) -> str:
    rows = record["candidates"]
    base_label = next(iter(rows))
    base = rows[base_label]["summary"]["normalized_return"]
    lines = [
        "# Tracker selection on the training distribution",
        "",
        provenance(record),
        "",
        f"{record['clips']} training clips ({', '.join(record['filter']['content'])}, split {record['filter']['split']}), "
        f"from frame 0, one deterministic episode each. Baseline: **{base_label}**; margin {record['margin']}.",
        "",
        "| candidate | run (weights) | samples | success | normalized return | minus the baseline | reaches the margin | "
        "normalized length | G-MPJPE (mm) | action components at the bound |",
        "|---|---|---:|---:|---:|---:|---|---:|---:|---:|",
    ]
    for label, r in rows.items():
        s = r["summary"]
        diff = s["normalized_return"] - base
        verdict = "(baseline)" if label == base_label else ("yes" if diff >= record["margin"] else "no")
        lines.append(f"| {label} | `{r['run']}` ({r['weights']}) | {r['samples']:,} | {s['success_rate']:.0%} | "
                     f"{s['normalized_return']:.3f} | {diff:+.3f} | {verdict} | {s['normalized_length']:.3f} | "
                     f"{s['g_mpjpe_mm']:.0f} | {s['action_bound_fraction']:.3f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--candidate", action="append", default=[], help="LABEL=RUN_DIR[@final|best|latest]; "
                    "the first is the baseline (default: shipped=models/tracker)")
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--content", default="walk", help="comma-separated content names of the clips scored")
    ap.add_argument("--split", default="train", choices=("train",), help="only training clips: the held-out ones must not choose")
    ap.add_argument("--every", type=int, default=1, help="score every N-th matching clip (1: all)")
    ap.add_argument("--margin", type=float, default=0.01, help="return a candidate must beat the baseline by")
    ap.add_argument("--work", type=Path, default=REPO / "runs" / "tracker_selection")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--name", default="tracker_selection", help="results file stem")
    args = ap.parse_args(argv)
    candidates = [parse_candidate(c) for c in (args.candidate or [f"shipped={REPO / 'models' / 'tracker'}"])]
    if len({c.label for c in candidates}) != len(candidates):
        raise SystemExit(f"--candidate labels must differ, got {[c.label for c in candidates]}")
    if args.every < 1:
        raise SystemExit(f"--every must be >= 1, got {args.every}")
    ensure_dataset(args.data, args.mocap)
    selection = ClipFilter(content=tuple(args.content.split(",")), split=args.split)
    library, names = selection_library(args.data, selection, args.every, args.work)
    record = {**header(), "filter": {"content": list(selection.content), "split": selection.split}, "every": args.every,
              "clips": len(names), "margin": args.margin, "candidates": {}}
    for c in candidates:
        record["candidates"][c.label] = score(c, library)
        s = record["candidates"][c.label]["summary"]
        print(f"{c.label}: return {s['normalized_return']:.3f}, success {s['success_rate']:.2f}", flush=True)
    publish(args.name, record, markdown(record), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
