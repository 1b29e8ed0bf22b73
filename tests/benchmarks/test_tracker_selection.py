"""experiments/tracker_selection.py: candidates scored side by side on training clips only."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from experiments.tracker_selection import main, parse_candidate

TRACKER = Path(__file__).resolve().parents[2] / "models" / "tracker"


def test_the_same_weights_twice_score_the_same_and_do_not_reach_the_margin(bandai_dataset_path: Path, tmp_path: Path) -> None:
    code = main(["--candidate", f"shipped={TRACKER}", "--candidate", f"again={TRACKER}@final", "--data", str(bandai_dataset_path),
                 "--every", "40", "--work", str(tmp_path / "work"), "--out", str(tmp_path)])
    assert code == 0
    record = json.loads((tmp_path / "tracker_selection.json").read_text())
    a, b = record["candidates"]["shipped"], record["candidates"]["again"]
    assert record["clips"] == len(a["per_clip"]) >= 2
    assert all(name.split("_")[1] == "walk" for name in a["per_clip"])  # training walks only
    assert a["summary"]["normalized_return"] == b["summary"]["normalized_return"] > 0.3
    page = (tmp_path / "tracker_selection.md").read_text()
    assert "| again |" in page and "| +0.000 | no |" in page


@pytest.mark.parametrize(
    "spec, words",
    [("noequals", "expected LABEL=RUN_DIR"), (f"x={TRACKER}@middle", "choose one of final, best, latest"),
     ("x=/no/such/run", "no such run folder")],
)
def test_a_bad_candidate_is_named(spec: str, words: str) -> None:
    with pytest.raises(SystemExit, match=words):
        parse_candidate(spec)
