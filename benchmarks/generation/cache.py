"""The trained-model cache of the generation-quality benchmark: one run folder per resolved training config."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil
from pathlib import Path

import torch

from benchmarks.lib.common import REPO
from cosmo.train import TrainRun, settings, train_network
from cosmo.training.config import TrainConfig


def default_cache(quick: bool) -> Path:
    """Where trained rivals are cached by default: runs/generation_quality, or ..._quick for --quick runs."""
    return REPO / "runs" / ("generation_quality_quick" if quick else "generation_quality")


def file_digest(path: str | Path) -> str | None:
    """sha256 of a file's bytes, or None where there is no such file."""
    p = Path(path)
    return hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else None


def cache_key(run: TrainRun) -> str:
    """12 hex digits of the hash of what `run` trains: its network and resolved settings, the
    dataset by its content, not its path (a cache copied or moved with the dataset inside it, as
    the rivals' fraction datasets are, keeps its keys)."""
    keyed = {"network": run.network, **settings(run)}
    keyed["data"] = file_digest(run.train.data) or str(run.train.data)
    return hashlib.sha256(json.dumps(keyed, sort_keys=True).encode()).hexdigest()[:12]


DATA_DIGEST = "data.sha256"


def same_data(folder: Path, recorded: dict, data: str | Path, digest: str | None) -> bool:
    """Whether the run in `folder` trained on `data` (whose file_digest is `digest`): by content
    where the folder records its dataset's digest (DATA_DIGEST, written by train_cached), so that a
    copied or moved cache finds it; else by the recorded path (runs cached before digests were
    recorded)."""
    digest_file = folder / DATA_DIGEST
    if digest_file.is_file():
        return digest_file.read_text().strip() == digest
    return str(recorded["data"]) == str(data)


def earlier_run(cache: Path, name: str, run: TrainRun) -> Path | None:
    """A finished run folder <name>-* in `cache` whose config.json records what `run` trains,
    whatever its key: the runs cached under their command line's hash before the cache keyed
    resolved configs stay valid. A setting the recorded config.json predates counts as equal when
    `run` leaves it at its default; `kind` is then the model file's."""
    wanted = settings(run)
    digest = file_digest(run.train.data)  # once, not per cached folder
    defaults = settings(TrainRun(run.network, TrainConfig(), type(run.arch)()))
    for folder in sorted(cache.glob(f"{name}-*")):
        model, config = folder / "model.pt", folder / "config.json"
        if not model.is_file() or not config.is_file():
            continue
        recorded = json.loads(config.read_text())
        if "kind" in wanted and "kind" not in recorded:
            recorded["kind"] = torch.load(model, map_location="cpu", weights_only=True)["kind"]
        rest = {k: v for k, v in wanted.items() if k != "data"}
        if same_data(folder, recorded, wanted["data"], digest) and all(recorded[k] == v if k in recorded else v == defaults[k] for k, v in rest.items()):
            return folder
    return None


def train_cached(cache: Path, run: TrainRun, name: str) -> Path:
    """Train once per resolved config (cache_key) into the folder <name>-<key> of `cache`, unless an
    earlier run trained the same (earlier_run); returns the model file."""
    out = cache / f"{name}-{cache_key(run)}"
    if not (out / "model.pt").is_file():
        earlier = earlier_run(cache, name, run)
        if earlier is not None:
            return earlier / "model.pt"
        print(f"[train] {run.network} {name} {settings(run)}")
        # resume: a training killed with the benchmark continues from its last epoch's checkpoint
        train_network(dataclasses.replace(run, train=dataclasses.replace(run.train, out=out, progress_bar=False, resume=True)))
        digest = file_digest(run.train.data)
        if digest is not None:
            (out / DATA_DIGEST).write_text(digest + "\n")
    return out / "model.pt"


def models_folder(cache: Path, name: str, files: dict[str, Path]) -> Path:
    """A --models folder <cache>/models/<name> for cosmo.generate with the given <method>/model.pt files."""
    folder = cache / "models" / name
    for method, f in files.items():
        (folder / method).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(f, folder / method / "model.pt")
        (folder / method / "source.json").write_text(json.dumps({"run": str(Path(f).resolve().parent)}) + "\n")
    return folder
