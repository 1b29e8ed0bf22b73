"""What the rivals train on and with: Baseline1-3 with the shipped COSMO global model's settings,
the local network, VAE and GAN on fractions of the data; the --models folders cosmo.generate reads.
The trainings of the rivals themselves (rival_run and its parts) are cosmo.training.rivals's, which
`python -m cosmo.train_rivals` ships into models/."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from benchmarks.generation.budget import Budget
from benchmarks.generation.cache import models_folder, train_cached
from benchmarks.generation.sequences import END, START
from cosmo.data.dataset import MotionDataset
from cosmo.models.transition import BASELINE_SWITCHES
from cosmo.train import TrainRun
from cosmo.training.config import TrainConfig
from cosmo.training.local_task import LocalTrainConfig
from cosmo.training.rivals import SHIPPED_RIVALS, TRANSITION_SETTINGS, VALIDATIONS, recurrent_rivals, rival_run, transition_rival, val_every


def fraction_dataset(ds: MotionDataset, fraction: float, path: Path, splits: tuple[str, ...] = ("train", "ref"),
                     keep: tuple[str, ...] = (START, END)) -> Path:
    """The dataset with only a seeded `fraction` of the clips of each split in `splits` (the other
    split whole), plus the takes of the states in `keep` (CLIP:FRAME specs)."""
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"a data fraction must be in (0, 1], got {fraction}")
    unknown = sorted(set(splits) - {"train", "ref"})
    if unknown:
        raise ValueError(f"unknown split(s) {unknown}; the splits are 'train' (D_T) and 'ref' (D_R)")
    rng = np.random.default_rng(0)
    keep_mask = np.zeros(ds.n_clips, bool)
    for split in ("train", "ref"):
        idx = ds.indices(split)
        if split in splits:
            keep_mask[rng.choice(idx, size=max(1, int(round(fraction * len(idx)))), replace=False)] = True
        else:
            keep_mask[idx] = True
    for spec in keep:  # the shared states stay available
        keep_mask[ds.clip_index(spec.split(":")[0])] = True
    idx = np.flatnonzero(keep_mask)
    meta = {**ds.meta, "fraction": fraction, **({} if set(splits) == {"train", "ref"} else {"fraction_of": list(splits)})}
    return ds.subset(idx, meta).save(path)


def local_model(cache: Path, data: Path, f: float, budget: Budget, epochs_at_full: int) -> Path:
    """The local network trained (cached) on `data`, a fraction `f` of the training data, with
    `epochs_at_full` / f epochs: the same optimisation steps at every fraction."""
    epochs = int(np.ceil(epochs_at_full / f))
    train = TrainConfig(data=data, max_steps=budget.max_steps, epochs=epochs, val_every=val_every(epochs))
    return train_cached(cache, TrainRun("local", train, LocalTrainConfig()), f"local_{Path(data).stem.removeprefix('data_')}")


def fraction_models(cache: Path, ds: MotionDataset, f: float, budget: Budget) -> tuple[Path, Path, Path]:
    """(dataset, VAE, GAN model files) trained (cached) on a fraction `f` of their training data (D_T
    and D_R), with the same number of optimisation steps at every fraction (epochs scaled by 1 / f)."""
    fdata = fraction_dataset(ds, f, cache / f"data_{int(f * 100)}.npz")
    runs = recurrent_rivals(fdata, f, budget)
    vae, gan = (train_cached(cache, run, f"{name}_{int(f * 100)}") for name, run in runs.items())
    return fdata, vae, gan


def transition_rivals(cache: Path, data: Path, shipped: Path, budget: Budget) -> dict[str, Path]:
    """Baseline1-3 model files, trained (cached) with the shipped COSMO model's settings."""
    return {name: train_cached(cache, transition_rival(shipped / "global", data, name, budget), name) for name in BASELINE_SWITCHES}


def rival_models(cache: Path, ds: MotionDataset, data: Path, shipped: Path, budget: Budget) -> Path:
    """A --models folder for cosmo.generate holding every method's weights: `shipped` itself where it
    holds COSMO's local and global networks and every SHIPPED_RIVALS model (`python -m
    cosmo.train_rivals` puts them there); else a folder in `cache` with the shipped COSMO networks
    and Baseline1-3, VAE and GAN trained (cached) on all the data."""
    if all((shipped / name / "model.pt").is_file() for name in ("local", "global", *SHIPPED_RIVALS)):
        return shipped
    cache.mkdir(parents=True, exist_ok=True)
    baselines = transition_rivals(cache, data, shipped, budget)
    _, vae, gan = fraction_models(cache, ds, 1.0, budget)
    return models_folder(cache, "full", {"local": shipped / "local" / "model.pt", "global": shipped / "global" / "model.pt",
                                  **baselines, "vae": vae, "gan": gan})


def run_folder(models: Path, method: str) -> Path:
    """The training run folder (config.json, loss.csv) of `method`'s weights in a --models folder:
    the one its source.json names (a cached run), else the method's own folder (models/)."""
    source = models / method / "source.json"
    return Path(json.loads(source.read_text())["run"]) if source.is_file() else models / method


def training_summary(models: Path) -> dict[str, dict]:
    """Per model of a --models folder: what it was trained on and how far (from the config.json
    and loss.csv of its run, where the run left them): the epochs it ran (early stopping may end a
    run before its config's max_epochs), and its last and best validation figures."""
    rows = {}
    for method in sorted(p.name for p in models.iterdir() if (p / "model.pt").is_file()):
        run = run_folder(models, method)
        config_path, loss_path = run / "config.json", run / "loss.csv"
        if not config_path.is_file() or not loss_path.is_file():
            continue
        config = json.loads(config_path.read_text())
        lines = loss_path.read_text().strip().splitlines()
        epochs = [dict(zip(lines[0].split(","), line.split(","))) for line in lines[1:]]
        last = epochs[-1]
        val = {k: round(float(v), 1) for k, v in last.items() if k.startswith("val_")}
        best = {k: round(min(float(e[k]) for e in epochs if e.get(k, "") != ""), 1) for k in val}
        rows[method] = {"epochs": int(last["epoch"]), "max_epochs": config["epochs"], "steps": int(last["step"]),
                        "train_split": config["train_split"], "stride": config["stride"], "final_validation": val,
                        "best_validation": best, "train_minutes": sum(float(e["seconds"]) for e in epochs) / 60}
    return rows


__all__ = ["SHIPPED_RIVALS", "TRANSITION_SETTINGS", "VALIDATIONS", "recurrent_rivals", "rival_run", "transition_rival", "val_every"]
