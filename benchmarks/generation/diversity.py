"""Study 1: plausible diversity against the fraction of COSMO's memory bank.

At each fraction f (budget.fractions) the shipped networks compose, and COSMO and copy-paste
retrieve from a seeded f of D_R. The VAE and GAN have no bank, so they are not in this sweep.

The paper's other sweep, over the fraction of the networks' training data, is not run: at the
shipped budget (the VAE and GAN trained to a plateau, 47 and 74 min on all the data, the same
optimisation steps at every fraction) it would train for about 8 h a run, and at a tenth of that
budget it measured nothing (COSMO 4.815 cm at every fraction). The shipped networks' diversity,
gated and ungated, against every rival is benchmarks/diversity.py's.

Samples: budget.pairs (s_0, s_L) pairs (generation_quality's pair and pairs drawn from held-out
walking takes) x budget.samples seeds. The pair states are written as clip files, so that the bank
sweep does not have to keep their takes in the bank. Every sample passes the plausibility gate
(benchmarks.generation.gate) before it counts; diversity is the root-relative std over the
plausible samples and APD within each pair's plausible samples.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from benchmarks.cleanup_ablation import WALKS, draw_pairs
from benchmarks.generation.budget import Budget
from benchmarks.generation.cache import models_folder
from benchmarks.generation.gate import Gate, gated_diversity, plausibility
from benchmarks.generation.rivals import fraction_dataset
from benchmarks.generation.sequences import END, START
from benchmarks.lib.generation_metrics import diversity_std
from cosmo.data.clip import save_clip
from cosmo.data.dataset import MotionDataset
from cosmo.generate import GenerateConfig
from cosmo.generate import generate as generate_clip

#: The methods the bank sweep compares: those that draw on a bank.
BANK_METHODS: tuple[str, ...] = ("cosmo", "copy-paste")


def pair_files(ds: MotionDataset, n_pairs: int, folder: Path) -> list[tuple[str, str]]:
    """generation_quality's pair and `n_pairs - 1` drawn from held-out walking takes, as
    (start, end) specs on clip files written into `folder` (so no fraction has to keep their takes)."""
    specs = [(START, END), *draw_pairs(ds, max(n_pairs - 1, 0))]
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for pair in specs:
        files = []
        for spec in pair:
            name, frame = spec.rsplit(":", 1)
            path = folder / f"{name}.npz"
            if not path.is_file():
                save_clip(path, ds.to_clip(ds.clip_index(name)))
            files.append(f"{path}:{frame}")
        out.append((files[0], files[1]))
    return out


def samples_for(data: Path, models: Path, method: str, pairs: list[tuple[str, str]], samples: int) -> list[list[np.ndarray]]:
    """The sequences of `method` for every pair and seed 0..samples-1 (its default variant)."""
    return [[generate_clip(GenerateConfig(start=s0, end=sl, data=data, models=models, method=method, seed=k)).positions.astype(np.float64)
             for k in range(samples)] for s0, sl in pairs]


def diversity_study(cache: Path, ds: MotionDataset, data: Path, budget: Budget, shipped: Path) -> dict:
    """The bank sweep (module docstring): per fraction and method the gated diversity, and the real
    motion it is measured against."""
    real = [ds.clip_positions(i).astype(np.float64) for i in ds.indices("ref") if ds.content[i] in WALKS and len(ds.clip_positions(i)) >= 120]
    gate = Gate.from_real(real)
    pairs = pair_files(ds, budget.pairs, cache / "diversity_pairs")
    bank: dict[str, dict] = {}
    shipped_folder = models_folder(cache, "shipped", {"local": shipped / "local" / "model.pt", "global": shipped / "global" / "model.pt"})
    for f in budget.fractions:
        pct = f"{int(round(f * 100))}%"
        bdata = fraction_dataset(ds, f, cache / f"data_bank_{pct[:-1]}.npz", splits=("ref",), keep=())
        bank[pct] = {m: gated_diversity(samples_for(bdata, shipped_folder, m, pairs, budget.samples), gate) for m in BANK_METHODS}
        print(f"[diversity] bank {pct}: {bank[pct]}", flush=True)
    return {
        "pairs": pairs,
        "samples_per_pair": budget.samples,
        "gate": gate.as_dict(),
        "methods": list(BANK_METHODS),
        "bank": bank,
        "mocap": {
            "clips": len(real),
            "plausible_fraction": float(np.mean([gate.passes(plausibility(p)) for p in real])),
            "diversity_std_cm": diversity_std(real) * 100,
            "training_data_std_cm": diversity_std([ds.clip_positions(i).astype(np.float64) for i in ds.indices("train")]) * 100,
        },
    }


def plot_diversity(record: dict, path: Path) -> None:
    """Plausible diversity std against the fraction of the bank, real motion's std dashed."""
    fig = Figure(figsize=(5.5, 3.6))
    ax = fig.subplots()
    rows = record["bank"]
    x = [int(k[:-1]) for k in rows]
    for method in record["methods"]:
        y = [rows[k][method]["diversity_std_plausible_cm"] for k in rows]
        ax.plot(x, [np.nan if v is None else v for v in y], marker="o", label=method.upper())
    ax.axhline(record["mocap"]["diversity_std_cm"], color="k", ls="--", label="real D_R walks")
    ax.set_title("plausible diversity std (cm)")
    ax.set_xlabel("% of the bank D_R")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
