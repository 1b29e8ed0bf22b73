"""experiments/tracker_falls.py: the held-out walks by speed beside the falls the tracker_recipe pages record."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from experiments import RESULTS
from experiments.tracker_falls import main, page_falls, speed_split

SPEEDS = {f"w{i}": 0.5 + 0.1 * i for i in range(10)}  # w9 the fastest


def test_falls_on_the_fast_walks_are_unlikely_by_chance_and_on_the_slow_ones_are_not() -> None:
    fast = speed_split(SPEEDS, {"page": {"a": ["w9", "w8"], "b": ["w9", "w7"]}})
    assert fast["fast"] == 5 and fast["falls_fast"] == 4 and fast["falls_slow"] == 0 and fast["distinct"] == 3
    assert fast["p_chance"] == pytest.approx(10 / 120)  # C(5, 3) / C(10, 3)
    slow = speed_split(SPEEDS, {"page": {"a": ["w0", "w1"], "b": []}})
    assert slow["falls_fast"] == 0 and slow["falls_slow"] == 2 and slow["p_chance"] == 1.0
    assert speed_split(SPEEDS, {"page": {"a": []}})["p_chance"] == 1.0


def test_the_committed_pages_falls_are_marked_beside_real_walking_speeds(bandai_dataset_path: Path, tmp_path: Path) -> None:
    assert main(["--data", str(bandai_dataset_path), "--out", str(tmp_path)]) == 0
    record = json.loads((tmp_path / "tracker_falls.json").read_text())
    speeds = record["speeds_mps"]
    assert len(speeds) == 21 and all(0.4 < v < 2.5 for v in speeds.values())  # walking, in m/s
    # the falls, read from the committed page's own per-clip results (success below 1 from frame 0)
    page_record = json.loads((RESULTS / "tracker_recipe_selection_seed1.json").read_text())
    expected = {label: sorted(n for n, c in row["per_clip"].items() if c["success_rate"] < 1) for label, row in page_record["trackers"].items()}
    assert record["falls"]["tracker_recipe_selection_seed1"] == expected and any(expected.values())
    page = (tmp_path / "tracker_falls.md").read_text()
    fastest = max(speeds, key=speeds.get)
    assert page.index(f"| {fastest} |") < page.index(f"| {min(speeds, key=speeds.get)} |")  # fastest first
    assert set(record["split"]["training_share_fast"]) == {"walk", "walk-turn-left", "walk-turn-right"}
    assert all(0 < share < 1 for share in record["split"]["training_share_fast"].values()) and "The trackers' training clips" in page
    assert record["split"]["falls_fast"] + record["split"]["falls_slow"] == sum(
        len(fell) for trackers in record["falls"].values() for fell in trackers.values())


def test_a_missing_or_foreign_page_is_named(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="no results file"):
        page_falls(tmp_path / "nope.json")
    (tmp_path / "other.json").write_text("{}")
    with pytest.raises(SystemExit, match="is not a tracker_recipe page"):
        page_falls(tmp_path / "other.json")
