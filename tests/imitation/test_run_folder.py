"""Reading what a run folder records: its saved model (imitation.run_folder.trained_samples) and the
settings an older config predates (imitation.run_folder.predated)."""

from __future__ import annotations

import dataclasses
import zipfile
from pathlib import Path

import pytest

from imitation.callbacks import read_curve
from imitation.config import TrainConfig
from imitation.errors import RunFolderError
from imitation.run_folder import CONFIG_VERSION, MIGRATIONS, RunFolder, predated, read_run_config, trained_samples

TRACKER = Path(__file__).resolve().parents[2] / "models" / "tracker"


def test_the_shipped_trackers_samples_are_read_from_its_model_and_agree_with_its_curve() -> None:
    run = RunFolder(TRACKER)
    samples = trained_samples(run.final_model)
    last = int(read_curve(run.learning_curve)[-1]["samples"])
    config, _ = read_run_config(run)
    one_rollout = config.envs * config.ppo.n_steps
    # the curve's last row is an evaluation: at most one evaluation interval (plus the rollout it
    # fell in) before the run's end
    assert last <= samples < last + config.eval_every + one_rollout


def test_a_missing_or_foreign_model_file_gets_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(RunFolderError, match="not found"):
        trained_samples(tmp_path / "final_model.zip")
    (tmp_path / "notes.zip").write_text("not a zip")
    with pytest.raises(RunFolderError, match="not a stable-baselines3 model zip"):
        trained_samples(tmp_path / "notes.zip")
    with zipfile.ZipFile(tmp_path / "other.zip", "w") as zf:
        zf.writestr("data", '{"policy_class": "x"}')
    with pytest.raises(RunFolderError, match="num_timesteps"):
        trained_samples(tmp_path / "other.zip")


def test_the_settings_a_config_predates_are_fields_of_today_and_grow_with_its_age() -> None:
    assert all(predated(section, CONFIG_VERSION) == {} for section in (None, "env", "ppo"))
    assert predated("ppo", 13) == {"desired_kl": None}  # version 13 ran on the schedule alone
    assert predated("ppo") == {"learning_rate_schedule": "constant", "desired_kl": None}
    assert predated(None, 9) == {"mirror": False, "speeds": [], "content_speeds": []}
    today = {None: {f.name for f in dataclasses.fields(TrainConfig)}}
    today |= {s: {f.name for f in dataclasses.fields(getattr(TrainConfig(), s))} for s in ("env", "ppo")}
    for section, names in today.items():
        for version in range(min(MIGRATIONS), CONFIG_VERSION):
            older, newer = predated(section, version), predated(section, version + 1)
            assert set(older) <= names and set(newer) <= set(older)  # only real fields; an older config lacks more
