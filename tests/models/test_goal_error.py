"""docs/DESIGN.md's goal error: the method's own state at s_L's time against s_L (cosmo.compose.goal_error)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosmo.compose import goal_error, goal_reach, own_state_at_goal
from cosmo.data.dataset import load_dataset
from cosmo.generate import GenerateConfig, generate


@pytest.fixture(scope="module")
def walk(bandai_dataset_path: Path) -> np.ndarray:
    ds = load_dataset(bandai_dataset_path)
    i = next(i for i in ds.indices("ref") if ds.content[i] == "walk")
    return ds.clip_positions(i).astype(np.float64)[:120]


def test_a_walk_that_arrives_in_step_has_a_small_goal_error_and_the_seam_step_does_not(walk: np.ndarray) -> None:
    # the recorded walk itself, s_L its last frame: its own frames before it extrapolate onto s_L
    own, how = own_state_at_goal(walk, "global")
    error = goal_error(own, walk[-1], how)
    step = goal_reach(walk, walk[-2], walk[-1], walk[1], walk[0])["end"]
    assert error["root_mm"] < 10.0 and not error["by_construction"] and "extrapolated" in error["how"]
    assert step["root_mm"] > 3 * error["root_mm"]  # the step into s_L is a frame of walking however well it is reached


def test_a_method_that_stops_short_is_off_by_the_distance_it_did_not_cover(walk: np.ndarray) -> None:
    held = np.concatenate([walk[:60], np.repeat(walk[59:60], 59, axis=0), walk[-1:]])  # stands still, then s_L is laid in place
    error = goal_error(*own_state_at_goal(held, "zero-velocity")[:1], walk[-1], "held")
    covered_mm = np.linalg.norm(walk[-1, 0, :2] - walk[59, 0, :2]) * 1000
    assert error["root_mm"] == pytest.approx(covered_mm, rel=1e-6) and covered_mm > 1000


def test_an_interpolation_reaches_s_l_by_construction_and_says_so(walk: np.ndarray) -> None:
    own, how = own_state_at_goal(walk, "linear")
    record = goal_error(own, walk[-1], how)
    assert own is None and record["by_construction"] and record["root_mm"] is None and "by construction" in record["how"]


def test_generated_clips_record_it_a_goal_blind_rival_misses_and_cosmo_reaches(bandai_dataset_path: Path, models_dir: Path) -> None:
    start, end = "dataset-2_walk_normal_004:30", "dataset-2_walk_active_004:60"
    errors = {m: generate(GenerateConfig(start=start, end=end, data=bandai_dataset_path, models=models_dir, method=m, seed=0)).meta["goal_error"]
              for m in ("cosmo", "baseline1", "linear")}
    assert errors["linear"]["by_construction"]
    assert errors["cosmo"]["root_mm"] < 100.0 < errors["baseline1"]["root_mm"]  # Baseline1 does not see s_L

