"""models/performer: the general tracker's stage 3, kept as imitation.perform's default performer when
stage 4 replaced it in models/tracker. It loads, continues the tracker's lineage up to stage 3, and
reproduces the held-out walks score its lineage records."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from imitation.config import EvalConfig
from imitation.evaluate import evaluate
from imitation.library import ClipFilter, gather_clips, retarget_all, save_library
from imitation.perform import PerformConfig

MODELS = Path(__file__).resolve().parents[2] / "models"
PERFORMER = MODELS / "performer"


def test_the_performer_is_stage_3_of_the_shipped_trackers_lineage() -> None:
    mine = json.loads((PERFORMER / "lineage.json").read_text())["stages"]
    tracker = json.loads((MODELS / "tracker" / "lineage.json").read_text())["stages"]
    assert [s["stage"] for s in mine] == [1, 2, 3] and mine[-1]["total_samples"] == 16_021_568
    assert [(s["stage"], s["samples"]) for s in mine] == [(s["stage"], s["samples"]) for s in tracker[:3]]
    assert tracker[3]["init"] == "tracker" and len(tracker) >= 4  # the tracker went on from it
    assert PerformConfig().tracker == Path("models/performer")
    assert sum(p.stat().st_size for p in PERFORMER.iterdir()) < 8 * 2**20


@pytest.mark.slow
def test_it_reproduces_its_recorded_score_on_the_held_out_walks(bandai_dataset_path: Path, tmp_path: Path) -> None:
    recorded = json.loads((PERFORMER / "lineage.json").read_text())["stages"][-1]["scores"]["ref"]["groups"]["held-out walks"]
    walks = retarget_all(gather_clips([bandai_dataset_path], ClipFilter(content=("walk",), split="ref")), workers=2)
    result = evaluate(PERFORMER, EvalConfig(clip=save_library(tmp_path / "walks.npz", walks), episodes=1))
    assert result["summary"]["success_rate"] == pytest.approx(recorded["success_rate"])
    assert result["summary"]["normalized_return"] == pytest.approx(recorded["normalized_return"], abs=1e-3)
