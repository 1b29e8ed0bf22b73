"""The transitions' trunk interpolation (cosmo.cleanup.trunk), on real walking."""

from __future__ import annotations

import numpy as np
import pytest

from cosmo.cleanup.bones import bone_lengths
from cosmo.cleanup.trunk import ARMS, TRUNK, hip_heading, interpolate_trunk, interpolate_trunks, slerp_directions, trunk_directions
from cosmo.data.dataset import load_dataset
from cosmo.data.skeletons import JOINT_INDEX


@pytest.fixture(scope="module")
def walk(small_dataset_path) -> np.ndarray:
    ds = load_dataset(small_dataset_path)
    i = next(i for i in range(ds.n_clips) if ds.names[i].startswith("dataset-2_walk_normal"))
    return ds.clip_positions(i).astype(np.float64)[:150]


def drooped(walk: np.ndarray, first: int, end: int, degrees: float = 60.0) -> np.ndarray:
    """The walk with the neck and head of frames first..end-1 bent forward about the chest, most at
    mid-span (what the global network's transitions do)."""
    out = walk.copy()
    chest, neck, head = (JOINT_INDEX[n] for n in ("chest", "neck", "head"))
    yaw = hip_heading(walk)
    for t in range(first, end):
        a = np.radians(degrees) * np.sin(np.pi * (t - first + 0.5) / (end - first))
        fwd = np.array([np.cos(yaw[t]), np.sin(yaw[t]), 0.0])
        axis = np.cross([0.0, 0.0, 1.0], fwd)  # bending about it tips the top forward
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        R = np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K
        out[t, [neck, head]] = (walk[t, [neck, head]] - walk[t, chest]) @ R.T + walk[t, chest]
    return out


def tilt_deg(positions: np.ndarray, parent: str, child: str) -> np.ndarray:
    d = positions[:, JOINT_INDEX[child]] - positions[:, JOINT_INDEX[parent]]
    return np.degrees(np.arccos(d[:, 2] / np.linalg.norm(d, axis=-1)))


def test_slerp_directions_runs_along_the_great_circle() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    out = slerp_directions(a, b, np.array([0.0, 0.5, 1.0]))
    unit = lambda v: v / np.linalg.norm(v, axis=-1, keepdims=True)  # noqa: E731
    np.testing.assert_allclose(np.linalg.norm(out, axis=-1), 1.0, atol=1e-12)
    np.testing.assert_allclose(out[0], unit(a), atol=1e-12)
    np.testing.assert_allclose(out[2], unit(b), atol=1e-12)
    half = np.arccos(np.sum(unit(a) * out[1], axis=-1))
    np.testing.assert_allclose(half, np.arccos(np.sum(unit(a) * unit(b), axis=-1)) / 2, atol=1e-9)
    same = slerp_directions(a, a, np.array([0.3]))  # parallel ends: no division by zero
    np.testing.assert_allclose(same[0], unit(a), atol=1e-12)


def test_a_drooping_head_is_straightened_and_the_rest_kept(walk) -> None:
    first, end = 40, 70
    bent = drooped(walk, first, end)
    assert tilt_deg(bent[first:end], "neck", "head").max() > tilt_deg(walk[first:end], "neck", "head").max() + 40
    out = interpolate_trunk(bent, first, end)
    # the trunk leans as real walking does, within a few degrees of the recorded frames
    assert np.abs(tilt_deg(out[first:end], "neck", "head") - tilt_deg(walk[first:end], "neck", "head")).max() < 10.0
    # frames outside the span, the pelvis and the legs are untouched; every bone keeps its length
    np.testing.assert_array_equal(out[:first], bent[:first])
    np.testing.assert_array_equal(out[end:], bent[end:])
    legs = [JOINT_INDEX[n] for n in ("pelvis", "l_hip", "l_knee", "l_ankle", "l_toe", "r_hip", "r_knee", "r_ankle", "r_toe")]
    np.testing.assert_array_equal(out[:, legs], bent[:, legs])
    np.testing.assert_allclose(bone_lengths(out), bone_lengths(bent), atol=1e-9)
    # the arms move with the chest: their pose about it is the one given
    chest = JOINT_INDEX["chest"]
    np.testing.assert_allclose(out[:, ARMS] - out[:, chest, None], bent[:, ARMS] - bent[:, chest, None], atol=1e-9)


def test_the_span_meets_its_neighbours_directions(walk) -> None:
    first, end = 40, 70
    out = interpolate_trunk(drooped(walk, first, end, 45.0), first, end)
    dirs = trunk_directions(out)
    step_in = np.degrees(np.arccos(np.clip(np.sum(dirs[first] * dirs[first - 1], axis=-1), -1, 1)))
    step_out = np.degrees(np.arccos(np.clip(np.sum(dirs[end - 1] * dirs[end], axis=-1), -1, 1)))
    assert step_in.max() < 2.0 and step_out.max() < 2.0


def test_interpolate_trunks_follows_the_layout(walk) -> None:
    seams = [1, 31, 91, 121]  # s_0 | T_1 (1..30) | R_1 (31..90) | T_2 (91..120) | R_2 ...
    bent = drooped(drooped(walk, 1, 31), 91, 121)
    out = interpolate_trunks(bent, seams)
    np.testing.assert_array_equal(out[31:91], bent[31:91])  # the reference is not touched
    np.testing.assert_array_equal(out[0], bent[0])
    for lo, hi in ((1, 31), (91, 121)):
        assert tilt_deg(out[lo:hi], "neck", "head").max() < tilt_deg(bent[lo:hi], "neck", "head").max() - 20
    assert len(TRUNK) == 5
