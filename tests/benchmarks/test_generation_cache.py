"""The generation benchmark's model cache: keyed by the resolved training config."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from benchmarks.generation.cache import cache_key, train_cached
from cosmo.train import TrainRun
from cosmo.training.config import TrainConfig
from cosmo.training.local_task import LocalTrainConfig


@pytest.mark.slow
def test_a_run_trains_once_per_resolved_config(small_dataset_path: Path, tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    run = TrainRun("local", TrainConfig(data=small_dataset_path, epochs=1, max_steps=2, stride=40, torch_threads=1), LocalTrainConfig())
    model = train_cached(cache, run, "local")
    assert model == cache / f"local-{cache_key(run)}" / "model.pt" and model.is_file()
    stamp = model.stat().st_mtime_ns
    # where a run would go and how it reports are not part of the key
    same = dataclasses.replace(run, train=dataclasses.replace(run.train, out=tmp_path / "elsewhere", progress_bar=False))
    assert cache_key(same) == cache_key(run) and train_cached(cache, same, "local") == model and model.stat().st_mtime_ns == stamp

    # a folder cached under an older key whose config.json predates an option: found by its recorded settings
    legacy = model.parent.rename(cache / "local-0123456789ab")
    config = json.loads((legacy / "config.json").read_text())
    del config["contact_weight"]
    (legacy / "config.json").write_text(json.dumps(config))
    assert train_cached(cache, run, "local") == legacy / "model.pt"
    assert sorted(p.name for p in cache.iterdir()) == ["local-0123456789ab"]

    # a setting the old folder did not record, away from its default, is another model
    other = dataclasses.replace(run, arch=LocalTrainConfig(contact_weight=1.0))
    assert train_cached(cache, other, "local") == cache / f"local-{cache_key(other)}" / "model.pt" != legacy / "model.pt"
    assert json.loads((cache / f"local-{cache_key(other)}" / "config.json").read_text())["contact_weight"] == 1.0


def test_a_copied_cache_with_its_dataset_inside_keeps_its_models(small_dataset_path: Path, tmp_path: Path, monkeypatch) -> None:
    """The rivals train on fraction datasets kept inside the cache: a copy of the cache (a test's,
    a cluster node's, a moved folder) finds its models by the dataset's content, not its path."""
    import shutil

    import benchmarks.generation.cache as cache_module

    first = tmp_path / "first"
    first.mkdir()
    shutil.copyfile(small_dataset_path, first / "data.npz")
    train = TrainConfig(data=first / "data.npz", epochs=1, max_steps=2, stride=40, torch_threads=1)
    model = train_cached(first, TrainRun("local", train, LocalTrainConfig()), "local")
    shutil.copytree(first, tmp_path / "copy")
    moved = TrainRun("local", dataclasses.replace(train, data=tmp_path / "copy" / "data.npz"), LocalTrainConfig())

    def no_training(run):
        raise AssertionError(f"trained again: {run}")

    monkeypatch.setattr(cache_module, "train_network", no_training)
    assert train_cached(tmp_path / "copy", moved, "local") == tmp_path / "copy" / model.parent.name / "model.pt"
    shutil.rmtree(first)  # the original gone too: the recorded path is read relative to the cache it was in
    for folder in (tmp_path / "copy").glob("local-*"):
        folder.rename(folder.with_name("local-0123456789ab"))  # and under an older key: found by its config.json
    assert train_cached(tmp_path / "copy", moved, "local") == tmp_path / "copy" / "local-0123456789ab" / "model.pt"
    # another dataset is another model
    (tmp_path / "copy" / "data.npz").write_bytes(b"not the same dataset")
    with pytest.raises(AssertionError, match="trained again"):
        train_cached(tmp_path / "copy", moved, "local")
