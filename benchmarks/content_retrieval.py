"""Does retrieving only references of the start's kind of motion make COSMO's transitions performable?

Retrieval by length (and gait phase) draws any bank window that covers the distance: a run or a
turn for a walk from one walk to another. COSMO (improved variant) with any content (the paper's
bank) against `--content walk,walk-turn-left,walk-turn-right`, and against walks alone, on the
same pairs and seeds as benchmarks/phase_retrieval.py, probed the same way: the shipped tracker,
zero-shot, performs a start (every seam and every reference's middle) if it tracks 2 s without
early termination; with the residual root force.

    python benchmarks/content_retrieval.py [--pairs 6] [--seeds 3] [--pair-seed 1]
"""

from __future__ import annotations

from benchmarks.phase_retrieval import probe_arguments, probe_study, probe_table
from benchmarks.physics_probe import HORIZON_FRAMES

WALKS = "walk,walk-turn-left,walk-turn-right"


def markdown(r: dict) -> str:
    lines = [
        "# Retrieval by content: references of the start's kind of motion",
        "",
        f"`{r['command']}` — {r['date']}, commit {r['commit']}, {r['machine']['cpu']} ({r['machine']['cores']} cores).",
        f"COSMO (improved variant, its defaults otherwise), {len(r['pairs'])} pairs of held-out walk states (`draw_pairs`, "
        f"seed {r['pair_seed']}) x {r['seeds']} seeds, the same for every row. The shipped tracker (`{r['tracker']}`), "
        f"zero-shot, performs a start if it tracks {HORIZON_FRAMES} frames (2 s) without early termination.",
        "",
        *probe_table(r["rows"], "references"),
        "",
        f"Seconds: {r['seconds']:.0f}.",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = probe_arguments(__doc__).parse_args(argv)
    variants = [("any content (the paper's bank)", {}), (f"--content {WALKS}", {"content": WALKS}), ("--content walk", {"content": "walk"})]
    return probe_study("content_retrieval", args, variants, markdown)


if __name__ == "__main__":
    raise SystemExit(main())
