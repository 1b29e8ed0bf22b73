"""experiments/tracker_speed.py: the shipped tracker on held-out walks played at other speeds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.lib.common import REPO
from experiments.tracker_speed import main
from tests.benchmarks.independent import judged


def test_the_shipped_tracker_scores_real_walks_played_faster(bandai_dataset_path: Path, tmp_path: Path) -> None:
    argv = ["--data", str(bandai_dataset_path), "--every", "10", "--speeds", "1,1.3", "--work", str(tmp_path / "work"),
            "--out", str(tmp_path), "--tracker", str(REPO / "models" / "tracker")]
    assert main(argv) == 0
    record = json.loads((tmp_path / "tracker_speed.json").read_text())
    frames = record["frames"]
    assert set(frames) == {"x1", "x1.3"} and len(frames["x1"]) == 3  # walks 0, 10, 20 of the 21
    for name, n in frames["x1"].items():  # the same walks, 1/1.3 the frames
        assert frames["x1.3"][name] == int((n - 1) / 1.3) + 1
    rows = record["trackers"]["models/tracker"]
    assert {k: r["clips"] for k, r in rows.items()} == {"x1": 3, "x1.3": 3}
    # at factor 1 the walks are the recorded ones: the success is what imitation.judge finds on them
    expected = judged(bandai_dataset_path, list(frames["x1"]), REPO / "models" / "tracker")
    assert rows["x1"]["summary"]["success_rate"] == pytest.approx(sum(expected.values()) / 3)


@pytest.mark.parametrize(("extra", "needle"), [(["--speeds", "1,x"], "--speeds"), (["--speeds", "1,1"], "distinct"),
                                               (["--every", "0"], "--every"), (["--tracker", "nowhere"], "no final_model.zip")])
def test_bad_options_are_named_before_anything_runs(extra: list[str], needle: str, capsys) -> None:
    with pytest.raises(SystemExit, match=needle):
        main(extra)
