"""Does holding a foot that slides across a seam as one footprint (instead of a hop) help the tracker?

Where a seam joins a transition's footprint to the next reference's a few centimetres away, the
seam's blend drags the planted foot across, and the foot lock held it as two footprints with a
hop between them (a lift of 2 cm and a slide at about 1 m/s, for 3-4 frames, while the other foot
swings: no foot on the floor). CleanupConfig.min_swing_s holds such a foot as one footprint, at the
reference's position. COSMO (improved variant, gait-phase retrieval) with min_swing_s 0 and the
default, on the same pairs and seeds as benchmarks/phase_retrieval.py, probed the same way: the
shipped tracker, zero-shot, performs a start (every seam and every reference's middle) if it tracks
2 s without early termination; with the residual root force.

    python benchmarks/seam_slides.py [--pairs 6] [--seeds 3] [--pair-seed 1] [--min-swing-s 0.2]
"""

from __future__ import annotations

from benchmarks.phase_retrieval import probe_arguments, probe_page, probe_study
from cosmo.generate import IMPROVED_PHASE_MATCH


def markdown(r: dict) -> str:
    return probe_page(
        r,
        "Feet that slide across a seam: one footprint or a hop",
        f"COSMO (improved variant, gait-phase retrieval N = {r['phase_match']})",
        "the same for both rows",
        "foot lock",
    )


def main(argv: list[str] | None = None) -> int:
    ap = probe_arguments(__doc__)
    ap.add_argument("--min-swing-s", type=float, default=0.2, help="the second row's CleanupConfig.min_swing_s")
    args = ap.parse_args(argv)
    phase = {"phase_match": IMPROVED_PHASE_MATCH}
    variants = [("every gap a step, a hop between two footprints (min_swing_s 0)", {**phase, "foot_min_swing_s": 0.0}),
                (f"a gap under {args.min_swing_s:g} s is one footprint (min_swing_s {args.min_swing_s:g})",
                 {**phase, "foot_min_swing_s": args.min_swing_s})]  # fmt: skip
    return probe_study("seam_slides", args, variants, markdown, phase_match=IMPROVED_PHASE_MATCH)


if __name__ == "__main__":
    raise SystemExit(main())
