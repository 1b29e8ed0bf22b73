"""Typed training configs of `python -m cosmo.train` (each field's help is its `doc(...)` text;
cosmo.dataclass_cli turns them into options) and the run's config.json text."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from cosmo.dataclass_cli import renamed, to_dict


def doc(text: str, **kw: Any) -> Any:
    """A dataclass field whose command-line help is `text`."""
    return field(metadata={"help": text}, **kw)


#: One name per concept with imitation.train (issue 49): the old names still work and warn.
RENAMED_FIELDS = {"threads": "torch_threads", "progress": "progress_bar"}


@renamed(**RENAMED_FIELDS)
@dataclass(frozen=True)
class TrainConfig:
    """Settings shared by every COSMO training run."""

    data: Path = doc("dataset file built by `python -m cosmo.data build`", default=Path("data/bandai2.npz"))
    out: Path = doc("run folder: model.pt, checkpoint.pt, config.json, loss.csv, loss.png", default=Path("models/run"))
    epochs: int = doc("passes over the training windows (paper: 30)", default=30)
    lr: float = doc("Adam learning rate (paper: 1e-4)", default=1e-4)
    beta1: float = doc("Adam beta1 (paper: 0.9)", default=0.9)
    beta2: float = doc("Adam beta2 (paper: 0.999)", default=0.999)
    batch_size: int = doc("windows per optimisation step", default=32)
    stride: int = doc("frames between the starts of consecutive training windows", default=10)
    mirror: bool = doc("add left-right mirrored copies of the training windows", default=True)
    seed: int = doc("seed of initialisation and batch order", default=0)
    resume: bool = doc("continue from out/checkpoint.pt if it exists", default=False)
    max_steps: int = doc("stop after this many optimisation steps (0 = no cap; for smoke tests)", default=0)
    torch_threads: int = doc("torch CPU threads (0 = torch's default)", default=0)
    train_split: Literal["train", "all"] = doc("clips that train the model: 'train' (D_T) or 'all' (D_T and D_R)", default="train")
    data_fraction: float = doc("fraction of the training clips used (chosen by seed)", default=1.0)
    progress_bar: bool = doc("show progress bars", default=True)
    val_every: int = doc("validate after every this many epochs (and after the first and the last; the epochs between log NaN)", default=1)
    patience: int = doc("early stopping: stop once the task's monitored held-out measure has not improved for this many epochs, "
                        "counted only after --patience-after; model.pt is then the best epoch's (0 = off: train --epochs)", default=0)
    patience_after: int = doc("early stopping: epochs trained before the patience counts (paper: 30); --epochs is then the most", default=30)


#: TrainConfig fields that say where a run is written and how it reports, not what it trains.
RUN_PLACE_FIELDS = ("out", "resume", "progress_bar")


def to_json(*configs: Any) -> str:
    """The fields of `configs` merged into one JSON object (sorted keys, Paths as strings)."""
    merged: dict = {}
    for c in configs:
        merged.update(to_dict(c))
    return json.dumps(merged, indent=2, sort_keys=True)
