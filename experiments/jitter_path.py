"""Does bending the path through the references' sideways jitter, instead of shifting each reference
sideways by its own draw, help the tracker through the transitions?
The paper places each reference on its span shifted sideways by a seeded N(0, 0.3 m) draw (clipped at
2 std). Two neighbours' draws differ by 0.42 m std, and the transition between them (about 1 s) has to
cover that sideways: on the demo clip the pelvis moves 21 cm to the side in 12 frames (0.75 m/s sideways
at a 0.9 m/s walk) and the tracker falls there. ComposeConfig.jitter_path 'smooth' bends the path through
the same draws instead (a monotone cubic along the arc length, zero at s_0 and s_L) and places each
reference on the curve. COSMO (improved variant, gait-phase retrieval) with each, and with no jitter at
all, on the same pairs and seeds as experiments/phase_retrieval.py, probed the same way: the shipped
tracker, zero-shot, performs a start (every seam and every reference's middle) if it tracks 2 s without
early termination; with the residual root force.

    python experiments/jitter_path.py [--pairs 6] [--seeds 3] [--pair-seed 1]
"""

from __future__ import annotations

from cosmo.generate import IMPROVED_PHASE_MATCH
from experiments.phase_retrieval import probe_main

PAGE = ("Sideways jitter: each reference shifted, or the path bent", f"COSMO (improved variant, gait-phase retrieval N = {IMPROVED_PHASE_MATCH})",
        "the same draws for every row (jitter 0.3 m std but in the last row)", "placement")


def variants(_) -> list[tuple[str, dict]]:
    phase = {"phase_match": IMPROVED_PHASE_MATCH}
    return [("each reference shifted by its draw (the paper; jitter_path offset)", {**phase, "jitter_path": "offset"}),
            ("the path bent through the draws (jitter_path smooth)", {**phase, "jitter_path": "smooth"}),
            ("no jitter (jitter 0)", {**phase, "jitter_m": 0.0, "jitter_path": "smooth"})]


def main(argv: list[str] | None = None) -> int:
    return probe_main("jitter_path", __doc__, PAGE, variants, argv, phase_match=IMPROVED_PHASE_MATCH)


if __name__ == "__main__":
    raise SystemExit(main())
