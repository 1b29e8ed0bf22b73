
import numpy as np
import pytest

from cosmo.data.asf_amc import parse_amc, parse_asf, read_asf_amc, to_source_motion
from cosmo.data.bvh import read_bvh
from cosmo.data.convert import canonicalize
from cosmo.data.errors import AsfAmcParseError
from cosmo.data.fk import forward_kinematics
from cosmo.data.skeletons import BUILTIN_MAPS, JOINT_INDEX, detect_map

ASF = """# tiny
:version 1.10
:name tiny
:units
  mass 1.0
  length {length}
  angle {angle}
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name upper
     direction 0 -1 0
     length 2
     axis 0 0 {axis_z} XYZ
    dof rx
  end
  begin
     id 2
     name lower
     direction 0 -1 0
     length 3
     axis 0 0 0 XYZ
  end
:hierarchy
  begin
    root upper
    upper lower
  end
"""


def tiny(length="1.0", angle="deg", axis_z="0"):
    return parse_asf(ASF.format(length=length, angle=angle, axis_z=axis_z), "tiny.asf")


def positions(skel, amc_text):
    m = to_source_motion(skel, parse_amc(amc_text, skel, "tiny.amc"), 1 / 120, "tiny.amc")
    pos, _ = forward_kinematics(m.parents, m.local_quat_wxyz, m.local_pos)
    return m, pos


def test_units_and_a_bone_rotation_by_hand():
    skel = tiny(length="0.45")
    assert skel.length_unit_m == pytest.approx(0.056444, rel=1e-4)
    m, pos = positions(skel, ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 1 2 3 0 0 0\nupper 90\n")
    assert m.joint_names == ("root", "upper", "lower")
    # upper starts at the root; lower starts at upper's end; rx=90 swings (0,-2,0) to (0,0,-2)
    np.testing.assert_allclose(pos[0], [[1, 2, 3], [1, 2, 3], [1, 2, 1]], atol=1e-9)
    np.testing.assert_allclose(m.end_sites[2], [0, -3, 0])


def test_radians_and_bone_axis_conjugation():
    skel = tiny(angle="rad", axis_z="1.5707963")  # :units angle applies to the axis too
    # the bone's local x axis is world y when axis z = 90: rx now turns about world y,
    # which leaves a bone along -y unchanged
    _, pos = positions(skel, "1\nroot 0 0 0 0 0 0\nupper 1.5707963\n")
    np.testing.assert_allclose(pos[0, 2], [0, -2, 0], atol=1e-6)


@pytest.mark.parametrize(
    "amc, match",
    [
        ("1\nroot 0 0 0 0 0 0\nupper 1 2\n", "expected 7 per frame"),
        ("1\nroot 0 0 0 0 0 0\nupper x\n", "non-numeric"),
        ("1\nroot 0 0 0 0 0 0\nupper 1\n3\nroot 0 0 0 0 0 0\nupper 1\n", "jump from 1 to 3"),
        ("1\nroot 0 0 0 0 0 0\nupper 1\n2\nroot 0 0 0 0 0 0\n", "lists 1 bones"),
        ("1\nroot 0 0 0 0 0 0\nelbow 1\n", "bones the ASF lacks"),
        ("1\nroot 0 0 0 0 0 nan\nupper 1\n", "NaN"),
        (":DEGREES\n", "no frames"),
    ],
)
def test_bad_amc(amc, match):
    with pytest.raises(AsfAmcParseError, match=match):
        parse_amc(amc, tiny(), "bad.amc")


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda s: s.replace(":hierarchy", ":nohier"), "lacks the :hierarchy"),
        (lambda s: s.replace("length 1.0", "length -1"), "must be positive"),
        (lambda s: s.replace("angle deg", "angle grad"), "'deg' or 'rad'"),
        (lambda s: s.replace("dof rx", "dof rx l"), "unsupported dof"),
        (lambda s: s.replace("upper lower\n", "upper knee\n"), "unknown bone 'knee'"),
        (lambda s: s[: s.rindex("  end")], r"bad.asf: :hierarchy must be one 'begin' ... 'end' block \(is the file cut\?\)"),
    ],
)
def test_bad_asf(edit, match):
    with pytest.raises(AsfAmcParseError, match=match):
        parse_asf(edit(ASF.format(length="1.0", angle="deg", axis_z="0")), "bad.asf")


def test_missing_asf(tmp_path):
    (tmp_path / "07_01.amc").write_text("1\nroot 0 0 0 0 0 0\n")
    with pytest.raises(FileNotFoundError, match="no ASF skeleton found"):
        read_asf_amc(tmp_path / "07_01.amc")


@pytest.mark.slow
def test_cmu_bvh_and_asf_amc_of_the_same_trial_agree(cmu_dir):
    """01_01.bvh and 01.asf + 01_01.amc are the same trial. The CMU BVH conversion
    prepends a rest frame (dropped by the loader) and omits the ASF thorax bone
    (its Neck and clavicles sit at Spine1 with OFFSET 0), which shifts the whole upper
    body by the thorax vector. Pelvis, spine, chest and legs must agree to a few mm
    directly; the upper body once aligned at the clavicles."""
    bvh = read_bvh(cmu_dir / "01_01.bvh")
    amc = read_asf_amc(cmu_dir / "asf_amc" / "01_01.amc")
    a = canonicalize(bvh, detect_map(bvh.joint_names)).positions
    b = canonicalize(amc, BUILTIN_MAPS["cmu_asf"]).positions
    assert a.shape == b.shape
    lower = [JOINT_INDEX[n] for n in ("pelvis", "spine", "chest", "l_hip", "l_knee", "l_ankle", "l_toe",
                                      "r_hip", "r_knee", "r_ankle", "r_toe")]
    upper = [JOINT_INDEX[n] for n in ("l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow", "r_wrist")]
    clav = [JOINT_INDEX["l_clavicle"], JOINT_INDEX["r_clavicle"]]
    err_lower = np.linalg.norm(a[:, lower] - b[:, lower], axis=-1).mean()
    shift = (a[:, clav] - b[:, clav]).mean(axis=1, keepdims=True)
    err_upper = np.linalg.norm(a[:, upper] - (b[:, upper] + shift), axis=-1).mean()
    assert err_lower < 0.003, err_lower
    assert err_upper < 0.003, err_upper
    # the shift is the thorax bone: 2.06488 ASF units
    np.testing.assert_allclose(np.linalg.norm(shift, axis=-1), 2.06488 * 0.0254 / 0.45, atol=1e-3)
