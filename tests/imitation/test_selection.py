"""imitation.selection and the recipe's selection step: candidates spaced over a run, scored on training clips."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from imitation.callbacks import read_curve
from imitation.errors import ImitationConfigError, RunFolderError
from imitation.export import export_policy
from imitation.recipe import RecipeConfig, train_recipe
from imitation.run_folder import RunFolder, trained_samples
from imitation.selection import Candidate, pick_winner, spaced_steps


@pytest.mark.parametrize(
    ("available", "final", "points", "expected"),
    [
        (list(range(100_000, 1_600_000, 100_000)) + [1_501_184], 1_501_184, 3, [500_000, 1_000_000]),
        (list(range(100_000, 1_600_000, 100_000)), 1_501_184, 4, [400_000, 800_000, 1_100_000]),
        ([512], 1024, 4, [512]),  # every point nearest the same checkpoint: taken once
        ([1024, 2048], 1024, 3, []),  # no checkpoint below the final weights
        ([100, 200], 300, 1, []),  # one point: the final weights alone
    ],
)
def test_spaced_steps_are_the_checkpoints_nearest_even_fractions(available: list[int], final: int, points: int,
                                                                 expected: list[int]) -> None:
    assert spaced_steps(available, final, points) == expected


def test_bad_points_and_missing_scores_are_named() -> None:
    with pytest.raises(ImitationConfigError, match="points must be >= 1"):
        spaced_steps([1], 2, 0)
    a, b = Candidate("a", Path("a.zip"), Path("a.pkl"), 10), Candidate("b", Path("b.zip"), Path("b.pkl"), 20)
    with pytest.raises(RunFolderError, match=r"no score for candidates \['b'\]"):
        pick_winner([a, b], {"a": {"summary": {"normalized_return": 0.5}}})


def test_the_winner_has_the_highest_return_and_a_tie_goes_to_the_later() -> None:
    a, b = Candidate("a", Path("a.zip"), Path("a.pkl"), 10), Candidate("b", Path("b.zip"), Path("b.pkl"), 20)
    assert pick_winner([a, b], {"a": {"summary": {"normalized_return": 0.6}}, "b": {"summary": {"normalized_return": 0.5}}}) == a
    assert pick_winner([a, b], {"a": {"summary": {"normalized_return": 0.5}}, "b": {"summary": {"normalized_return": 0.5}}}) == b


def copy_recipe(source: Path, dest: Path) -> Path:
    """A copy of a finished recipe folder that the recipe accepts as its own (its record's out moved)."""
    shutil.copytree(source, dest)
    record = json.loads((dest / "recipe.json").read_text())
    record["recipe"] = {k: v for k, v in record["recipe"].items() if not k.startswith("select_")}  # as recorded before selection existed
    record["recipe"]["out"] = str(dest)
    (dest / "recipe.json").write_text(json.dumps(record))
    return dest


@pytest.mark.slow
def test_the_recipe_selects_among_the_fine_tunes_weights_inside_its_record(tiny_recipe: tuple[Path, list[str]],
                                                                           small_dataset_path: Path, tmp_path: Path) -> None:
    out = copy_recipe(tiny_recipe[0], tmp_path / "recipe")
    mirror = RunFolder(out / "mirror")
    # a second checkpoint halfway (the final weights under another step's name: they must score the same)
    for src, dst in zip(mirror.checkpoint_files(512), mirror.checkpoint_files(256), strict=True):
        shutil.copy2(src, dst)
    settings = {"data": small_dataset_path, "content": ("walk",), "style": ("normal",), "out": out, "base_timesteps": 512,
                "mirror_timesteps": 512, "envs": 4, "eval_every": 512, "select_checkpoints": 2, "export": tmp_path / "export"}
    before = json.loads((out / "recipe.json").read_text())
    record = train_recipe(RecipeConfig(**settings))
    selection = record["selection"]
    assert record["phases"] == before["phases"]  # the finished trainings are not touched
    assert list(selection["candidates"])[:2] == ["checkpoint_256", "final"] and selection["clips"] >= 1
    half, final = selection["candidates"]["checkpoint_256"], selection["candidates"]["final"]
    assert half["samples"] == 256 and final["samples"] == 512
    assert half["summary"]["normalized_return"] == final["summary"]["normalized_return"]  # same weights, same score
    assert set(half["per_clip"]) == set(final["per_clip"]) and all("_walk_normal_" in n for n in final["per_clip"])
    assert selection["winner"] == "final"  # the tie goes to the later weights
    assert record["total_wall_s"] == pytest.approx(sum(p["wall_s"] for p in record["phases"].values()) + selection["wall_s"])
    assert trained_samples(tmp_path / "export" / "final_model.zip") == 1024
    assert json.loads((out / "recipe.json").read_text())["recipe"]["select_checkpoints"] == 2
    assert selection["unmeasured_invocations"] == 0 and "running_since" not in selection
    # the same command again keeps the selection; another selection in the same folder is refused by name
    assert train_recipe(RecipeConfig(**settings))["selection"] == selection
    with pytest.raises(ImitationConfigError, match="select_checkpoints: saved 2, given 3"):
        train_recipe(RecipeConfig(**{**settings, "select_checkpoints": 3}))
    # a selection killed before it finished (its mark left) is run again, and its lost seconds are counted as unmeasured
    killed = json.loads((out / "recipe.json").read_text())
    killed["selection"] = {"running_since": "2026-12-22T00:00:00+00:00", "unmeasured_invocations": 0}
    (out / "recipe.json").write_text(json.dumps(killed))
    again = train_recipe(RecipeConfig(**{**settings, "select_workers": 1}))["selection"]
    assert again["unmeasured_invocations"] == 1 and again["winner"] == "final" and again["candidates"].keys() == selection["candidates"].keys()


def test_an_exported_checkpoint_keeps_its_history_up_to_its_samples(tiny_recipe: tuple[Path, list[str]], tmp_path: Path) -> None:
    mirror = RunFolder(copy_recipe(tiny_recipe[0], tmp_path / "recipe") / "mirror")
    export = export_policy(mirror.root, tmp_path / "export", files=mirror.checkpoint_files(512))
    rows = read_curve(export / "learning_curve.csv")
    assert trained_samples(export / "final_model.zip") == 1024 and rows[-1]["samples"] == 1024
    # the final's curve ends there too (its rows compared NaN-aware: the mirror fine-tune's evaluation of its init, at
    # 0 samples of its own, has no training episodes to summarise)
    np.testing.assert_equal(rows, read_curve(export_policy(mirror.root, tmp_path / "again") / "learning_curve.csv"))
    for src, dst in zip(mirror.checkpoint_files(512), mirror.checkpoint_files(256), strict=True):
        shutil.copy2(src, dst)
    (mirror.checkpoints / "rl_model_vecnormalize_256_steps.pkl").unlink()
    with pytest.raises(RunFolderError, match="the weights to export are missing"):
        export_policy(mirror.root, tmp_path / "broken", files=mirror.checkpoint_files(256))
    assert not (tmp_path / "broken").exists()


@pytest.mark.parametrize(
    ("fields", "needle"),
    [
        ({"select_checkpoints": -1}, "select_checkpoints must be >= 0"),
        ({"select_checkpoints": 3, "select_content": ()}, "select_content must name at least one"),
        ({"select_checkpoints": 3, "max_wall_s": 600.0, "select_reserve_s": 600.0}, "must leave part of max_wall_s"),
    ],
)
def test_bad_selection_settings_are_named(small_dataset_path: Path, fields: dict, needle: str) -> None:
    with pytest.raises(ImitationConfigError, match=needle):
        RecipeConfig(data=small_dataset_path, **fields)
