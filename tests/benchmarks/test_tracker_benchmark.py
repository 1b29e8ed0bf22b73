"""benchmarks/tracker.py's reuse of an earlier from-scratch run (no training here)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from benchmarks.tracker import reusable_scratch
from imitation.config import TrainConfig


def _results(tmp_path: Path, **changes) -> Path:
    ppo = json.loads(json.dumps(dataclasses.asdict(TrainConfig().ppo)))
    ppo.update(changes.pop("ppo", {}))
    study = {"clip": "walk_a", "frames": 300, "budget": 1000, **changes,
             "runs": {"from scratch": {"samples_to_target": 640, "wall_s": 12.0, "curve": [], "config": ppo}}}  # fmt: skip
    path = tmp_path / "tracker.json"
    path.write_text(json.dumps({"command": "python benchmarks/tracker.py", "date": "d", "commit": "c", "machine": "m", "finetune": study}))
    return path


def test_a_matching_scratch_run_is_reused_and_says_where_from(tmp_path: Path) -> None:
    run = reusable_scratch(_results(tmp_path), "walk_a", 300, 1000)
    assert run["samples_to_target"] == 640
    assert run["reused_from"]["commit"] == "c"


@pytest.mark.parametrize(
    "changes, words",
    [({"clip": "walk_b"}, "its study was"), ({"budget": 500}, "its study was"), ({"ppo": {"n_epochs": 3}}, "other PPO settings")],
)
def test_a_scratch_run_of_another_clip_budget_or_ppo_setting_is_refused(tmp_path: Path, changes: dict, words: str) -> None:
    with pytest.raises(SystemExit, match=words):
        reusable_scratch(_results(tmp_path, **changes), "walk_a", 300, 1000)


def test_a_missing_results_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="no such file"):
        reusable_scratch(tmp_path / "absent.json", "walk_a", 300, 1000)
