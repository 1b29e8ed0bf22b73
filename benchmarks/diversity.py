"""Diversity that counts only plausible variety, over many (s_0, s_L) pairs.

    python benchmarks/diversity.py [--pairs 10] [--samples 4] [--models models]

The paper's diversity (the std of every root-relative joint coordinate) and APD reward any
variation, including broken bodies and a character that drifts away: the VAE and GAN "win" by
metres of drift. Here every sample is first judged by the same plausibility gate
(benchmarks.generation.gate), with bounds taken from the real motion of this run (D_R walking takes),
and diversity is measured over the samples that pass only, root-relative (each frame in its own
ground frame, so drift does not count): the std of all joints (the paper's measure) and APD
between the K samples of a pair. A method whose samples fail the gate has no plausible variety to
show, whatever its raw numbers. The ungated figures (the paper's Fig 3 measure over every sample,
root-relative, and raw APD) stand beside the gated ones. Every composition rival runs as published and
as `METHOD-improved` (the same clean-up as COSMO's), so the gate judges each method's raw output and
its cleaned one. Pairs: the first `--pairs` of the committed evaluation pairs (benchmarks/pairs.json);
weights: the shipped models/ folder. Writes benchmarks/results/diversity.{md,json}.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from benchmarks.cleanup_ablation import WALKS
from benchmarks.generation.gate import Gate, gated_diversity, plausibility
from benchmarks.lib.common import REPO, RESULTS, header, provenance, tracker_label, write_results
from benchmarks.lib.generation_metrics import apd, root_relative
from benchmarks.lib.pairs import PROTOCOL, PairsError, first_pairs
from benchmarks.lib.rows import named_rows
from cosmo.data.dataset import load_dataset
from cosmo.generate import GenerateConfig, generate

#: The compared generators (benchmarks.lib.rows), labelled by their table labels.
ROWS = named_rows("cosmo", "cosmo-paper", "baseline3", "baseline3-improved", "vae", "gan", "copy-paste", "copy-paste-improved",
                  "linear", "linear-improved")


#: Beside the shipped COSMO, the same with retrieval by length alone (--phase-match 0): what the
#: gait-phase retrieval's narrower draw costs in variety.
LENGTH_ALONE = "COSMO (improved, retrieval by length alone: --phase-match 0)"


def generated(data: Path, models: Path, method: str, variant: str, start: str, end: str, seed: int,
              phase_match: int | None = None) -> np.ndarray:
    config = GenerateConfig(start=start, end=end, data=data, models=models, method=method, variant=variant, seed=seed,
                            phase_match=phase_match)
    return generate(config).positions.astype(np.float64)


def ungated_std_cm(by_pair: list[list[np.ndarray]]) -> float:
    """The paper's diversity over every sample, plausible or not: the std of every root-relative joint
    coordinate, pooled over the pairs' samples (cm)."""
    pooled = np.concatenate([root_relative(s) for seqs in by_pair for s in seqs])
    return float(pooled.reshape(len(pooled), -1).std(axis=0).mean() * 100)


def run(data: Path, models: Path, pairs: list[tuple[str, str]], samples: int) -> dict:
    ds = load_dataset(data)
    real = [ds.clip_positions(i).astype(np.float64) for i in ds.indices("ref") if ds.content[i] in WALKS and len(ds.clip_positions(i)) >= 120]
    gate = Gate.from_real(real)
    rows = {}
    runs = [(row.label, row.method, row.variant, None) for row in ROWS]
    runs.insert(1, (LENGTH_ALONE, "cosmo", "improved", 0))
    for label, method_name, variant, phase_match in runs:
        by_pair = [[generated(data, models, method_name, variant, start, end, s, phase_match) for s in range(samples)]
                   for start, end in tqdm(pairs, desc=label)]
        rows[label] = gated_diversity(by_pair, gate)
        rows[label]["apd_raw_cm"] = float(np.mean([apd(seqs) for seqs in by_pair]) * 100)
        rows[label]["diversity_std_all_cm"] = ungated_std_cm(by_pair)
        print(f"[diversity] {label}: {rows[label]}", flush=True)
    pooled_real = np.concatenate([root_relative(p) for p in real])
    mocap = {"clips": len(real), "plausible_fraction": float(np.mean([gate.passes(plausibility(p)) for p in real])),
             "diversity_std_cm": float(pooled_real.reshape(len(pooled_real), -1).std(axis=0).mean() * 100)}
    return {"protocol": PROTOCOL, "models": tracker_label(models),
            "pairs": pairs, "samples_per_pair": samples, "gate": gate.as_dict(), "rows": rows, "mocap": mocap}


def fmt(v: float | None, nd: int = 1) -> str:
    return "—" if v is None else f"{v:.{nd}f}"


def markdown(r: dict) -> str:
    g = r["gate"]
    lines = [
        "# Diversity that counts only plausible variety",
        "",
        f"{provenance(r)}, "
        f"wall time {r['wall_seconds'] / 60:.1f} min.",
        "",
        f"Benchmark protocol {r['protocol']}: the first {len(r['pairs'])} committed evaluation pairs (benchmarks/pairs.json) x "
        f"{r['samples_per_pair']} samples (seeds) per method; weights `{r['models']}/`. Plausibility gate, per sample: bone-length std "
        f"<= {g['bone_std_max_mm']:g} mm, foot skate <= {g['skate_max_mm_per_frame']:.1f} mm/frame (1.3x the D_R walks'), penetration "
        f"<= {g['penetration_max_mm']:g} mm. Gated: diversity over the samples that pass, root-relative (drift does not count). "
        "Ungated: the paper's measure (std of every root-relative joint coordinate) over every sample, and raw APD (global positions). "
        "`METHOD (improved)`: the method through COSMO's whole improved variant (its clean-up); the gate judges both.",
        "",
        "| method | samples passing the gate | bone-length std (mm) | foot skate (mm/frame) | diversity std, plausible (cm) "
        "| APD root-relative, plausible (cm) | pairs with >= 2 plausible | diversity std, all samples (cm) | raw APD, all samples (cm) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, row in r["rows"].items():
        lines.append(
            f"| {name} | {row['plausible_fraction'] * 100:.0f}% | {row['mean_bone_std_mm']:.1f} | {row['mean_skate_mm_per_frame']:.1f} | "
            f"{fmt(row['diversity_std_plausible_cm'])} | {fmt(row['apd_root_relative_plausible_cm'])} | {row['pairs_with_two_plausible']} | "
            f"{row['diversity_std_all_cm']:.1f} | {row['apd_raw_cm']:.1f} |"
        )
    m = r["mocap"]
    lines += ["", f"Real motion (D_R walks, {m['clips']} clips): {m['plausible_fraction'] * 100:.0f}% pass the gate; diversity std "
              f"{m['diversity_std_cm']:.1f} cm."]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--models", type=Path, default=REPO / "models",
                    help="a folder with every method's weights (default: the shipped models/)")
    ap.add_argument("--pairs", type=int, default=10, help="the first N of the committed evaluation pairs (benchmarks/pairs.json)")
    ap.add_argument("--samples", type=int, default=4, help="samples (seeds 0..N-1) per method and pair")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    if args.samples < 2:
        ap.error(f"--samples must be >= 2 (diversity is between samples), got {args.samples}")
    try:
        pairs = first_pairs(args.pairs)
    except PairsError as exc:
        ap.error(str(exc))
    record = {**header(), **run(args.data, args.models, pairs, args.samples)}
    record["wall_seconds"] = time.perf_counter() - t0
    write_results("diversity", record, markdown(record), args.out)
    print(markdown(record))


if __name__ == "__main__":
    main()
