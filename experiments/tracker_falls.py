"""Which held-out walks do the trackers fall on? The D_R walks by walking speed, beside each tracker's falls.

Reads the held-out rows of tracker_recipe pages (experiments/results/<name>.json: each tracker's
per-walk success from frame 0) and the walks themselves (their mean horizontal root speed over the
clip, m/s, from the dataset's world positions, Z up), and lists every walk from the fastest down with
the trackers that fall on it, so that a gap in held-out return reads as a kind of motion or as chance.
No rollout is run: the figures are those of the pages named.

    python experiments/tracker_falls.py [--page tracker_recipe --page tracker_recipe_selection_seed1 ...]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from benchmarks.lib.common import DEFAULT_MOCAP, REPO, header, provenance, publish
from benchmarks.tracker import GROUPS, HELD_OUT_WALKS, fallen_clips
from cosmo.data.build import ensure_dataset
from experiments import RESULTS
from imitation.library import ClipFilter, gather_clips
from imitation.recipe import RecipeConfig

PAGES = ("tracker_recipe", "tracker_recipe_wall_schedule", "tracker_recipe_selection_seed1")


def walk_speeds(data: Path, selection: ClipFilter = GROUPS[HELD_OUT_WALKS]) -> dict[str, float]:
    """Mean horizontal speed (m/s) of the root joint over each clip of `data` that `selection` keeps
    (default: the held-out D_R walks)."""
    out = {}
    for name, clip in gather_clips([data], selection):
        step_m = np.linalg.norm(np.diff(clip.positions[:, 0, :2], axis=0), axis=1)
        out[name] = float(step_m.mean() * clip.fps)
    return out


def page_falls(path: Path) -> dict[str, list[str]]:
    """{tracker label: the walks it does not finish} of one tracker_recipe page's JSON."""
    if not path.is_file():
        raise SystemExit(f"--page: no results file {path}")
    record = json.loads(path.read_text())
    if "trackers" not in record:
        raise SystemExit(f"--page: {path} is not a tracker_recipe page (no 'trackers')")
    return {label: fallen_clips(row) for label, row in record["trackers"].items()}


def fallen(falls: dict[str, dict[str, list[str]]]) -> list[str]:
    """Every fall of every tracker of every page (a walk once per tracker that falls on it)."""
    return [n for trackers in falls.values() for fell in trackers.values() for n in fell]


def speed_split(speeds: dict[str, float], falls: dict[str, dict[str, list[str]]]) -> dict:
    """Falls on the walks faster than the median speed against the slower ones, and the chance that
    the distinct walks fallen on land that many or more among the faster ones if they were any
    walks (hypergeometric tail): a fixed split, not one chosen from where the falls are."""
    from scipy.stats import hypergeom

    median = float(np.median(list(speeds.values())))
    fast = {n for n, v in speeds.items() if v > median}
    every = fallen(falls)
    distinct = set(every)
    hits = len(distinct & fast)
    p = float(hypergeom.sf(hits - 1, len(speeds), len(fast), len(distinct))) if distinct else 1.0
    return {"median_mps": median, "fast": len(fast), "slow": len(speeds) - len(fast), "falls_fast": sum(n in fast for n in every),
            "falls_slow": sum(n not in fast for n in every), "distinct": len(distinct), "distinct_fast": hits, "p_chance": p}


def markdown(record: dict) -> str:
    speeds, falls = record["speeds_mps"], record["falls"]
    columns = [f"{page}: {label}" for page, trackers in falls.items() for label in trackers]
    lines = ["# Held-out falls by walking speed", "", provenance(record), "",
             f"The {len(speeds)} held-out D_R walks, fastest first (mean horizontal root speed); x: the tracker falls on it "
             "from frame 0 (the pages' own rollouts).", "",
             "| walk | speed (m/s) | " + " | ".join(f"`{c}`" for c in columns) + " |", "|---|---:|" + "---|" * len(columns)]
    for name in sorted(speeds, key=lambda n: -speeds[n]):
        marks = ["x" if name in fell else "" for trackers in falls.values() for fell in trackers.values()]
        lines.append(f"| {name} | {speeds[name]:.2f} | " + " | ".join(marks) + " |")
    s = record["split"]
    lines += ["", f"Falls: {s['falls_fast']} on the {s['fast']} walks faster than the median speed ({s['median_mps']:.2f} m/s), "
              f"{s['falls_slow']} on the {s['slow']} others. Of the {s['distinct']} distinct walks fallen on, {s['distinct_fast']} are "
              f"among the faster ones; if they were any {s['distinct']} of the {len(speeds)} walks, that many or more would be "
              f"faster with probability {s['p_chance']:.3f} (hypergeometric).", "",
              "The trackers' training clips (D_T) faster than that median: "
              + ", ".join(f"{c} {share:.0%}" for c, share in s.get("training_share_fast", {}).items()) + "."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--page", action="append", default=[], help=f"tracker_recipe results page name (default: {', '.join(PAGES)})")
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--results", type=Path, default=RESULTS, help="folder the pages are read from")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--name", default="tracker_falls")
    args = ap.parse_args(argv)
    falls = {page: page_falls(args.results / f"{page}.json") for page in (args.page or PAGES)}
    ensure_dataset(args.data, args.mocap)
    speeds = walk_speeds(args.data)
    unknown = sorted(set(fallen(falls)) - set(speeds))
    if unknown:
        raise SystemExit(f"the pages name walks that are not held-out D_R walks of {args.data}: {unknown}")
    split = speed_split(speeds, falls)
    training = {c: walk_speeds(args.data, ClipFilter(content=(c,), split="train")) for c in RecipeConfig.content}
    split["training_share_fast"] = {c: float(np.mean([v > split["median_mps"] for v in t.values()])) for c, t in training.items()}
    record = {**header(), "pages": list(falls), "speeds_mps": speeds, "falls": falls, "split": split}
    publish(args.name, record, markdown(record), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
