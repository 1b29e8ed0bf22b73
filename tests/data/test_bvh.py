import numpy as np
import pytest

from cosmo.data.bvh import parse_bvh, read_bvh
from cosmo.data.errors import BVHParseError, MotionDataError
from cosmo.data.fk import forward_kinematics

from .bvh_samples import chain_bvh


def world(motion):
    pos, _ = forward_kinematics(motion.parents, motion.local_quat_wxyz, motion.local_pos)
    return pos


def test_rotation_order_is_honoured_per_joint():
    # Arm rotated 90 about Z then 90 about X (intrinsic Z X Y): the child (0,10,0) offset
    # goes through Rz(90) Rx(90) -> Rz maps (0,0,10) ... check against the explicit product.
    text = chain_bvh("0 0 0 0 0 0 90 90 0", 1)
    m = parse_bvh(text)
    assert m.joint_names == ("Hips", "Arm")
    assert 1 in m.end_sites and np.allclose(m.end_sites[1], [0, 5, 0])
    # Hips at origin, Arm at (0,10,0) (root rotation zero); Arm's own rotation moves nothing yet
    np.testing.assert_allclose(world(m)[0], [[0, 0, 0], [0, 10, 0]], atol=1e-9)
    # rotate the root instead: Rz(90) Rx(90) applied to (0,10,0)
    m2 = parse_bvh(chain_bvh("0 0 0 90 90 0 0 0 0", 1))
    # Rx(90): (0,10,0) -> (0,0,10); Rz(90): (0,0,10) -> (0,0,10)
    np.testing.assert_allclose(world(m2)[0, 1], [0, 0, 10], atol=1e-9)
    m3 = parse_bvh(chain_bvh("0 0 0 90 90 0 0 0 0", 1, root_order="Xrotation Zrotation Yrotation"))
    # now R = Rx(90) Rz(90): Rz: (0,10,0) -> (-10,0,0); Rx leaves x: (-10,0,0)
    np.testing.assert_allclose(world(m3)[0, 1], [-10, 0, 0], atol=1e-9)


def test_position_channels_on_a_child_joint_replace_its_offset():
    text = chain_bvh("1 2 3 0 0 0 7 8 9 0 0 0", 1, arm_channels="6 Xposition Yposition Zposition Zrotation Xrotation Yrotation")
    m = parse_bvh(text)
    np.testing.assert_allclose(m.local_pos[0, 1], [7, 8, 9])
    np.testing.assert_allclose(world(m)[0], [[1, 2, 3], [8, 10, 12]])


def test_rotation_before_position_channels_and_partial_rotations():
    text = chain_bvh(
        "0 0 0 0 0 0 90 5 6 7", 1, arm_channels="4 Zrotation Xposition Yposition Zposition"
    )
    m = parse_bvh(text)
    np.testing.assert_allclose(m.local_pos[0, 1], [5, 6, 7])
    np.testing.assert_allclose(np.abs(m.local_quat_wxyz[0, 1]), [np.sqrt(0.5), 0, 0, np.sqrt(0.5)], atol=1e-9)


def test_crlf_and_tabs(tmp_path):
    text = chain_bvh("0 0 0 0 0 0 0 0 0\n1 0 0 0 0 0 0 0 0", 2).replace("\n", "\r\n").replace("  ", "\t")
    f = tmp_path / "crlf.bvh"
    f.write_bytes(text.encode())
    m = read_bvh(f)
    assert m.n_frames == 2
    np.testing.assert_allclose(m.local_pos[1, 0], [1, 0, 0])
    assert m.fps == pytest.approx(30.0, rel=1e-5)


@pytest.mark.parametrize(
    "text, match",
    [
        (chain_bvh("0 0 0 0 0 0 0 0 0", 2), r"Frames: 2 but the motion block has 1 data lines"),
        (chain_bvh("0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0", 2), r"Frames: 2 but the motion block has 3"),
        (chain_bvh("0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0", 2), r"needs 9 values .* data line 2 has 8"),
        # damage that cancels out in total: a value moved from line 1 to line 2
        (chain_bvh("0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0 0", 2), r"needs 9 values .* data line 1 has 8"),
        (chain_bvh("0 0 0 0 0 0 0 0 zero", 1), r"non-numeric"),
        (chain_bvh("0 0 0 0 0 0 0 nan 0", 1), r"NaN/inf values \(first in frame 0\)"),
        (chain_bvh("0 0 0 0 0 0 0 0 0", 1, arm_channels="3 Zrotation Xrotation Wrotation"), r"valid channel names"),
        (chain_bvh("0 0 0 0 0 0 0 0 0", 1, arm_channels="4 Zrotation Xrotation Yrotation"), r"declares 4 channels"),
        (chain_bvh("0 0 0 0 0 0 0 0 0", 1).replace("MOTION", ""), r"no MOTION section"),
        (chain_bvh("0 0 0 0 0 0 0 0 0", 1).replace("  }\n}", "  }\n"), r"unclosed"),
        (chain_bvh("0 0 0 0 0 0 0 0 0", 1).replace("Frame Time: 0.0333333", "Frame Time: 0"), r"Frame Time must be positive"),
        (chain_bvh("0 0 0 0 0 0 0 0 0", 1).replace("OFFSET 0 10 0", "OFFSET 0 10"), r"OFFSET|unexpected token"),
        ("NOT A BVH", r"no MOTION|HIERARCHY"),
    ],
)
def test_malformed_bvh_errors_name_the_problem(text, match):
    with pytest.raises(BVHParseError, match=match):
        parse_bvh(text, "bad.bvh")


def test_errors_share_the_data_hierarchy():
    assert issubclass(BVHParseError, MotionDataError)


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.bvh"):
        read_bvh(tmp_path / "nope.bvh")


def test_real_bandai_file_has_six_channels_per_joint(bandai_dir):
    m = read_bvh(bandai_dir / "dataset-2_walk_normal_001.bvh")
    assert len(m.joint_names) == 22 and m.joint_names[0] == "joint_Root"
    # Bandai joints carry position channels equal to their offsets (checked on one joint)
    spine = m.joint_names.index("Spine")
    np.testing.assert_allclose(m.local_pos[:, spine], np.broadcast_to([15.7357, 0, 0], (m.n_frames, 3)), atol=1e-3)
