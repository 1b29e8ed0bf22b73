"""imitation.judge: the shipped tracker's verdict on real and on broken motion."""

from __future__ import annotations

from pathlib import Path

import pytest

from cosmo.data.clip import Clip
from imitation.judge import TrackerJudge
from imitation.library import ClipFilter, gather_clips

TRACKER = Path(__file__).resolve().parents[2] / "models" / "tracker"


@pytest.fixture(scope="module")
def walk(bandai_dataset_path: Path) -> Clip:
    (clip,) = [c for n, c in gather_clips([bandai_dataset_path], ClipFilter(content=("walk",), split="ref")) if n == "dataset-2_walk_normal_004"]
    return Clip(clip.positions, clip.fps, "mocap", {})  # canonical positions only: the judge retargets


@pytest.fixture(scope="module")
def judge() -> TrackerJudge:
    return TrackerJudge(TRACKER, candidates=4)


@pytest.mark.slow
def test_a_held_out_walk_passes_to_the_frame_asked(judge: TrackerJudge, walk: Clip) -> None:
    v = judge.verdict(walk, until_frame=90)
    assert v.passed and v.frames_tracked == 90 and v.until_frame == 90 and v.termination == ""
    assert 0.5 < v.mean_reward <= 1.0
    assert judge.verdict(walk, until_frame=10**6).until_frame == walk.n_frames - 1  # clamped to the clip


def test_a_walk_that_teleports_sideways_fails_where_it_jumps(judge: TrackerJudge, walk: Clip) -> None:
    broken = walk.positions.copy()
    broken[40:, :, 0] += 1.0  # the whole body 1 m sideways from frame 40 on: no body can follow
    v = judge.verdict(Clip(broken, walk.fps, "mocap", {}), until_frame=90)
    assert not v.passed and v.termination == "distance"
    assert 39 <= v.frames_tracked <= 41
    assert v.as_dict()["passed"] is False


@pytest.mark.slow
def test_perturbed_rollouts_fail_a_walk_the_exact_rollout_passes_only_when_they_fall(walk: Clip) -> None:
    exact = TrackerJudge(TRACKER).verdict(walk, until_frame=90)
    gentle = TrackerJudge(TRACKER, perturbed=2, start_noise_radps=0.02).verdict(walk, until_frame=90)
    assert exact.passed and gentle.passed and gentle.perturbed_frames == (90, 90)
    assert gentle.mean_reward == exact.mean_reward  # the exact rollout's, as before
    rough = TrackerJudge(TRACKER, perturbed=2, start_noise_radps=8.0).verdict(walk, until_frame=90)  # 8 rad/s per hinge: it falls
    assert not rough.passed and rough.frames_tracked == rough.perturbed_frames[0] < 90
    assert rough.termination.endswith("(perturbed start, seed 1)") and len(rough.perturbed_frames) == 1  # it stops at the first fall


def test_bad_candidates_and_a_missing_tracker_are_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="candidates"):
        TrackerJudge(TRACKER, candidates=0)
    with pytest.raises(ValueError, match="perturbed rollouts must be >= 0"):
        TrackerJudge(TRACKER, perturbed=-1)
    with pytest.raises(ValueError, match="start noise > 0"):
        TrackerJudge(TRACKER, perturbed=1, start_noise_radps=0.0)
    with pytest.raises(ValueError, match=str(tmp_path / "nowhere")):
        TrackerJudge(tmp_path / "nowhere")
