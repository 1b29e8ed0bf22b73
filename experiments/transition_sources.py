"""What in COSMO's composition does the tracker fail on: the transition network or the re-styled
references? The physics probe of experiments/phase_retrieval.py (6 held-out walk pairs x 3 seeds; the
shipped tracker, zero-shot, performs a start, every seam and every reference's middle, if it tracks
2 s without early termination; the residual root force), every row with gait-phase retrieval and the
improved variant's clean-up:
  - COSMO as shipped: references re-styled by a donor's style, transitions by the global network;
  - COSMO with each reference keeping its own style (--style own): the references as recorded (the
    residual style transfer adds nothing), the same transitions;
  - linear: the references as recorded, the transitions linear interpolations (a rival);
  - copy-paste: the references as recorded, each transition the frames that follow the reference
    before it in its recorded clip (motion a performer made), warped and blended by the clean-up.

    python experiments/transition_sources.py [--pairs 6] [--seeds 3] [--pair-seed 1]
"""

from __future__ import annotations

from cosmo.generate import IMPROVED_PHASE_MATCH
from experiments.phase_retrieval import probe_main

PAGE = ("The transition network or the re-styled references: what the tracker fails on",
        f"Compositions with gait-phase retrieval N = {IMPROVED_PHASE_MATCH} and the improved variant's clean-up",
        "the same pairs and seeds for every row", "composition")


def variants(_) -> list[tuple[str, dict]]:
    common = {"phase_match": IMPROVED_PHASE_MATCH, "variant": "improved"}
    return [("COSMO: re-styled references, network transitions (default)", common),
            ("COSMO, own styles: recorded references, network transitions", {**common, "style": "own"}),
            ("linear: recorded references, linear transitions", {**common, "method": "linear"}),
            ("copy-paste: recorded references, recorded transitions (each reference's own next frames)",
             {**common, "method": "copy-paste"})]


def main(argv: list[str] | None = None) -> int:
    return probe_main("transition_sources", __doc__, PAGE, variants, argv, phase_match=IMPROVED_PHASE_MATCH)


if __name__ == "__main__":
    raise SystemExit(main())
