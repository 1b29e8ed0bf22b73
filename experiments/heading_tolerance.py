"""Which heading rule at retrieval lets a tracker perform COSMO's compositions further?

COSMO retrieves each reference by the distance it covers; the bank holds turning takes, and one placed on a
straight path by length alone starts up to 50-90 deg off it, leaving its transitions a turn. With
--heading-tolerance-deg T only windows whose start and end headings, placed on their span, are within T of
the path are drawn. On the tuning requests (the demo's pair and benchmarks.cleanup_ablation.draw_pairs(seed
0)'s first five: never the benchmark's committed pairs), 2 seeds each, 480 frames, walking content, the
improved variant, both the independent judge (models/judge) and the performer (models/performer) roll out
each clip from frame 0: mean frames followed, and how many clips they follow past the first reference
(frame 150) and whole.

    python experiments/heading_tolerance.py [--seeds 2]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from benchmarks.cleanup_ablation import draw_pairs
from benchmarks.generation.sequences import END, START
from benchmarks.lib.common import REPO, header, provenance, publish, table_head
from cosmo.data.dataset import load_dataset
from cosmo.generate import GenerateConfig, generate
from experiments import RESULTS

WALKING = "walk,walk-turn-left,walk-turn-right"
#: (row, GenerateConfig settings)
RULES = (
    ("by length alone (0)", {"heading_tolerance_deg": 0.0}),
    ("10 deg", {"heading_tolerance_deg": 10.0}),
    ("20 deg", {"heading_tolerance_deg": 20.0}),
    ("30 deg", {"heading_tolerance_deg": 30.0}),
    ("by length alone, walks only (no turns)", {"heading_tolerance_deg": 0.0, "content": "walk"}),
)
JUDGES = ("judge", "performer")


def main(argv: list[str] | None = None) -> int:
    from imitation.judge import TrackerJudge

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=2)
    p.add_argument("--models", type=Path, default=REPO / "models")
    p.add_argument("--out", type=Path, default=RESULTS)
    args = p.parse_args(argv)
    ds = load_dataset(args.models / "bank" / "bank.npz")
    pairs = [(START, END), *draw_pairs(ds, 5, seed=0)]
    judges = {name: TrackerJudge(args.models / name) for name in JUDGES}
    rows = []
    for label, settings in RULES:
        frames = {name: [] for name in JUDGES}
        for s0, sl in pairs:
            for seed in range(args.seeds):
                clip = generate(GenerateConfig(start=s0, end=sl, seed=seed, models=args.models, **{"content": WALKING, **settings}))
                for name, judge in judges.items():
                    frames[name].append(judge.verdict(clip).frames_tracked)
        rows.append({"rule": label, "settings": settings, "frames": frames, "last_frame": clip.n_frames - 1})
        print(label, {n: float(np.mean(v)) for n, v in frames.items()}, flush=True)
    record = {**header(), "pairs": pairs, "seeds": args.seeds, "rows": rows}
    lines = ["# Heading rule at retrieval: how far the trackers follow COSMO's compositions", "", provenance(record), "",
             f"{len(pairs)} tuning pairs (the demo's and cleanup_ablation's seed-0 draw) x {args.seeds} seeds, 480 frames, walking "
             "content, improved variant; each clip rolled out from frame 0 by models/judge and models/performer.", "",
             *table_head("rule", *[f"{n}: mean frames" for n in JUDGES], *[f"{n}: past frame 150" for n in JUDGES],
                         *[f"{n}: whole" for n in JUDGES])]
    for r in rows:
        n = len(r["frames"][JUDGES[0]])
        lines.append(f"| {r['rule']} | " + " | ".join(f"{np.mean(r['frames'][j]):.0f}" for j in JUDGES) + " | "
                     + " | ".join(f"{sum(f >= 150 for f in r['frames'][j])} of {n}" for j in JUDGES) + " | "
                     + " | ".join(f"{sum(f >= r['last_frame'] for f in r['frames'][j])} of {n}" for j in JUDGES) + " |")
    lines += ["", "Decision: the improved variant retrieves within 30 deg by default (cosmo.generate.IMPROVED_HEADING_TOLERANCE_DEG); "
              "the paper variant by length alone, as published."]
    publish("heading_tolerance", record, "\n".join(lines) + "\n", args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
