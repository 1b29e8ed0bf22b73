"""Study 1: diversity against the fraction of training data, for COSMO, the VAE and the GAN."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from benchmarks.generation.budget import Budget
from benchmarks.generation.cache import models_folder
from benchmarks.generation.rivals import fraction_models
from benchmarks.generation.sequences import generate
from benchmarks.generation_metrics import apd, diversity_std
from cosmo.data.dataset import MotionDataset
from cosmo.methods import names

#: COSMO and the parametric rivals, whose diversity the study compares.
DIVERSITY_METHODS = ("cosmo", *names("parametric"))


def diversity_study(cache: Path, ds: MotionDataset, data: Path, budget: Budget, shipped: Path) -> dict:
    """Every model gets the same number of optimisation steps at every fraction (epochs scaled
    by 1 / fraction, fraction_models), so that smaller data is not also less training."""
    rows = {}
    for f in budget.fractions:
        fdata, local, vae, gan = fraction_models(cache, ds, f, budget)
        folder = models_folder(cache, f"fraction_{int(f * 100)}", {"local": local, "global": shipped / "global" / "model.pt", "vae": vae, "gan": gan})
        row = {}
        for method in DIVERSITY_METHODS:
            seqs = [generate(fdata, folder, method, s)["positions"] for s in range(budget.samples)]
            row[method] = {"diversity_std_m": diversity_std(seqs), "apd_m": apd(seqs)}
        rows[f"{int(f * 100)}%"] = row
        print(f"[diversity] {int(f * 100)}%: {row}")
    train_idx = ds.indices("train")
    real = [ds.clip_positions(i).astype(np.float64) for i in train_idx]
    rows["training data (D_T)"] = {"mocap": {"diversity_std_m": diversity_std(real), "apd_m": float("nan")}}
    return rows


def plot_diversity(rows: dict, path: Path) -> None:
    """Std and APD against the fraction of training data, the training data's std dashed."""
    fracs = [k for k in rows if k.endswith("%")]
    x = [int(k[:-1]) for k in fracs]
    fig = Figure(figsize=(10, 3.6))
    axes = fig.subplots(1, 2)
    for method in DIVERSITY_METHODS:
        axes[0].plot(x, [rows[k][method]["diversity_std_m"] * 100 for k in fracs], marker="o", label=method.upper())
        axes[1].plot(x, [rows[k][method]["apd_m"] * 100 for k in fracs], marker="o", label=method.upper())
    d_t = rows["training data (D_T)"]["mocap"]["diversity_std_m"] * 100
    axes[0].axhline(d_t, color="k", ls="--", label="training data")
    axes[0].set_title("averaged joint std (cm)")
    axes[1].set_title("APD over samples sharing s_0, s_L (cm)")
    for ax in axes:
        ax.set_xlabel("% of training data")
        ax.grid(alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
