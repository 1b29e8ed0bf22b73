"""Does holding a foot that slides across a seam as one footprint (instead of a hop) help the tracker?

Where a seam joins a transition's footprint to the next reference's a few centimetres away, the
seam's blend drags the planted foot across, and the foot lock held it as two footprints with a
hop between them (a lift of 2 cm and a slide at about 1 m/s, for 3-4 frames, while the other foot
swings: no foot on the floor). CleanupConfig.min_swing_s holds such a foot as one footprint, at the
reference's position. COSMO (improved variant, gait-phase retrieval) with min_swing_s 0 and the
default, on the same pairs and seeds as experiments/phase_retrieval.py, probed the same way: the
shipped tracker, zero-shot, performs a start (every seam and every reference's middle) if it tracks
2 s without early termination; with the residual root force.

    python experiments/seam_slides.py [--pairs 6] [--seeds 3] [--pair-seed 1] [--min-swing-s 0.2]
"""

from __future__ import annotations

from cosmo.generate import IMPROVED_PHASE_MATCH
from experiments.phase_retrieval import probe_main

PAGE = ("Feet that slide across a seam: one footprint or a hop", f"COSMO (improved variant, gait-phase retrieval N = {IMPROVED_PHASE_MATCH})", "the same for both rows", "foot lock")


def variants(args) -> list[tuple[str, dict]]:
    phase = {"phase_match": IMPROVED_PHASE_MATCH}
    return [("every gap a step, a hop between two footprints (min_swing_s 0)", {**phase, "foot_min_swing_s": 0.0}),
            (f"a gap under {args.min_swing_s:g} s is one footprint (min_swing_s {args.min_swing_s:g})",
             {**phase, "foot_min_swing_s": args.min_swing_s})]


def main(argv: list[str] | None = None) -> int:
    def arguments(ap) -> None:
        ap.add_argument("--min-swing-s", type=float, default=0.2, help="the second row's CleanupConfig.min_swing_s")

    return probe_main("seam_slides", __doc__, PAGE, variants, argv, arguments, phase_match=IMPROVED_PHASE_MATCH)


if __name__ == "__main__":
    raise SystemExit(main())
