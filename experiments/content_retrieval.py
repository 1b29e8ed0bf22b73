"""Does retrieving only references of the start's kind of motion make COSMO's transitions performable?

Retrieval by length (and gait phase) draws any bank window that covers the distance: a run or a
turn for a walk from one walk to another. COSMO (improved variant) with any content (the paper's
bank) against `--content walk,walk-turn-left,walk-turn-right`, and against walks alone, on the
same pairs and seeds as experiments/phase_retrieval.py, probed the same way: the shipped tracker,
zero-shot, performs a start (every seam and every reference's middle) if it tracks 2 s without
early termination; with the residual root force.

    python experiments/content_retrieval.py [--pairs 6] [--seeds 3] [--pair-seed 1]
"""

from __future__ import annotations

from experiments.phase_retrieval import probe_main

WALKS = "walk,walk-turn-left,walk-turn-right"
PAGE = ("Retrieval by content: references of the start's kind of motion", "COSMO (improved variant, its defaults otherwise)",
        "the same for every row", "references")


def variants(_) -> list[tuple[str, dict]]:
    return [("any content (the paper's bank)", {}), (f"--content {WALKS}", {"content": WALKS}), ("--content walk", {"content": "walk"})]


def main(argv: list[str] | None = None) -> int:
    return probe_main("content_retrieval", __doc__, PAGE, variants, argv)


if __name__ == "__main__":
    raise SystemExit(main())
