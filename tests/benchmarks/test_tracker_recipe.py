"""experiments/tracker_recipe.py: the recipe trained as one timed run, then scored held out beside a baseline."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from experiments.tracker_recipe import main, markdown


def cells(page: str, first: str) -> list[str]:
    """The cells of the page's table row whose first cell is `first` (one such row), stripped."""
    rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in page.splitlines() if line.startswith("|")]
    (row,) = [r for r in rows if r[0] == first]
    return row


def says(page: str, *tokens: str) -> bool:
    """Whether the page has these tokens in this order (in one paragraph), whatever the words between them."""
    return any(re.search(".*".join(re.escape(t) for t in tokens), para, re.S) for para in page.split("\n\n"))


@pytest.mark.slow
def test_recipe_is_timed_against_the_budget_and_scored_beside_the_shipped_tracker(tiny_recipe: tuple[Path, list[str]], tmp_path: Path) -> None:
    _, recipe_argv = tiny_recipe  # trained already: the benchmark reads it (its options are the recipe's, --out is --out-run)
    argv = [("--out-run" if a == "--out" else a) for a in recipe_argv] + ["--work", str(tmp_path / "work"), "--out", str(tmp_path)]
    assert main(argv) == 0
    record = json.loads((tmp_path / "tracker_recipe.json").read_text())
    assert record["recipe"]["total_samples"] == 1024 and record["clips"] >= 1
    recipe, baseline = record["trackers"]["recipe"], record["trackers"]["baseline"]
    assert recipe["samples"] == 1024 and baseline["samples"] > 1_000_000
    assert set(recipe["per_clip"]) == set(baseline["per_clip"]) and all("_walk_" in n for n in recipe["per_clip"])
    # 1,024 samples do not track a walk; the shipped tracker does, and only it meets the targets
    assert baseline["summary"]["normalized_return"] > 0.4 > recipe["summary"]["normalized_return"]
    page = (tmp_path / "tracker_recipe.md").read_text()
    assert "within the 2-h budget" in page and "| misses |" in page
    fell = sorted(n for n, clip in recipe["per_clip"].items() if clip["success_rate"] < 1)
    assert fell and f"- recipe falls on {len(fell)} of {record['clips']}: {', '.join(fell)}" in page
    # the finished recipe is read, not retrained; a budget it exceeds is said so
    assert main([*argv, "--budget-h", "1e-6"]) == 0
    again = json.loads((tmp_path / "tracker_recipe.json").read_text())
    assert again["recipe"]["phases"] == record["recipe"]["phases"]
    assert "**over** the 1e-06-h budget" in (tmp_path / "tracker_recipe.md").read_text()
    # an invocation killed before recording its seconds makes the total a lower bound, never "within"
    again["recipe"]["phases"]["mirror"]["unmeasured_invocations"] = 1
    page = markdown({**again, "budget_h": 2.0})
    assert "at least (1 invocation(s) were killed" in page and "within the" not in page


