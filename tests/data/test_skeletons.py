import json

import pytest

from cosmo.data.bvh import read_bvh
from cosmo.data.errors import SkeletonMappingError
from cosmo.data.loader import load_motion
from cosmo.data.skeletons import BUILTIN_MAPS, CANONICAL_JOINTS, UNITS, detect_map, load_map, parse_unit

from .bvh_samples import skeleton_bvh


@pytest.mark.parametrize(
    "rel, expected",
    [
        ("bandai_namco_2/dataset-2_walk_normal_001.bvh", "bandai_namco"),
        ("cmu/02_01.bvh", "cmu_bvh"),
        ("cmu/131_01.bvh", "cmu_131"),
    ],
)
def test_detects_real_skeletons(mocap, rel, expected):
    assert detect_map(read_bvh(mocap / rel).joint_names).name == expected


def test_mixamo_namespace_and_lafan_names_are_detected():
    mixamo = ["mixamorig:" + n for n in BUILTIN_MAPS["mixamo"].joints.values()]
    assert detect_map(tuple(mixamo)).name == "mixamo"
    lafan = tuple(BUILTIN_MAPS["lafan1"].joints.values())
    assert detect_map(lafan).name == "lafan1"


def test_unmatched_joint_names_the_joint_and_the_joints_on_offer():
    names = list(BUILTIN_MAPS["bandai_namco"].joints.values())
    names[names.index("Toes_R")] = "ToeTip_R"
    with pytest.raises(SkeletonMappingError, match="rig.bvh") as err:
        detect_map(tuple(names), "rig.bvh")
    msg = str(err.value)
    assert "r_toe (wants 'Toes_R')" in msg and "ToeTip_R" in msg and "--map" in msg


def user_map(tmp_path, joints, fmt="json", **extra):
    body = {"name": "star", "joints": joints, **extra}
    if fmt == "json":
        f = tmp_path / "map.json"
        f.write_text(json.dumps(body))
    else:
        f = tmp_path / "map.toml"
        lines = ['name = "star"'] + [f"{k} = {json.dumps(v)}" for k, v in extra.items()] + ["[joints]"]
        lines += [f'{k} = "{v}"' for k, v in joints.items()]
        f.write_text("\n".join(lines))
    return f


@pytest.mark.parametrize("fmt", ["json", "toml"])
def test_user_map_drives_a_custom_rig(tmp_path, fmt):
    source = [f"J{i}" for i in range(22)]
    bvh = tmp_path / "rig.bvh"
    bvh.write_text(skeleton_bvh(source))
    joints = {c: f"J{i + 1}" for i, c in enumerate(CANONICAL_JOINTS)}
    m = load_map(user_map(tmp_path, joints, fmt, unit="cm", up="y"))
    assert m.unit_m == UNITS["cm"] and m.name == "star"
    motion = load_motion(bvh, m)
    assert motion.positions.shape == (3, 21, 3)
    assert motion.info["skeleton_map"] == "star" and motion.info["unit_source"] == "map star"


def test_user_map_errors(tmp_path):
    joints = {c: c for c in CANONICAL_JOINTS}
    with pytest.raises(SkeletonMappingError, match=r"unknown canonical joint\(s\) \['pelvic'\]"):
        load_map(user_map(tmp_path, {**joints, "pelvic": "x"}))
    partial = dict(joints)
    del partial["l_toe"]
    with pytest.raises(SkeletonMappingError, match=r"lacks canonical joint\(s\) \['l_toe'\]"):
        load_map(user_map(tmp_path, partial))
    with pytest.raises(SkeletonMappingError, match=r"unknown key\(s\) \['unti'\]"):
        load_map(user_map(tmp_path, joints, unti="cm"))
    with pytest.raises(SkeletonMappingError, match="unknown unit 'furlong'"):
        load_map(user_map(tmp_path, joints, unit="furlong"))
    with pytest.raises(SkeletonMappingError, match="'up' must be one of"):
        load_map(user_map(tmp_path, joints, up="x"))
    with pytest.raises(FileNotFoundError, match=r"skeleton map file not found: .*none\.json"):
        load_map(tmp_path / "none.json")
    # a map naming a source joint the file lacks: error names it and the joints on offer
    m = load_map(user_map(tmp_path, joints))
    with pytest.raises(SkeletonMappingError, match=r"pelvis \(wants 'pelvis'\).*on offer: \['A', 'B'\]"):
        m.source_indices(("A", "B"), "x.bvh")


def test_parse_unit():
    assert parse_unit("cm", "x") == 0.01
    assert parse_unit("0.5", "x") == 0.5
    assert parse_unit(None, "x") is None and parse_unit("auto", "x") is None
    with pytest.raises(SkeletonMappingError, match="x: unit must be positive"):
        parse_unit(-1.0, "x")
