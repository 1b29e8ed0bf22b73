"""experiments/servo_lag.py: the servos' damping lag on real walks, and what the feed-forward takes out."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cosmo.data.clip import Clip
from experiments.servo_lag import lag_share, main, servo_error_rad, servo_model, style_of


def test_the_feed_forward_cuts_the_servo_error_on_a_real_walk(ref_walk: Clip) -> None:
    model = servo_model()
    plain, led = servo_error_rad(ref_walk, model, False), servo_error_rad(ref_walk, model, True)
    assert 0.01 < plain < 0.2  # rad: the servos alone follow a walk, with a lag
    assert led < 0.6 * plain  # measured 0.35-0.45 x on the D_T walks
    share = lag_share(ref_walk, model)
    assert 0 < share["all"] < share["knees"] < 1  # the knees move fastest


@pytest.mark.slow
def test_the_page_has_every_style_with_its_errors_and_returns(bandai_dataset_path: Path, tmp_path: Path) -> None:
    assert main(["--data", str(bandai_dataset_path), "--every", "30", "--work", str(tmp_path / "work"), "--out", str(tmp_path)]) == 0
    record = json.loads((tmp_path / "servo_lag.json").read_text())
    assert sum(r["clips"] for r in record["styles"].values()) == 4  # 91 D_T walks, every 30th
    for r in record["styles"].values():
        assert 0 < r["error_rad_feedforward"] < r["error_rad_plain"]
    page = (tmp_path / "servo_lag.md").read_text()
    assert "(every 30-th)" in page and "return `shipped`" in page
    assert set(record["returns"]["shipped"]) == {"active", "elderly", "exhausted", "feminine", "masculine", "normal", "youthful"}


def test_bad_names_and_pages_are_named(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="'walk_x' is not among the 1 clips measured"):
        style_of("walk_x", {"walk_y": "normal"})
    with pytest.raises(SystemExit, match="no results file"):
        main(["--returns-page", "nothing_here", "--results", str(tmp_path)])
