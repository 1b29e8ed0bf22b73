"""Model files: one torch file per trained network, loaded with weights_only.

A file holds: kind ('local' | 'global' | a baseline name), format version,
the architecture config, the weights, the normalisers and training metadata.
Training checkpoints add the optimizer state and the epoch to resume from.
"""

from __future__ import annotations

from pathlib import Path

import torch

from cosmo.data.atomic import atomic_path
from cosmo.data.errors import MotionDataError

FORMAT_VERSION = 1


class CheckpointError(MotionDataError):
    """A model file is missing pieces, of the wrong kind, or not a model file at all."""


def save_checkpoint(path: str | Path, payload: dict) -> Path:
    path = Path(path)
    with atomic_path(path, ".pt.tmp") as tmp:
        torch.save({"format_version": FORMAT_VERSION, **payload}, tmp)
    return path


REQUIRED = ("format_version", "kind", "config", "state_dict", "normalizers")


def load_checkpoint(path: str | Path, kinds: tuple[str, ...]) -> dict:
    """Read a model file and check it is one of `kinds`; clear errors otherwise."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"model file not found: {path}")
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for corrupt files
        raise CheckpointError(f"{path}: not a readable model file (corrupt or truncated?): {exc}") from exc
    if not isinstance(data, dict):
        raise CheckpointError(f"{path}: not a COSMO model file")
    missing = [k for k in REQUIRED if k not in data]
    if missing:
        raise CheckpointError(f"{path}: model file lacks {missing}")
    if data["format_version"] != FORMAT_VERSION:
        raise CheckpointError(f"{path}: format version {data['format_version']}, this code reads {FORMAT_VERSION}")
    if data["kind"] not in kinds:
        raise CheckpointError(f"{path}: holds a {data['kind']!r} model; expected one of {list(kinds)}")
    return data


def load_weights(model: torch.nn.Module, data: dict, path: str | Path) -> torch.nn.Module:
    try:
        model.load_state_dict(data["state_dict"])
    except (RuntimeError, KeyError) as exc:
        raise CheckpointError(f"{path}: weights do not fit the {data['kind']} architecture: {exc}") from exc
    return model.eval()
