"""Does retrieving references by gait phase make COSMO's transitions performable?

COSMO (improved variant) composed with and without gait-phase retrieval (ComposeConfig.
phase_match: each reference among the N windows whose first frames best match the recorded take
before its gap), on the same (start, end) pairs of held-out walks and the same seeds. Each clip
is retargeted and probed as benchmarks/physics_probe does: the shipped tracker, zero-shot and
deterministic, started at every seam and in the middle of every reference, performs the start if
it tracks 2 s without early termination. Reported by the kind of start (a transition's first
frame, a reference's first frame, the middle of a reference), with the residual root force.

    python experiments/phase_retrieval.py [--pairs 6] [--seeds 3] [--pair-seed 1] [--phase-match 3]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from benchmarks.cleanup_ablation import draw_pairs
from benchmarks.lib.common import DEFAULT_MOCAP, REPO, header, publish
from cosmo.data.build import ensure_dataset
from cosmo.data.dataset import load_dataset
from cosmo.generate import GenerateConfig, generate
from experiments import RESULTS
from experiments.physics_probe import HORIZON_FRAMES, probe_starts, root_force_ratio, track_starts
from imitation.library import retarget_all, save_library

KINDS = ("transition start", "reference start", "mid-reference")


def start_kind(start: int, seams: list[int]) -> str:
    """Which piece a probe start opens: seams alternate transition, reference, ... (s_0 | T_1 | R_1 | ...)."""
    bounds = sorted(set(int(s) for s in seams))
    if start in bounds[0::2]:
        return KINDS[0]
    return KINDS[1] if start in bounds[1::2] else KINDS[2]


def run_variant(pairs: list[tuple[str, str]], seeds: int, data: Path, models: Path, tracker: Path, **settings) -> dict:
    """COSMO's clips of every pair and seed with the GenerateConfig `settings` (phase_match, content, ...),
    probed with the tracker (module docstring)."""
    from sim.humanoid import load_model

    clips = []
    for p, (s, e) in enumerate(pairs):
        for seed in range(seeds):
            c = generate(GenerateConfig(start=s, end=e, data=data, models=models, seed=seed, **settings))
            clips.append((f"pair{p}_seed{seed}", c, c.meta["seams"]))
    retargeted = retarget_all([(n, c) for n, c, _ in clips], workers=2)
    starts = [probe_starts(seams, c.n_frames) for _, c, seams in clips]
    with tempfile.TemporaryDirectory() as tmp:
        tracked = track_starts(save_library(Path(tmp) / "probe.npz", retargeted), tracker, starts)
    performed: dict[str, list[bool]] = {k: [] for k in KINDS}
    for (_, _, seams), clip_starts, clip_tracked in zip(clips, starts, tracked):
        for s, t in zip(clip_starts, clip_tracked):
            performed[start_kind(s, seams)].append(bool(t >= HORIZON_FRAMES))
    model = load_model()
    forces = [root_force_ratio(c, model) for _, c in retargeted]
    return {
        **settings,
        "performed": {k: {"rate": float(np.mean(v)), "starts": len(v)} for k, v in performed.items()},
        "performed_all": float(np.mean([x for v in performed.values() for x in v])),
        "root_force_ratio": float(np.mean(forces)),
        "root_force_per_clip": forces,
    }


def probe_table(rows: dict, first_column: str) -> list[str]:
    """The markdown table of probed variants (run_variant's records by label): performed starts by kind, root force."""
    lines = [
        f"| {first_column} | transition starts | reference starts | mid-reference | all starts | root force (m·g) |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for label, v in rows.items():
        cells = " | ".join(f"{v['performed'][k]['rate']:.0%} (of {v['performed'][k]['starts']})" for k in KINDS)
        lines.append(f"| {label} | {cells} | {v['performed_all']:.0%} | {v['root_force_ratio']:.3f} |")
    return lines


def probe_page(r: dict, title: str, generator: str, same: str, first_column: str) -> str:
    """A probe study's page: the title, provenance, what was probed (`generator`, on the record's pairs and seeds,
    `same` for every row), the table (probe_table) and the run's seconds."""
    lines = [
        f"# {title}",
        "",
        f"`{r['command']}` — {r['date']}, commit {r['commit']}, {r['machine']['cpu']} ({r['machine']['cores']} cores).",
        f"{generator}, {len(r['pairs'])} pairs of held-out walk states (`draw_pairs`, seed {r['pair_seed']}) x "
        f"{r['seeds']} seeds, {same}. The shipped tracker (`{r['tracker']}`), zero-shot, "
        f"performs a start if it tracks {HORIZON_FRAMES} frames (2 s) without early termination.",
        "",
        *probe_table(r["rows"], first_column),
        "",
        f"Seconds: {r['seconds']:.0f}.",
    ]
    return "\n".join(lines)


PAGE = ("Gait-phase retrieval and the tracker", "COSMO (improved variant)", "the same pairs and seeds for both rows", "retrieval")


def markdown(r: dict) -> str:
    return probe_page(r, *PAGE)


def probe_arguments(description: str) -> argparse.ArgumentParser:
    """The command line shared by the probe studies: data, weights, tracker, which pairs and seeds, the results folder."""
    ap = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--models", type=Path, default=REPO / "models")
    ap.add_argument("--tracker", type=Path, default=REPO / "models" / "tracker")
    ap.add_argument("--pairs", type=int, default=6)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--pair-seed", type=int, default=1, help="seed of the pair draw")
    ap.add_argument("--out", type=Path, default=RESULTS)
    return ap


def probe_study(name: str, args: argparse.Namespace, variants: list[tuple[str, dict]], render: Callable[[dict], str],
                **extra) -> int:
    """Probe every (label, GenerateConfig settings) variant on the same pairs and seeds, and write <name>.md / .json
    (rendered by `render` from the record; `extra` goes into the record)."""
    t0 = time.perf_counter()
    ensure_dataset(args.data, args.mocap)
    pairs = draw_pairs(load_dataset(args.data), args.pairs, seed=args.pair_seed)
    rows = {}
    for label, settings in variants:
        rows[label] = run_variant(pairs, args.seeds, args.data, args.models, args.tracker, **settings)
        print(label, rows[label]["performed"], f"root force {rows[label]['root_force_ratio']:.3f}", flush=True)
    record = {**header(), "pairs": pairs, "pair_seed": args.pair_seed, "seeds": args.seeds, "tracker": str(args.tracker),
              **extra, "rows": rows, "seconds": time.perf_counter() - t0}
    publish(name, record, render(record), args.out)
    return 0


def probe_main(name: str, description: str, page: tuple[str, str, str, str],
               variants: Callable[[argparse.Namespace], list[tuple[str, dict]]], argv: list[str] | None = None,
               add_arguments: Callable[[argparse.ArgumentParser], None] | None = None, **extra) -> int:
    """A probe study's whole command line: probe_arguments (plus `add_arguments`), the (label, GenerateConfig settings)
    rows `variants` makes of the parsed arguments (a ValueError it raises is a usage error), and
    probe_study writing <name>.md / .json, the page rendered by probe_page with `page` = (title, generator, same,
    first column); `extra` goes into the record."""
    ap = probe_arguments(description)
    if add_arguments is not None:
        add_arguments(ap)
    args = ap.parse_args(argv)
    try:
        rows = variants(args)
    except ValueError as exc:
        ap.error(str(exc))
    return probe_study(name, args, rows, lambda r: probe_page(r, *page), **extra)


def variants(args: argparse.Namespace) -> list[tuple[str, dict]]:
    return [("by length alone (the paper; --phase-match 0)", {"phase_match": 0}),
            (f"by gait phase too (--phase-match {args.phase_match})", {"phase_match": args.phase_match})]


def main(argv: list[str] | None = None) -> int:
    def arguments(ap: argparse.ArgumentParser) -> None:
        ap.add_argument("--phase-match", type=int, default=3, help="the phase-matched row's N")

    return probe_main("phase_retrieval", __doc__, PAGE, variants, argv, arguments)


if __name__ == "__main__":
    raise SystemExit(main())
