"""experiments/tracker_runs.py: every recipe run's page side by side, each training once, and the spread across them."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from experiments import RESULTS
from experiments.tracker_runs import NotARecipePage, distinct_runs, levers, main, read_page, spread
from imitation.recipe import PREDATED


def _row(page: str, started: str, date: str, success: float, ret: float, falls: tuple[str, ...] = ()) -> dict:
    return {"page": page, "training": ["runs/x", started], "date": date, "success": success, "return": ret, "falls": list(falls)}


def test_the_levers_label_names_only_what_differs_from_the_first_recipe() -> None:
    assert levers(PREDATED) == "plain"
    changed = {**PREDATED, "velocity_feedforward": True, "base_mirror": True, "prioritised_starts": True, "gamma": 0.99,
               "desired_kl": 0.02, "speeds": [0.9, 1.1]}
    assert levers(changed) == "lead + base-mirror + speeds 0.9/1.1 + prio + gamma 0.99 + KL 0.02"


def test_a_training_scored_twice_is_counted_once_by_its_later_page() -> None:
    rows = [_row("first", "t0", "d1", 0.8, 0.6), _row("rescored", "t0", "d2", 0.8, 0.6), _row("other", "t1", "d3", 0.9, 0.7)]
    kept, superseded = distinct_runs(rows)
    assert [r["page"] for r in kept] == ["rescored", "other"]
    assert superseded == {"first": "rescored"}


def test_the_spread_counts_the_targets_and_a_bad_run_moves_it() -> None:
    good = [_row(f"r{i}", f"t{i}", f"d{i}", 0.9, 0.66 + 0.01 * i) for i in range(4)]
    s = spread(good)
    assert s["runs"] == 4 and s["meet_both"] == 4 and s["meet_return"] == 4
    assert s["return_mean"] == pytest.approx(0.675) and s["p_return_one_run"] > 0.9
    worse = spread(good + [_row("bad", "t9", "d9", 0.62, 0.55)])
    assert worse["meet_both"] == 4 and worse["meet_success"] == 4 and worse["return_mean"] < s["return_mean"]
    assert worse["p_return_one_run"] < s["p_return_one_run"] and worse["p_return_two_runs"] == pytest.approx(worse["p_return_one_run"] ** 2)
    # 0.8 success meets, a return just short of 0.65 does not
    assert spread([_row("edge", "t", "d", 0.8, 0.6499)])["meet_both"] == 0


@pytest.mark.slow
def test_the_committed_pages_give_one_row_per_training_with_their_own_figures(tmp_path: Path) -> None:
    assert main(["--out", str(tmp_path)]) == 0
    record = json.loads((tmp_path / "tracker_runs.json").read_text())
    pages = {r["page"]: r for r in record["runs"]}
    assert "tracker_recipe_wall_schedule" not in pages and record["superseded"]["tracker_recipe_wall_schedule"] == "tracker_recipe_selection_seed0"
    ff0 = json.loads((RESULTS / "tracker_recipe_ff_seed0.json").read_text())
    assert pages["tracker_recipe_ff_seed0"]["return"] == ff0["trackers"]["recipe"]["summary"]["normalized_return"]
    assert pages["tracker_recipe_ff_seed0"]["levers"] == "lead" and pages["tracker_recipe_selection_seed1"]["levers"] == "plain"
    assert all(r["shipped_success"] == 1.0 for r in record["runs"])  # the shipped tracker scores the same in every run
    assert record["spread"]["runs"] == sum(r["schedule"] == "linear-wall" for r in record["runs"]) < len(record["runs"])
    falls = record["falls"]
    assert falls and max(falls.values()) <= record["spread"]["runs"] and all(n.startswith("dataset-2_walk_") for n in falls)
    page = (tmp_path / "tracker_runs.md").read_text()
    assert "| `tracker_recipe_ff_seed0` | 0 | lead |" in page and "**met**" in page and "left out: `tracker_recipe`" in page


def test_a_missing_or_foreign_page_is_named(tmp_path: Path) -> None:
    with pytest.raises(NotARecipePage, match="no results file"):
        read_page(tmp_path / "nope.json")
    (tmp_path / "tracker_recipe_other.json").write_text(json.dumps({"command": "x"}))
    with pytest.raises(NotARecipePage, match=r"not a tracker_recipe page \(missing \['recipe', 'trackers'"):
        read_page(tmp_path / "tracker_recipe_other.json")
    with pytest.raises(SystemExit, match="--page: .*not a tracker_recipe page"):
        main(["--results", str(tmp_path), "--out", str(tmp_path / "out")])
    assert not (tmp_path / "out").exists()  # nothing written
    with pytest.raises(SystemExit, match="no tracker_recipe pages"):
        main(["--results", str(tmp_path / "empty"), "--out", str(tmp_path / "out")])


def test_a_page_of_another_schedule_alone_gives_no_spread(tmp_path: Path) -> None:
    shutil.copy(RESULTS / "tracker_recipe.json", tmp_path / "tracker_recipe.json")
    with pytest.raises(SystemExit, match="'linear-wall' schedule"):
        main(["--results", str(tmp_path), "--out", str(tmp_path / "out")])
