"""Typed training configs, parsed from the command line (each field's help is its doc)."""

from __future__ import annotations

import argparse
import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


def doc(text: str, **kw: Any) -> Any:
    return field(metadata={"help": text}, **kw)


@dataclass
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
    threads: int = doc("torch CPU threads (0 = torch's default)", default=0)
    train_split: str = doc("clips that train the model: 'train' (D_T) or 'all' (D_T and D_R)", default="train")
    data_fraction: float = doc("fraction of the training clips used (chosen by seed)", default=1.0)
    progress: bool = doc("show progress bars", default=True)


def add_dataclass_args(parser: argparse.ArgumentParser, cls: type) -> None:
    for f in dataclasses.fields(cls):
        name = "--" + f.name.replace("_", "-")
        help_text = f.metadata["help"]
        default = f.default
        if f.type in (bool, "bool"):
            parser.add_argument(name, action=argparse.BooleanOptionalAction, default=default, help=help_text)
        else:
            kind = {"int": int, "float": float, "str": str, "Path": Path}.get(str(f.type), str)
            parser.add_argument(name, type=kind, default=default, help=f"{help_text} (default: {default})")


def from_args(cls: type, ns: argparse.Namespace):
    return cls(**{f.name: getattr(ns, f.name) for f in dataclasses.fields(cls)})


def to_json(*configs: Any) -> str:
    merged: dict = {}
    for c in configs:
        merged.update({k: (str(v) if isinstance(v, Path) else v) for k, v in dataclasses.asdict(c).items()})
    return json.dumps(merged, indent=2, sort_keys=True)
