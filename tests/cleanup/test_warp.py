"""The transition warp: a transition that misses its goal's heading is turned into it, rigidly."""

from __future__ import annotations

import numpy as np
import pytest

from cosmo.cleanup.bones import bone_lengths
from cosmo.cleanup.warp import smootherstep, transition_spans, turn_and_shift, warp_transition, warp_transitions
from cosmo.data.dataset import load_dataset
from cosmo.models.features import heading_angle, root_xy, wrap_angle


@pytest.fixture(scope="module")
def walk(small_dataset_path) -> np.ndarray:
    ds = load_dataset(small_dataset_path)
    i = next(i for i in range(ds.n_clips) if ds.names[i].startswith("dataset-2_walk_normal"))
    return ds.clip_positions(i).astype(np.float64)[:150]


def turned_after(walk: np.ndarray, frame: int, yaw: float, shift=(0.3, -0.2)) -> np.ndarray:
    """The walk with every frame from `frame` on turned about frame `frame`'s pelvis and shifted:
    the piece after a transition that the transition (frames before) does not lead into."""
    out = walk.copy()
    pivot = np.array([*root_xy(walk[frame]), 0.0])
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    out[frame:] = (walk[frame:] - pivot) @ R.T + pivot + np.array([*shift, 0.0])
    return out


def test_smootherstep_is_flat_at_both_ends() -> None:
    u = np.linspace(0, 1, 101)
    s = smootherstep(u)
    assert s[0] == 0 and s[-1] == 1 and np.all(np.diff(s) >= 0)
    assert abs(s[1] - s[0]) < 1e-4 and abs(s[-1] - s[-2]) < 1e-4


def test_warp_turns_a_transition_into_the_next_piece(walk) -> None:
    first, end = 40, 70  # frames 40..69 the transition, 70 on the next piece, turned by 80 degrees
    composed = turned_after(walk, end, np.radians(80.0))
    yaw = np.unwrap(heading_angle(composed))
    assert np.abs(np.diff(yaw)).max() * 30 > 20  # the pop: over 20 rad/s at the seam
    warped = warp_transition(composed, first, end)
    np.testing.assert_array_equal(warped[:first], composed[:first])  # the pieces either side untouched
    np.testing.assert_array_equal(warped[end:], composed[end:])
    wyaw = np.unwrap(heading_angle(warped))
    assert np.abs(np.diff(wyaw)).max() * 30 < 6.0  # spread over the transition: an ordinary turn
    # the transition's last frame now leads into the next piece: heading and root within a frame's motion
    assert abs(wrap_angle(heading_angle(warped[end]) - heading_angle(warped[end - 1]))) < np.radians(8.0)
    assert np.linalg.norm(root_xy(warped[end]) - root_xy(warped[end - 1])) < 0.08
    # turned and shifted rigidly: bones keep their lengths, heights are unchanged
    np.testing.assert_allclose(bone_lengths(warped), bone_lengths(composed), atol=1e-9)
    np.testing.assert_allclose(warped[..., 2], composed[..., 2], atol=1e-12)


def test_warp_leaves_a_transition_that_meets_its_goal_nearly_alone(walk) -> None:
    warped = warp_transition(walk, 40, 70)  # real motion: the transition already leads on
    assert np.abs(warped - walk).max() < 0.03


def test_turn_and_shift_round_trip(walk) -> None:
    yaw = np.linspace(-1.0, 2.0, len(walk))
    shift = np.stack([np.linspace(0, 1, len(walk)), np.linspace(0, -0.5, len(walk))], axis=-1)
    there = turn_and_shift(walk, yaw, shift)
    back = turn_and_shift(there, -yaw, -shift)
    np.testing.assert_allclose(back, walk, atol=1e-9)


def test_transition_spans_follow_the_layout() -> None:
    seams = [1, 31, 151, 181, 301, 330, 450, 479]  # s_0 | T_1 | R_1 | T_2 | R_2 | T_3 | R_3 | T_4 | s_L
    assert transition_spans(seams, 480) == [(1, 31), (151, 181), (301, 330), (450, 479)]
    assert transition_spans([], 100) == []
    x = np.random.default_rng(0).normal(size=(480, 21, 3))
    np.testing.assert_array_equal(warp_transitions(x, [])[:], x)
