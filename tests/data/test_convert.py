import dataclasses

import numpy as np
import pytest

from cosmo.data.bvh import parse_bvh, read_bvh
from cosmo.data.convert import canonicalize, infer_unit, leading_rest_frames, resample, y_up_to_z_up
from cosmo.data.fk import forward_kinematics
from cosmo.data.rotations import angle_between
from cosmo.data.skeletons import BUILTIN_MAPS, FOOT_JOINTS, JOINT_INDEX, detect_map

from .bvh_samples import chain_bvh


@pytest.mark.slow
def test_resample_120_to_30_is_every_fourth_frame(cmu_dir):
    m = read_bvh(cmu_dir / "02_01.bvh")
    q, p = resample(m, 30.0)
    np.testing.assert_allclose(q, m.local_quat_wxyz[::4][: len(q)], atol=1e-9)
    np.testing.assert_allclose(p, m.local_pos[::4][: len(p)], atol=1e-9)


def test_resample_slerps_rotations_not_positions():
    # root spins 0 -> 90 deg about Z over one 20 fps frame; at 30 fps (t=1/30 s, alpha=2/3)
    m = parse_bvh(chain_bvh("0 0 0 0 0 0 0 0 0\n0 0 0 90 0 0 0 0 0\n0 0 0 90 0 0 0 0 0", 3, dt=0.05))
    q, _ = resample(m, 30.0)
    assert q.shape[0] == 4  # 0.1 s at 30 fps
    np.testing.assert_allclose(np.degrees(angle_between(q[1, 0], q[0, 0])), 60.0, atol=1e-6)
    pos, _ = forward_kinematics(m.parents, q, np.broadcast_to(m.local_pos[0], q.shape[:2] + (3,)))
    # slerp keeps the arm's length (a position lerp would shorten it)
    np.testing.assert_allclose(np.linalg.norm(pos[:, 1] - pos[:, 0], axis=-1), 10.0, atol=1e-9)


def test_y_up_to_z_up_is_a_proper_rotation():
    p = np.eye(3)
    out = y_up_to_z_up(p)
    np.testing.assert_allclose(out[1], [0, 0, 1])  # y -> z
    assert np.isclose(np.linalg.det(out), 1.0)


@pytest.mark.slow
def test_canonical_bandai_is_metric_z_up_and_grounded(bandai_dir):
    m = read_bvh(bandai_dir / "dataset-2_walk_normal_001.bvh")
    c = canonicalize(m, detect_map(m.joint_names))
    assert c.fps == 30.0 and c.info["unit_m"] == 0.01 and c.info["up_axis"] == "y"
    feet = [j for pair in FOOT_JOINTS.values() for j in pair]
    lowest = c.positions[:, feet, 2].min(axis=1)
    assert abs(np.percentile(lowest, 5)) < 1e-6
    assert lowest.min() > -0.02  # no foot sinks more than 2 cm
    head_above = c.positions[:, JOINT_INDEX["head"], 2] - lowest
    assert 1.2 < np.median(head_above) < 1.7  # head joint (skull base) of an adult


def test_unit_override_and_inference(bandai_dir):
    m = read_bvh(bandai_dir / "dataset-2_walk_normal_001.bvh")
    ref = canonicalize(m, detect_map(m.joint_names)).positions
    mapping = dataclasses.replace(BUILTIN_MAPS["bandai_namco"], unit_m=None)
    inferred = canonicalize(m, mapping)
    assert inferred.info["unit_source"] == "inferred from body height" and inferred.info["unit_m"] == 0.01
    np.testing.assert_allclose(inferred.positions, ref, atol=1e-9)
    # the same motion in millimetres infers mm
    mm = dataclasses.replace(m, local_pos=m.local_pos * 10)
    assert canonicalize(mm, mapping).info["unit_m"] == 0.001
    forced = canonicalize(m, detect_map(m.joint_names), unit_m=0.02)
    assert forced.info["unit_source"] == "override"
    np.testing.assert_allclose(forced.positions[..., :2], 2 * ref[..., :2], atol=1e-6)
    assert infer_unit(ref) == 1.0


@pytest.mark.slow
def test_rest_frame_of_cmu_conversion_is_dropped(cmu_dir):
    m = read_bvh(cmu_dir / "01_01.bvh")
    assert leading_rest_frames(m) == 1
    assert canonicalize(m, detect_map(m.joint_names)).info["dropped_rest_frames"] == 1
    assert leading_rest_frames(read_bvh(cmu_dir / "131_01.bvh")) == 0
