"""The generation benchmark's model cache: keyed by the resolved training config."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from benchmarks.generation.cache import cache_key, train_cached
from cosmo.train import TrainRun
from cosmo.training.config import TrainConfig
from cosmo.training.local_task import LocalTrainConfig


def test_a_run_trains_once_per_resolved_config(small_dataset_path: Path, tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    run = TrainRun("local", TrainConfig(data=small_dataset_path, epochs=1, max_steps=2, stride=40, threads=1), LocalTrainConfig())
    model = train_cached(cache, run, "local")
    assert model == cache / f"local-{cache_key(run)}" / "model.pt" and model.is_file()
    stamp = model.stat().st_mtime_ns
    # where a run would go and how it reports are not part of the key
    same = dataclasses.replace(run, train=dataclasses.replace(run.train, out=tmp_path / "elsewhere", progress=False))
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
