"""The tracker recipe as one command: both phases trained and timed, continued, exported with history."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from imitation.errors import ImitationConfigError
from imitation.library import load_library
from imitation.recipe import RecipeConfig, as_json, main, phase_config, read_record, train_recipe
from imitation.run_folder import RunFolder, read_run_config, trained_samples


@pytest.mark.slow
def test_recipe_trains_both_phases_times_them_and_continues(tiny_recipe: tuple[Path, list[str]], small_dataset_path: Path,
                                                            tmp_path: Path) -> None:
    out, argv = tiny_recipe
    record = json.loads((out / "recipe.json").read_text())
    base, mirror = record["phases"]["base"], record["phases"]["mirror"]
    assert base["samples"] == 512 and mirror["samples"] == 512 and record["total_samples"] == 1024
    assert base["limit_s"] is None and mirror["limit_s"] is None  # no budget: no limit given
    assert base["wall_s"] > 0 and mirror["wall_s"] > 0 and record["total_wall_s"] == pytest.approx(base["wall_s"] + mirror["wall_s"])
    # the fine-tune: from the base, on the clips and their mirror images, at the low learning rate,
    # with the base's env settings (clips drawn by failure rate)
    tuned, info = read_run_config(RunFolder(out / "mirror"))
    base_config, base_info = read_run_config(RunFolder(out / "base"))
    assert tuned.init == (out / "base").resolve() and tuned.mirror and tuned.ppo.learning_rate == 3e-5
    assert tuned.env.clip_sampling == "failure" == base_config.env.clip_sampling and base_config.ppo.learning_rate != 3e-5
    assert any(n.endswith("_mirror") for n in info["names"]) and not any(n.endswith("_mirror") for n in base_info["names"])
    # the fine-tune took the base's retargeting of the clips it shares with it, and retargeted only the mirror images
    assert info["retargeted_by_init"] == base_info["n_clips"] == info["n_clips"] // 2 and base_info["retargeted_by_init"] == 0
    base_clips, tuned_clips = dict(load_library(RunFolder(out / "base").library)), dict(load_library(RunFolder(out / "mirror").library))
    for name, clip in base_clips.items():
        np.testing.assert_array_equal(tuned_clips[name].qpos, clip.qpos)
    # the same command again, now exporting: nothing is retrained or recounted; the export has the whole history
    assert main([*argv, "--export", str(tmp_path / "shipped")]) == 0
    again = json.loads((out / "recipe.json").read_text())
    assert again["phases"] == record["phases"] and trained_samples(tmp_path / "shipped" / "final_model.zip") == 1024
    shipped_record = json.loads((tmp_path / "shipped" / "recipe.json").read_text())  # how the export was trained, beside it
    assert shipped_record["phases"] == record["phases"] and shipped_record["total_wall_s"] == again["total_wall_s"]
    # an interrupted phase (its final model missing) is continued from its checkpoint, and its time adds
    # up; an invocation killed before it could record its seconds (its mark left) is counted as unmeasured
    fixture_record = (out / "recipe.json").read_bytes()
    (out / "mirror" / "final_model.zip").unlink()
    killed = json.loads(fixture_record)
    killed["phases"]["mirror"]["running_since"] = "2026-12-22T00:00:00+00:00"
    (out / "recipe.json").write_text(json.dumps(killed))
    settings = {"data": small_dataset_path, "content": ("walk",), "style": ("normal",), "out": out, "base_timesteps": 512,
                "mirror_timesteps": 512, "envs": 4, "eval_every": 512}
    continued = train_recipe(RecipeConfig(**settings))
    assert continued["phases"]["mirror"]["invocations"] == mirror["invocations"] + 1
    assert continued["phases"]["mirror"]["wall_s"] > mirror["wall_s"] and continued["phases"]["base"] == base
    assert continued["phases"]["mirror"]["unmeasured_invocations"] == 1 and "running_since" not in continued["phases"]["mirror"]
    assert trained_samples(out / "mirror" / "final_model.zip") == 512
    # other settings in the same folder are refused by name, and nothing is written
    before = (out / "recipe.json").read_bytes()
    with pytest.raises(ImitationConfigError, match="seed: saved 0, given 1"):
        train_recipe(RecipeConfig(**{**settings, "seed": 1}))
    assert (out / "recipe.json").read_bytes() == before
    (out / "recipe.json").write_bytes(fixture_record)  # the shared fixture's record as it made it (finished, all measured)


def test_a_budgeted_recipe_decays_each_phase_over_its_budget(small_dataset_path: Path, tmp_path: Path) -> None:
    for phase in ("base", "mirror"):
        capped, _ = phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path, max_wall_s=6600.0), phase)
        plain, _ = phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path), phase)
        assert capped.ppo.learning_rate_schedule == "linear-wall" and capped.max_wall_s == 6600.0
        assert plain.ppo.learning_rate_schedule == "linear" and plain.max_wall_s is None
    tuned, _ = phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path, max_wall_s=6600.0), "mirror")
    assert tuned.ppo.learning_rate == 3e-5  # the fine-tune's own rate is kept beside the schedule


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


@pytest.mark.slow
def test_missing_dataset_is_named(tmp_path: Path, capsys) -> None:
    assert main(["--data", str(tmp_path / "nope.npz"), "--out", str(tmp_path / "r")]) == 2
    assert "motion dataset not found" in capsys.readouterr().err and not (tmp_path / "r").exists()


def test_base_mirror_trains_the_base_on_the_mirror_images_and_an_older_folder_reads_without_it(small_dataset_path: Path,
                                                                                               tmp_path: Path) -> None:
    plain, given = phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path), "base")
    assert not plain.mirror and "mirror" not in given  # the default: the base on the clips alone
    mirrored, given = phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path, base_mirror=True), "base")
    assert mirrored.mirror and given["mirror"] is True
    fine_tune, _ = phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path, base_mirror=True), "mirror")
    assert fine_tune.mirror  # the fine-tune is on the mirror images either way
    old = as_json(RecipeConfig(data=small_dataset_path, out=tmp_path))
    del old["base_mirror"]  # a recipe folder started before the setting: its base trained without mirror images
    (tmp_path / "recipe.json").write_text(json.dumps({"recipe": old, "phases": {}}))
    with pytest.raises(ImitationConfigError, match="base_mirror: saved False, given True"):
        read_record(RecipeConfig(data=small_dataset_path, out=tmp_path, base_mirror=True))
    assert read_record(RecipeConfig(data=small_dataset_path, out=tmp_path))["recipe"]["base_mirror"] is False


def test_prioritised_starts_draw_the_bases_starts_by_pooled_failure_and_an_older_folder_reads_without_it(small_dataset_path: Path,
                                                                                                         tmp_path: Path) -> None:
    plain, _ = phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path), "base")
    assert (plain.env.start_sampling, plain.env.failure_stats, plain.env.clip_sampling) == ("uniform", "env", "failure")
    prioritised, _ = phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path, prioritised_starts=True), "base")
    assert (prioritised.env.start_sampling, prioritised.env.failure_stats) == ("failure", "worker")
    old = as_json(RecipeConfig(data=small_dataset_path, out=tmp_path))
    del old["prioritised_starts"]  # a recipe folder started before the setting: uniform starts, rates per env
    (tmp_path / "recipe.json").write_text(json.dumps({"recipe": old, "phases": {}}))
    with pytest.raises(ImitationConfigError, match="prioritised_starts: saved False, given True"):
        read_record(RecipeConfig(data=small_dataset_path, out=tmp_path, prioritised_starts=True))
    assert read_record(RecipeConfig(data=small_dataset_path, out=tmp_path))["recipe"]["prioritised_starts"] is False


@pytest.mark.slow
def test_gamma_sets_the_bases_discount_the_fine_tune_inherits_it_and_an_older_folder_reads_095(
        tiny_recipe: tuple[Path, list[str]], small_dataset_path: Path, tmp_path: Path) -> None:
    import shutil

    from imitation.train import with_init_defaults

    assert phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path), "base")[0].ppo.gamma == 0.95
    recipe = RecipeConfig(data=small_dataset_path, out=tmp_path / "r", gamma=0.99)
    base, given = phase_config(recipe, "base")
    assert base.ppo.gamma == 0.99 and given["ppo"]["gamma"] == 0.99
    # the fine-tune is not given a discount: it takes its init run's (here a base trained at 0.99)
    out, _ = tiny_recipe
    shutil.copytree(out / "base", tmp_path / "r" / "base")
    record = json.loads((tmp_path / "r" / "base" / "config.json").read_text())
    record["train"]["ppo"]["gamma"] = 0.99
    (tmp_path / "r" / "base" / "config.json").write_text(json.dumps(record))
    tuned, given = phase_config(recipe, "mirror")
    assert "gamma" not in given["ppo"]
    tuned = with_init_defaults(tuned, given)
    assert tuned.ppo.gamma == 0.99 and tuned.ppo.learning_rate == 3e-5
    with pytest.raises(ImitationConfigError, match=r"gamma must be in \(0, 1\]"):
        RecipeConfig(data=small_dataset_path, out=tmp_path, gamma=1.5)
    old = as_json(RecipeConfig(data=small_dataset_path, out=tmp_path))
    del old["gamma"]  # a recipe folder started before the setting trained at 0.95
    (tmp_path / "recipe.json").write_text(json.dumps({"recipe": old, "phases": {}}))
    with pytest.raises(ImitationConfigError, match="gamma: saved 0.95, given 0.99"):
        read_record(RecipeConfig(data=small_dataset_path, out=tmp_path, gamma=0.99))
    assert read_record(RecipeConfig(data=small_dataset_path, out=tmp_path))["recipe"]["gamma"] == 0.95


def test_desired_kl_makes_the_bases_rate_kl_adaptive_and_an_older_folder_reads_without_it(small_dataset_path: Path,
                                                                                            tmp_path: Path) -> None:
    assert phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path), "base")[0].ppo.desired_kl == 0.02  # the default
    assert phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path, desired_kl=None), "base")[0].ppo.desired_kl is None
    base, given = phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path, desired_kl=0.02), "base")
    assert base.ppo.desired_kl == 0.02 and "desired_kl" not in phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path,
                                                                                         desired_kl=0.02), "mirror")[1]["ppo"]
    with pytest.raises(ImitationConfigError, match="desired_kl must be > 0"):
        RecipeConfig(data=small_dataset_path, out=tmp_path, desired_kl=0.0)
    old = as_json(RecipeConfig(data=small_dataset_path, out=tmp_path))
    del old["desired_kl"]
    (tmp_path / "recipe.json").write_text(json.dumps({"recipe": old, "phases": {}}))
    with pytest.raises(ImitationConfigError, match="desired_kl: saved None, given 0.02"):
        read_record(RecipeConfig(data=small_dataset_path, out=tmp_path, desired_kl=0.02))