def test_cap_bounds_the_recipe_by_the_budget_and_the_page_says_how_far_it_got(
    monkeypatch: pytest.MonkeyPatch, small_dataset_path: Path, tmp_path: Path
) -> None:
    import experiments.tracker_recipe as bench

    given = []

    def stop(recipe):
        given.append(recipe)
        raise RuntimeError("stop here")

    monkeypatch.setattr(bench, "train_recipe", stop)
    monkeypatch.setattr(bench, "ensure_dataset", lambda data, mocap: None)
    for extra, cap in (([], None), (["--cap"], 2 * 3600 - 600.0), (["--cap", "--budget-h", "1", "--setup-reserve-s", "60"], 3540.0)):
        with pytest.raises(RuntimeError, match="stop here"):
            main(["--data", str(small_dataset_path), "--out-run", str(tmp_path / "r"), *extra])  # a real file: RecipeConfig checks it
        assert given[-1].max_wall_s == cap
    record = {"command": "c", "date": "d", "commit": "x", "machine": {"cpu": "cpu", "cores": 2}, "budget_h": 2.0, "cap_s": 6600.0, "clips": 1, "trackers": {},
              "recipe": {"folder": "f", "recipe": {"seed": 0, "base_timesteps": 4_500_000, "mirror_timesteps": 1_500_000},
                         "total_wall_s": 7000.0, "total_samples": 3_000_000,
                         "phases": {"base": {"samples": 2_250_000, "wall_s": 5000.0, "invocations": 1},
                                    "mirror": {"samples": 750_000, "wall_s": 2000.0, "invocations": 1}}}}
    page = markdown(record)
    assert says(page, "6600 s", "600 s kept") and "at most" not in page  # no limits recorded: none claimed
    assert says(page, "3,000,000", "6,000,000", "50%") and "within the 2-h budget" in page
    assert cells(page, "mirror") == ["mirror", "750,000", "2000", "375", "1"] and cells(page, "**total**")[:2] == ["**total**", "3,000,000"]
    assert page.index("| mirror |") < page.index("| **total** |")  # the table stays whole
    assert "stopped them mid-schedule" in page  # a record from before the schedule was recorded: the sample schedule
    for phase in record["recipe"]["phases"].values():
        phase["learning_rate_schedule"] = "linear-wall"
    assert "decayed to 0 over each phase's share of the budget" in markdown(record)


def test_the_page_shows_the_selection_inside_the_budget_and_what_the_trainings_were_left() -> None:
    summary = {"success_rate": 0.9, "normalized_return": 0.6, "g_mpjpe_mm": 120.0}
    candidate = {"samples": 500_000, "seconds": 250.0, "summary": summary}
    record = {"command": "c", "date": "d", "commit": "x", "machine": {"cpu": "cpu", "cores": 2}, "budget_h": 2.0, "cap_s": 6650.0, "clips": 1, "trackers": {},
              "recipe": {"folder": "f", "recipe": {"seed": 1, "base_timesteps": 4_500_000, "mirror_timesteps": 1_500_000,
                                                    "select_checkpoints": 3, "select_reserve_s": 1200.0},
                         "total_wall_s": 6000.0, "total_samples": 6_000_000,
                         "phases": {"base": {"samples": 4_500_000, "wall_s": 4000.0, "invocations": 1, "learning_rate_schedule": "linear-wall", "limit_s": 4088.0},
                                    "mirror": {"samples": 1_500_000, "wall_s": 1500.0, "invocations": 1, "learning_rate_schedule": "linear-wall", "limit_s": 1293.0}},
                         "selection": {"clips": 91, "content": ["walk"], "split": "train", "winner": "final", "wall_s": 500.0,
                                       "candidates": {"checkpoint_500000": candidate,
                                                      "final": {**candidate, "samples": 1_501_184, "summary": {**summary, "normalized_return": 0.65}}}}}}
    page = markdown(record)
    assert says(page, "6650 s", "550 s kept", "4088 s (base)", "1293 s (mirror)")
    assert cells(page, "selection (2 candidates on 91 D_T clips)")[2] == "500" and cells(page, "**total**")[1:3] == ["6,000,000", "6000"]
    assert cells(page, "checkpoint_500000") == ["checkpoint_500000", "500,000", "90%", "0.600", "120", "250"]
    assert cells(page, "**final** (winner)")[1:4] == ["1,501,184", "90%", "0.650"]
    assert "only the winner (**final**) is scored held out" in page


@pytest.mark.parametrize(("args", "words"), [(["--every", "0"], "--every must be >= 1"), (["--baseline", "/no/such"], "no final_model.zip"),
                                             (["--cap", "--budget-h", "0.1"], "must leave part of the 0.1-h budget")])
def test_bad_arguments_are_named(args: list[str], words: str) -> None:
    with pytest.raises(SystemExit, match=words):
        main(args)
