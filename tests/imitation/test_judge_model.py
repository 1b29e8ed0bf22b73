"""models/judge: the tracker shipped until the stage-2 tracker replaced it (trained on walks and
turns alone), kept as an independent judge: it never selects or makes anything. It loads, and it
reproduces the score its lineage records on the held-out (D_R) Bandai walks."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from imitation.config import EvalConfig
from imitation.evaluate import evaluate
from imitation.library import ClipFilter, gather_clips, retarget_all, save_library
from imitation.run_folder import RunFolder, read_run_config

JUDGE = Path(__file__).resolve().parents[2] / "models" / "judge"


def test_the_judge_is_the_walks_and_turns_tracker_with_its_lineage() -> None:
    config, info = read_run_config(RunFolder(JUDGE))
    assert set(config.content) == {"walk", "walk-turn-left", "walk-turn-right"} and info["filter"]["split"] == "train"
    stages = json.loads((JUDGE / "lineage.json").read_text())["stages"]
    assert [s["stage"] for s in stages] == [1] and stages[0]["init"] is None
    assert sum(p.stat().st_size for p in JUDGE.iterdir()) < 8 * 2**20


@pytest.mark.slow
def test_it_reproduces_its_recorded_score_on_the_held_out_walks(bandai_dataset_path: Path, tmp_path: Path) -> None:
    recorded = json.loads((JUDGE / "lineage.json").read_text())["stages"][0]["scores"]["ref"]["groups"]["held-out walks"]
    walks = retarget_all(gather_clips([bandai_dataset_path], ClipFilter(content=("walk",), split="ref")), workers=2)
    assert len(walks) == 21
    result = evaluate(JUDGE, EvalConfig(clip=save_library(tmp_path / "walks.npz", walks), episodes=1))
    assert round(result["summary"]["success_rate"], 2) == recorded["success_rate"]
    assert result["summary"]["normalized_return"] == pytest.approx(recorded["normalized_return"], abs=1e-3)
