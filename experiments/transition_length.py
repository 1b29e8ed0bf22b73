"""Do longer transitions help the tracker through them? Each of COSMO's transitions has
--transition frames (30 by default, 1 s) to take the body from one piece's state to the next's; the
references keep their 120 frames, so the sequence grows by (N + 1) x the change and s_L moves to where
the references and transitions naturally reach. COSMO (improved variant, gait-phase retrieval) with
20, 30 and 40-frame transitions (40: the longest gap the global network was trained on; generation
refuses longer ones since a first run of this study performed 6 % of 45-frame transition starts), on the same pairs and seeds as experiments/phase_retrieval.py, probed
the same way: the shipped tracker, zero-shot, performs a start (every seam and every reference's
middle) if it tracks 2 s without early termination; with the residual root force.

    python experiments/transition_length.py [--pairs 6] [--seeds 3] [--pair-seed 1] [--frames 20,30,40]
"""

from __future__ import annotations

from cosmo.generate import DEFAULT_TRANSITION, IMPROVED_PHASE_MATCH
from experiments.phase_retrieval import probe_main

PAGE = ("Transition length and the tracker", f"COSMO (improved variant, gait-phase retrieval N = {IMPROVED_PHASE_MATCH})",
        "the same pairs and seeds for every row (the layouts differ with the length)", "frames per transition")


def variants(args) -> list[tuple[str, dict]]:
    lengths = [int(f) for f in args.frames.split(",") if f.strip()]
    if any(n < 2 for n in lengths):
        raise ValueError(f"--frames must be >= 2 each, got {lengths}")
    phase = {"phase_match": IMPROVED_PHASE_MATCH}
    return [(f"{n}{' (default)' if n == DEFAULT_TRANSITION else ''}", {**phase, "transition": n}) for n in lengths]


def main(argv: list[str] | None = None) -> int:
    def arguments(ap) -> None:
        ap.add_argument("--frames", default="20,30,40", help="the transition lengths, in frames")

    return probe_main("transition_length", __doc__, PAGE, variants, argv, arguments, phase_match=IMPROVED_PHASE_MATCH)


if __name__ == "__main__":
    raise SystemExit(main())
