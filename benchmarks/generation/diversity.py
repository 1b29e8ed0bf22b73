"""Study 1: plausible diversity against the fraction of data, applied as the paper does: to the
networks' training data and, separately, to COSMO's memory bank.

At each fraction f (budget.fractions), two sweeps:

  * **networks**: the local network trains on a seeded f of D_T, the VAE and GAN on f of their
    training data (D_T and D_R), each with the same number of optimisation steps at every fraction
    (epochs scaled by 1 / f); COSMO retrieves from the whole bank D_R. COSMO's global network stays
    the shipped one (trained on all of D_T): it fills gaps between given frames, and retraining it
    per fraction at equal steps would cost ~30 min of this machine per fraction.
  * **bank**: the shipped networks; COSMO and copy-paste retrieve from a seeded f of D_R. The VAE
    and GAN have no bank, so they are not in this sweep.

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
from benchmarks.generation.rivals import fraction_dataset, fraction_models, local_model
from benchmarks.generation.sequences import END, START
from benchmarks.lib.generation_metrics import diversity_std
from cosmo.data.clip import save_clip
from cosmo.data.dataset import MotionDataset
from cosmo.generate import GenerateConfig
from cosmo.generate import generate as generate_clip
from cosmo.methods import names

#: Per sweep, the methods it compares: the networks sweep COSMO and the parametric rivals, the bank
#: sweep the methods that draw on a bank.
SWEEP_METHODS: dict[str, tuple[str, ...]] = {"networks": ("cosmo", *names("parametric")), "bank": ("cosmo", "copy-paste")}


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
    """Both sweeps (module docstring); per sweep, fraction and method the gated diversity, and the
    real motion it is measured against."""
    real = [ds.clip_positions(i).astype(np.float64) for i in ds.indices("ref") if ds.content[i] in WALKS and len(ds.clip_positions(i)) >= 120]
    gate = Gate.from_real(real)
    pairs = pair_files(ds, budget.pairs, cache / "diversity_pairs")
    sweeps: dict[str, dict] = {"networks": {}, "bank": {}}
    shipped_folder = models_folder(cache, "shipped", {"local": shipped / "local" / "model.pt", "global": shipped / "global" / "model.pt"})
    for f in budget.fractions:
        pct = f"{int(round(f * 100))}%"
        # networks: local on f of D_T (whole bank); VAE and GAN on f of D_T and D_R
        tdata = fraction_dataset(ds, f, cache / f"data_train_{pct[:-1]}.npz", splits=("train",), keep=())
        local = local_model(cache, tdata, f, budget)
        _, vae, gan = fraction_models(cache, ds, f, budget)
        folder = models_folder(cache, f"networks_{pct[:-1]}", {"local": local, "global": shipped / "global" / "model.pt", "vae": vae, "gan": gan})
        sweeps["networks"][pct] = {m: gated_diversity(samples_for(tdata, folder, m, pairs, budget.samples), gate) for m in SWEEP_METHODS["networks"]}
        # bank: the shipped networks, f of D_R
        bdata = fraction_dataset(ds, f, cache / f"data_bank_{pct[:-1]}.npz", splits=("ref",), keep=())
        sweeps["bank"][pct] = {m: gated_diversity(samples_for(bdata, shipped_folder, m, pairs, budget.samples), gate) for m in SWEEP_METHODS["bank"]}
        print(f"[diversity] {pct}: networks {sweeps['networks'][pct]}; bank {sweeps['bank'][pct]}", flush=True)
    return {
        "pairs": pairs,
        "samples_per_pair": budget.samples,
        "gate": gate.as_dict(),
        "sweeps": sweeps,
        "mocap": {
            "clips": len(real),
            "plausible_fraction": float(np.mean([gate.passes(plausibility(p)) for p in real])),
            "diversity_std_cm": diversity_std(real) * 100,
            "training_data_std_cm": diversity_std([ds.clip_positions(i).astype(np.float64) for i in ds.indices("train")]) * 100,
        },
    }


def plot_diversity(record: dict, path: Path) -> None:
    """Plausible diversity std against the fraction, one panel per sweep, real motion's std dashed."""
    fig = Figure(figsize=(10, 3.6))
    axes = fig.subplots(1, 2)
    for ax, (sweep, rows) in zip(axes, record["sweeps"].items()):
        x = [int(k[:-1]) for k in rows]
        for method in SWEEP_METHODS[sweep]:
            y = [rows[k][method]["diversity_std_plausible_cm"] for k in rows]
            ax.plot(x, [np.nan if v is None else v for v in y], marker="o", label=method.upper())
        ax.axhline(record["mocap"]["diversity_std_cm"], color="k", ls="--", label="real D_R walks")
        ax.set_title(f"plausible diversity std (cm): fraction of the {'training data' if sweep == 'networks' else 'bank'}")
        ax.set_xlabel("% of the " + ("networks' training data" if sweep == "networks" else "bank D_R"))
        ax.grid(alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
