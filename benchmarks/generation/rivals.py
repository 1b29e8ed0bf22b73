"""What the rivals train on and with: Baseline1-3 with the shipped COSMO global model's settings,
the local network, VAE and GAN on fractions of the data; the --models folders cosmo.generate reads."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from benchmarks.generation.budget import Budget
from benchmarks.generation.cache import models_folder, train_cached
from benchmarks.generation.sequences import END, START
from cosmo.data.dataset import MotionDataset
from cosmo.dataclass_cli import from_dict
from cosmo.models.transition import BASELINE_SWITCHES
from cosmo.train import TrainRun
from cosmo.training.config import TrainConfig
from cosmo.training.local_task import LocalTrainConfig
from cosmo.training.recurrent_task import RecurrentTrainConfig
from cosmo.training.transition_task import TransitionTrainConfig, baseline_options

#: Settings of the shipped COSMO global model (its config.json) that the Baseline1-3 runs copy.
TRANSITION_SETTINGS = ("epochs", "lr", "beta1", "beta2", "batch_size", "stride", "mirror", "seed", "gap", "gap_min",
                       "feature_dim", "hidden", "coefficient", "train_split", "data_fraction")  # fmt: skip


def transition_rival(shipped_global: Path, data: Path, name: str, budget: Budget) -> TrainRun:
    """The training of global-composition rival `name` (a BASELINE_SWITCHES key) with the shipped
    COSMO model's own training settings (its config.json); budget.transition_epochs > 0 overrides
    the epochs (the quick run)."""
    config = json.loads((shipped_global / "config.json").read_text())
    shipped = {k: config[k] for k in TRANSITION_SETTINGS if k in config}
    train_fields = {f.name for f in dataclasses.fields(TrainConfig)}
    train = from_dict(TrainConfig, {k: v for k, v in shipped.items() if k in train_fields})
    arch = from_dict(TransitionTrainConfig, {k: v for k, v in shipped.items() if k not in train_fields})
    train = dataclasses.replace(train, data=data, max_steps=budget.max_steps, epochs=budget.transition_epochs or train.epochs)
    return TrainRun("global", train, baseline_options(name, arch))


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


VALIDATIONS = 10
"""About how many times a study's training validates (val_every = epochs // VALIDATIONS): a run on
10 % of the data has 10x the epochs of one on all of it, and validating after each of them would
cost more than the training (a local network's validation takes ~13 s, its 10 %-epoch ~1 s)."""


def val_every(epochs: int) -> int:
    """Epochs between a study training's validations (1 up to 2 * VALIDATIONS - 1 epochs)."""
    return max(1, epochs // VALIDATIONS)


def local_model(cache: Path, data: Path, f: float, budget: Budget, epochs_at_full: int | None = None) -> Path:
    """The local network trained (cached) on `data`, a fraction `f` of the training data, with
    `epochs_at_full` (default budget.local_epochs) / f epochs: the same optimisation steps at every
    fraction."""
    epochs = epochs_at_full if epochs_at_full is not None else budget.local_epochs
    epochs = int(np.ceil(epochs / f))
    train = TrainConfig(data=data, max_steps=budget.max_steps, epochs=epochs, val_every=val_every(epochs))
    return train_cached(cache, TrainRun("local", train, LocalTrainConfig()), f"local_{Path(data).stem.removeprefix('data_')}")


def recurrent_rivals(data: Path, f: float, budget: Budget) -> dict[str, TrainRun]:
    """The VAE and GAN trainings on `data`, a fraction `f` of their training data (D_T and D_R),
    with the same number of optimisation steps at every fraction (epochs scaled by 1 / f)."""
    epochs = int(np.ceil(budget.recurrent_epochs / f))
    recurrent = TrainConfig(data=data, max_steps=budget.max_steps, epochs=epochs, val_every=val_every(epochs), train_split="all", batch_size=64)
    return {"vae": TrainRun("vae", recurrent, RecurrentTrainConfig()),
            "gan": TrainRun("gan", dataclasses.replace(recurrent, lr=5e-5), RecurrentTrainConfig())}  # fmt: skip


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
    """A --models folder for cosmo.generate holding every method's weights: the shipped COSMO
    local and global models, Baseline1-3, and the VAE and GAN trained on all the data."""
    cache.mkdir(parents=True, exist_ok=True)
    baselines = transition_rivals(cache, data, shipped, budget)
    _, vae, gan = fraction_models(cache, ds, 1.0, budget)
    return models_folder(cache, "full", {"local": shipped / "local" / "model.pt", "global": shipped / "global" / "model.pt",
                                  **baselines, "vae": vae, "gan": gan})  # fmt: skip


#: The rivals a models/ folder may ship beside COSMO's local and global networks (rival_run trains
#: each as rival_models does): with all of them there, the benchmarks read models/ instead of training.
SHIPPED_RIVALS = (*BASELINE_SWITCHES, "vae", "gan")


def rival_run(name: str, data: Path, shipped: Path, budget: Budget) -> TrainRun:
    """The training of rival `name` exactly as rival_models trains it on all of `data` (Baseline1-3
    with the shipped COSMO global model's settings, the VAE and GAN on both splits), written nowhere yet."""
    if name in BASELINE_SWITCHES:
        return transition_rival(shipped / "global", data, name, budget)
    recurrent = recurrent_rivals(data, 1.0, budget)
    if name in recurrent:
        return recurrent[name]
    raise ValueError(f"unknown rival {name!r}; the rivals are {list(SHIPPED_RIVALS)}")


def training_summary(models: Path) -> dict[str, dict]:
    """Per model of a --models folder: what it was trained on and how far (from the config.json
    and loss.csv beside its model file, where the run left them)."""
    rows = {}
    for method in sorted(p.name for p in models.iterdir() if (p / "model.pt").is_file()):
        source = (models / method / "model.pt").resolve()
        run = json.loads((models / method / "source.json").read_text())["run"] if (models / method / "source.json").is_file() else str(source.parent)
        config_path, loss_path = Path(run) / "config.json", Path(run) / "loss.csv"
        if not config_path.is_file() or not loss_path.is_file():
            continue
        config = json.loads(config_path.read_text())
        lines = loss_path.read_text().strip().splitlines()
        last = dict(zip(lines[0].split(","), lines[-1].split(",")))
        val = {k: round(float(v), 1) for k, v in last.items() if k.startswith("val_")}
        seconds = sum(float(dict(zip(lines[0].split(","), line.split(",")))["seconds"]) for line in lines[1:])
        rows[method] = {"epochs": config["epochs"], "steps": int(last["step"]), "train_split": config["train_split"],
                        "stride": config["stride"], "final_validation": val, "train_minutes": seconds / 60}  # fmt: skip
    return rows
