"""The tracker recipe as one command: both phases trained and timed, continued, exported with history."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from imitation.errors import ImitationConfigError
from imitation.recipe import RecipeConfig, main, train_recipe
from imitation.run_folder import RunFolder, read_run_config, trained_samples


def test_recipe_trains_both_phases_times_them_and_continues(small_dataset_path: Path, tmp_path: Path) -> None:
    out = tmp_path / "recipe"
    argv = ["--data", str(small_dataset_path), "--content", "walk", "--style", "normal", "--out", str(out),
            "--base-timesteps", "512", "--mirror-timesteps", "512", "--envs", "4", "--eval-every", "512",
            "--export", str(tmp_path / "shipped")]  # fmt: skip
    assert main(argv) == 0
    record = json.loads((out / "recipe.json").read_text())
    base, mirror = record["phases"]["base"], record["phases"]["mirror"]
    assert base["samples"] == 512 and mirror["samples"] == 512 and record["total_samples"] == 1024
    assert base["wall_s"] > 0 and mirror["wall_s"] > 0 and record["total_wall_s"] == pytest.approx(base["wall_s"] + mirror["wall_s"])
    # the fine-tune: from the base, on the clips and their mirror images, at the low learning rate,
    # with the base's env settings (clips drawn by failure rate)
    tuned, info = read_run_config(RunFolder(out / "mirror"))
    assert tuned.init == (out / "base").resolve() and tuned.mirror and tuned.ppo.learning_rate == 3e-5
    assert tuned.env.clip_sampling == "failure" and read_run_config(RunFolder(out / "base"))[0].env.clip_sampling == "failure"
    assert any(n.endswith("_mirror") for n in info["names"]) and not any(n.endswith("_mirror") for n in read_run_config(RunFolder(out / "base"))[1]["names"])
    # exported with its whole history
    assert trained_samples(tmp_path / "shipped" / "final_model.zip") == 1024
    # the same command again: both phases are finished, nothing is retrained or recounted
    assert main(argv) == 0
    again = json.loads((out / "recipe.json").read_text())
    assert again["phases"] == record["phases"]
    # an interrupted phase (its final model missing) is continued from its checkpoint, and its time adds up
    (out / "mirror" / "final_model.zip").unlink()
    continued = train_recipe(RecipeConfig(data=small_dataset_path, content=("walk",), style=("normal",), out=out, base_timesteps=512,
                                          mirror_timesteps=512, envs=4, eval_every=512))  # fmt: skip
    assert continued["phases"]["mirror"]["invocations"] == 2 and continued["phases"]["mirror"]["wall_s"] > mirror["wall_s"]
    assert continued["phases"]["base"] == base and trained_samples(out / "mirror" / "final_model.zip") == 512
    # other settings in the same folder are refused by name, and nothing is written
    before = (out / "recipe.json").read_bytes()
    with pytest.raises(ImitationConfigError, match="seed: saved 0, given 1"):
        train_recipe(RecipeConfig(data=small_dataset_path, content=("walk",), style=("normal",), out=out, base_timesteps=512,
                                  mirror_timesteps=512, envs=4, eval_every=512, seed=1))  # fmt: skip
    assert (out / "recipe.json").read_bytes() == before


@pytest.mark.parametrize(
    ("fields", "needle"),
    [
        ({"mirror_learning_rate": 0.0}, "mirror_learning_rate must be > 0"),
        ({"base_timesteps": 0}, "base_timesteps and mirror_timesteps must be >= 1"),
        ({"max_wall_s": -1.0}, "max_wall_s must be > 0"),
    ],
)
def test_bad_recipe_settings_are_named(small_dataset_path: Path, fields: dict, needle: str) -> None:
    with pytest.raises(ImitationConfigError, match=needle):
        RecipeConfig(data=small_dataset_path, **fields)


def test_missing_dataset_is_named(tmp_path: Path, capsys) -> None:
    assert main(["--data", str(tmp_path / "nope.npz"), "--out", str(tmp_path / "r")]) == 2
    assert "motion dataset not found" in capsys.readouterr().err and not (tmp_path / "r").exists()
