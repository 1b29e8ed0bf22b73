"""experiments/wise_alpha.py: the WiSE-FT mixing coefficient scored on validation motion (a CMU walk)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cosmo.data.clip import Clip, save_clip
from experiments.wise_alpha import main, score_policy, winner
from imitation import train

TRACKER = Path(__file__).resolve().parents[2] / "models" / "tracker"


def test_the_ends_of_the_grid_are_the_two_policies(ref_walk: Clip, cmu_dir: Path, tmp_path: Path) -> None:
    clip = save_clip(tmp_path / "walk.npz", ref_walk)
    tuned = tmp_path / "tuned"
    assert train.main(["--clip", str(clip), "--init", str(TRACKER), "--out", str(tuned), "--timesteps", "256", "--envs", "1",
                       "--eval-every", "256", "--no-progress-bar", "--no-tensorboard"]) == 0
    argv = ["--tuned", str(tuned), "--alphas", "0,1", "--validation", str(cmu_dir / "02_01.bvh"), "--random-starts", "2",
            "--workers", "1", "--work", str(tmp_path / "work"), "--out", str(tmp_path)]
    assert main(argv) == 0
    record = json.loads((tmp_path / "wise_alpha.json").read_text())
    assert record["clip_names"] == ["02_01"] and set(record["alphas"]) == {"0", "1"}
    library = next((tmp_path / "work").glob("validation_*.npz"))
    shipped = score_policy(TRACKER, library, random_starts=2, seed=0)  # alpha 0 is the start policy itself
    zero = record["alphas"]["0"]
    assert zero["frame0_return"] == pytest.approx(shipped["frame0_return"]) and zero["score"] == pytest.approx(shipped["score"])
    assert zero["score"] == pytest.approx(0.5 * (zero["frame0_return"] + zero["random_start_return"]))
    assert record["winner"] in (0.0, 1.0) and "Highest score" in (tmp_path / "wise_alpha.md").read_text()


def test_ties_go_to_the_smaller_alpha_and_bad_grids_are_refused(tmp_path: Path) -> None:
    assert winner({0.2: {"score": 0.5}, 0.7: {"score": 0.5}, 0.9: {"score": 0.4}}) == 0.2
    with pytest.raises(SystemExit, match=r"--alphas must be numbers in \[0, 1\]"):
        main(["--tuned", str(tmp_path), "--alphas", "0,1.5"])
    with pytest.raises(SystemExit, match="validation file"):
        main(["--tuned", str(tmp_path), "--validation", str(tmp_path / "none.bvh")])
