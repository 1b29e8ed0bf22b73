"""python -m cosmo.train_rivals: the rivals trained into a models folder exactly as the benchmarks
would train them, kept once finished, and bad names refused before anything is written."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import torch

from benchmarks.generation.budget import FULL, QUICK
from benchmarks.generation.rivals import SHIPPED_RIVALS, recurrent_rivals, rival_run, transition_rival
from benchmarks.lib.common import REPO
from cosmo.train import settings
from cosmo.train_rivals import main, ship_rival
from cosmo.training.rivals import SHIP


@pytest.fixture
def models(tmp_path: Path) -> Path:
    """A models folder holding the shipped COSMO global model's settings (what Baseline1-3 copy)."""
    folder = tmp_path / "models"
    (folder / "global").mkdir(parents=True)
    shutil.copyfile(REPO / "models" / "global" / "config.json", folder / "global" / "config.json")
    return folder


def test_each_rival_trains_as_the_benchmarks_train_it(small_dataset_path: Path, models: Path) -> None:
    for name in ("baseline1", "baseline2", "baseline3"):
        assert settings(rival_run(name, small_dataset_path, models, QUICK)) == settings(
            transition_rival(models / "global", small_dataset_path, name, QUICK))
    for name, run in recurrent_rivals(small_dataset_path, 1.0, QUICK).items():
        assert settings(rival_run(name, small_dataset_path, models, QUICK)) == settings(run)
    assert settings(rival_run("baseline1", small_dataset_path, models, QUICK)) != settings(rival_run("baseline3", small_dataset_path, models, QUICK))


def test_the_shipped_rivals_train_with_the_benchmarks_full_budget(small_dataset_path: Path, models: Path) -> None:
    """cosmo.train_rivals's default budget (SHIP) is the benchmarks' FULL one, field for field."""
    fields = ("recurrent_epochs", "recurrent_patience", "recurrent_patience_after", "transition_epochs", "max_steps")
    assert [getattr(SHIP, f) for f in fields] == [getattr(FULL, f) for f in fields]
    assert SHIP.recurrent_epochs >= SHIP.recurrent_patience_after >= 30 and SHIP.recurrent_patience > 0  # COSMO's 30, then a plateau
    for name in SHIPPED_RIVALS:
        assert settings(rival_run(name, small_dataset_path, models, SHIP)) == settings(rival_run(name, small_dataset_path, models, FULL))


@pytest.mark.slow
def test_a_shipped_rival_is_a_finished_model_with_its_provenance_and_is_kept(small_dataset_path: Path, models: Path) -> None:
    model = ship_rival("vae", small_dataset_path, models, QUICK)
    assert model == models / "vae" / "model.pt"
    payload = torch.load(model, map_location="cpu", weights_only=True)
    assert payload["kind"] == "vae"
    config = json.loads((models / "vae" / "config.json").read_text())
    assert config["train_split"] == "all" and config["batch_size"] == 64  # the benchmarks' VAE settings
    provenance = json.loads((models / "vae" / "provenance.json").read_text())
    assert provenance["rival"] == "vae" and len(provenance["data_sha256"]) == 64 and provenance["commit"]
    stamp = model.stat().st_mtime_ns
    assert ship_rival("vae", small_dataset_path, models, QUICK) == model and model.stat().st_mtime_ns == stamp


def test_bad_rival_names_are_refused_by_name_before_anything_is_written(small_dataset_path: Path, models: Path) -> None:
    with pytest.raises(ValueError, match=r"unknown rival 'cosmo'.*baseline1.*gan"):
        ship_rival("cosmo", small_dataset_path, models, QUICK)
    assert sorted(p.name for p in models.iterdir()) == ["global"]


def test_the_command_names_a_bad_rival_or_models_folder_and_exits_2(small_dataset_path: Path, models: Path, capsys) -> None:
    assert main(["--methods", "vae,vea", "--data", str(small_dataset_path), "--models", str(models)]) == 2
    assert "unknown or no rival(s) ['vea']" in capsys.readouterr().err
    assert main(["--methods", "vae", "--data", str(small_dataset_path), "--models", str(models / "absent")]) == 2
    assert "no global/config.json" in capsys.readouterr().err
    assert sorted(p.name for p in models.iterdir()) == ["global"]
    assert set(SHIPPED_RIVALS) == {"baseline1", "baseline2", "baseline3", "vae", "gan"}
