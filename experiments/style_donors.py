"""Do references re-styled by a donor of their own content perform better in physics? With --style
bank each reference takes the style of a random bank window (the paper): a walk may take the style
of a clip of raising both hands, or of a run. ComposeConfig.style_donors 'same-content' draws the
donor among windows of the reference's own content. COSMO (improved variant, gait-phase retrieval)
with each, on the same pairs and seeds as experiments/phase_retrieval.py, probed the same way: the
shipped tracker, zero-shot, performs a start (every seam and every reference's middle) if it tracks
2 s without early termination; with the residual root force.

    python experiments/style_donors.py [--pairs 6] [--seeds 3] [--pair-seed 1]
"""

from __future__ import annotations

from cosmo.generate import IMPROVED_PHASE_MATCH
from experiments.phase_retrieval import probe_main

PAGE = ("Style donors: any window, or one of the reference's own content", f"COSMO (improved variant, gait-phase retrieval N = {IMPROVED_PHASE_MATCH})",
        "the same layouts and references for both rows (the donors differ)", "style donors")


def variants(_) -> list[tuple[str, dict]]:
    phase = {"phase_match": IMPROVED_PHASE_MATCH}
    return [("any bank window (the paper, default)", {**phase, "style_donors": "any"}),
            ("a window of the reference's own content", {**phase, "style_donors": "same-content"})]


def main(argv: list[str] | None = None) -> int:
    return probe_main("style_donors", __doc__, PAGE, variants, argv, phase_match=IMPROVED_PHASE_MATCH)


if __name__ == "__main__":
    raise SystemExit(main())
