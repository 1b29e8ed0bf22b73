"""Which parts of COSMO's clean-up help the tracker, and which hurt it? The physics probe of
experiments/phase_retrieval.py (6 held-out walk pairs x 3 seeds; the shipped tracker, zero-shot,
performs a start, every seam and every reference's middle, if it tracks 2 s without early
termination; the residual root force) on COSMO's improved variant with every clean-up part, then
with one part switched off at a time (GenerateConfig.no_cleanup; the same layouts, references and
styles in every row). benchmarks/cleanup_ablation.py measures the same parts kinematically, on
seed 0 of its pairs only in its physics column.

    python experiments/cleanup_probe.py [--pairs 6] [--seeds 3] [--pair-seed 1] [--parts warp,trunk,smooth,seams]
"""

from __future__ import annotations

from cosmo.generate import CLEANUP_PARTS, IMPROVED_PHASE_MATCH
from experiments.phase_retrieval import probe_main

PAGE = ("COSMO's clean-up, part by part, in physics", f"COSMO (improved variant, gait-phase retrieval N = {IMPROVED_PHASE_MATCH})",
        "the same layouts, references and styles for every row", "clean-up")


def variants(args) -> list[tuple[str, dict]]:
    parts = [p.strip() for p in args.parts.split(",") if p.strip()]
    unknown = sorted(set(parts) - set(CLEANUP_PARTS))
    if unknown:
        raise ValueError(f"unknown clean-up part(s) {unknown}; choose from {list(CLEANUP_PARTS)}")
    phase = {"phase_match": IMPROVED_PHASE_MATCH}
    return [("every part (the default)", phase)] + [(f"without {p}", {**phase, "no_cleanup": (p,)}) for p in parts]


def main(argv: list[str] | None = None) -> int:
    def arguments(ap) -> None:
        ap.add_argument("--parts", default="warp,trunk,smooth,seams", help=f"the parts switched off one at a time, of {CLEANUP_PARTS}")

    return probe_main("cleanup_probe", __doc__, PAGE, variants, argv, arguments, phase_match=IMPROVED_PHASE_MATCH)


if __name__ == "__main__":
    raise SystemExit(main())
