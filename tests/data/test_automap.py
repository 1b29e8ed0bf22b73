"""Rigs without a built-in map, built from a real walk by renaming, re-rooting and padding its
skeleton the way other conventions do, are mapped from their names and topology."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from cosmo.data.__main__ import main
from cosmo.data.automap import side, tokens
from cosmo.data.bvh_export import Z_UP_TO_Y_UP, bvh_text
from cosmo.data.dataset import load_dataset
from cosmo.data.errors import SkeletonMappingError
from cosmo.data.loader import load_motion
from cosmo.data.skeletons import CANONICAL_JOINTS, CANONICAL_PARENTS, JOINT_INDEX, load_map

WALK = "dataset-2_walk_normal_003"

#: canonical joint -> the name each convention gives it
CONVENTIONS = {
    "unreal": {"pelvis": "pelvis", "spine": "spine_01", "chest": "spine_03", "neck": "neck_01", "head": "head",
               "l_clavicle": "clavicle_l", "l_shoulder": "upperarm_l", "l_elbow": "lowerarm_l", "l_wrist": "hand_l",
               "r_clavicle": "clavicle_r", "r_shoulder": "upperarm_r", "r_elbow": "lowerarm_r", "r_wrist": "hand_r",
               "l_hip": "thigh_l", "l_knee": "calf_l", "l_ankle": "foot_l", "l_toe": "ball_l",
               "r_hip": "thigh_r", "r_knee": "calf_r", "r_ankle": "foot_r", "r_toe": "ball_r"},
    "character_creator": {"pelvis": "CC_Base_Hip", "spine": "CC_Base_Waist", "chest": "CC_Base_Spine02", "neck": "CC_Base_NeckTwist01",
               "head": "CC_Base_Head", "l_clavicle": "CC_Base_L_Clavicle", "l_shoulder": "CC_Base_L_Upperarm",
               "l_elbow": "CC_Base_L_Forearm", "l_wrist": "CC_Base_L_Hand", "r_clavicle": "CC_Base_R_Clavicle",
               "r_shoulder": "CC_Base_R_Upperarm", "r_elbow": "CC_Base_R_Forearm", "r_wrist": "CC_Base_R_Hand",
               "l_hip": "CC_Base_L_Thigh", "l_knee": "CC_Base_L_Calf", "l_ankle": "CC_Base_L_Foot", "l_toe": "CC_Base_L_ToeBase",
               "r_hip": "CC_Base_R_Thigh", "r_knee": "CC_Base_R_Calf", "r_ankle": "CC_Base_R_Foot", "r_toe": "CC_Base_R_ToeBase"},
    "smpl": {"pelvis": "pelvis", "spine": "spine1", "chest": "spine3", "neck": "neck", "head": "head",
             "l_clavicle": "left_collar", "l_shoulder": "left_shoulder", "l_elbow": "left_elbow", "l_wrist": "left_wrist",
             "r_clavicle": "right_collar", "r_shoulder": "right_shoulder", "r_elbow": "right_elbow", "r_wrist": "right_wrist",
             "l_hip": "left_hip", "l_knee": "left_knee", "l_ankle": "left_ankle", "l_toe": "left_foot",
             "r_hip": "right_hip", "r_knee": "right_knee", "r_ankle": "right_ankle", "r_toe": "right_foot"},
    "xsens": {"pelvis": "Pelvis", "spine": "L5", "chest": "T8", "neck": "Neck", "head": "Head",
              "l_clavicle": "LeftShoulder", "l_shoulder": "LeftUpperArm", "l_elbow": "LeftForeArm", "l_wrist": "LeftHand",
              "r_clavicle": "RightShoulder", "r_shoulder": "RightUpperArm", "r_elbow": "RightForeArm", "r_wrist": "RightHand",
              "l_hip": "LeftUpperLeg", "l_knee": "LeftLowerLeg", "l_ankle": "LeftFoot", "l_toe": "LeftToe",
              "r_hip": "RightUpperLeg", "r_knee": "RightLowerLeg", "r_ankle": "RightFoot", "r_toe": "RightToe"},
    "rokoko": {"pelvis": "Hips", "spine": "Spine1", "chest": "Spine4", "neck": "Neck", "head": "Head",
               "l_clavicle": "LeftShoulder", "l_shoulder": "LeftArm", "l_elbow": "LeftForeArm", "l_wrist": "LeftHand",
               "r_clavicle": "RightShoulder", "r_shoulder": "RightArm", "r_elbow": "RightForeArm", "r_wrist": "RightHand",
               "l_hip": "LeftThigh", "l_knee": "LeftShin", "l_ankle": "LeftFoot", "l_toe": "LeftToe",
               "r_hip": "RightThigh", "r_knee": "RightShin", "r_ankle": "RightFoot", "r_toe": "RightToe"},
}


@pytest.fixture(scope="module")
def walk(small_dataset_path) -> np.ndarray:
    ds = load_dataset(small_dataset_path)
    return ds.clip_positions(ds.clip_index(WALK)).astype(np.float64)  # whole: the loader grounds by its percentile


def padded_rig(positions: np.ndarray, names: dict[str, str], extra_root: str | None, riders: bool) -> tuple[np.ndarray, list[str], np.ndarray]:
    """The canonical skeleton renamed, with an extra root above the pelvis, twist bones inside the
    arms' and legs' parents' children, fingers, face bones and a head end (riders)."""
    pos = [positions[:, j] for j in range(21)]
    out_names = [names[c] for c in CANONICAL_JOINTS]
    parents = list(CANONICAL_PARENTS)
    if extra_root:  # a root bone that carries the pelvis (as game rigs' root-motion bones do)
        pos = [pos[0] - np.array([0.0, 0.0, 0.5])] + pos
        out_names = [extra_root] + out_names
        parents = [-1] + [p + 1 if p >= 0 else 0 for p in parents]
    if riders:
        off = 1 if extra_root else 0
        def add(name: str, parent_canon: str, towards: str | None, frac: float, lift=(0.0, 0.0, 0.0)) -> None:
            p = JOINT_INDEX[parent_canon] + off
            base = pos[p]
            target = pos[JOINT_INDEX[towards] + off] if towards else base + np.array(lift)
            pos.append(base + frac * (target - base) + (np.array(lift) if towards else 0.0))
            out_names.append(name)
            parents.append(p)
        for s, S in (("l", "Left"), ("r", "Right")):
            add(f"{S}UpperArmTwist01", f"{s}_shoulder", f"{s}_elbow", 0.5)
            add(f"{S}ForeArmRoll", f"{s}_elbow", f"{s}_wrist", 0.5)
            add(f"{S}ThighTwist", f"{s}_hip", f"{s}_knee", 0.4)
            for k, finger in enumerate(("Thumb1", "Index1", "Middle1", "Ring1", "Pinky1")):
                add(f"{S}Hand{finger}", f"{s}_wrist", None, 1.0, (0.05, 0.01 * (k - 2), -0.02 - 0.005 * k))
        add("Jaw", "head", None, 1.0, (0.05, 0.0, -0.05))
        add("LeftEye", "head", None, 1.0, (0.08, 0.03, 0.03))
        add("HeadTop_End", "head", None, 1.0, (0.0, 0.0, 0.12))
    order = _topological(parents)
    remap = {old: new for new, old in enumerate(order)}
    return (np.stack([pos[o] for o in order], axis=1), [out_names[o] for o in order],
            np.array([remap[parents[o]] if parents[o] >= 0 else -1 for o in order]))


def _topological(parents: list[int]) -> list[int]:
    kids: dict[int, list[int]] = {}
    for j, p in enumerate(parents):
        kids.setdefault(p, []).append(j)
    out, stack = [], list(reversed(kids[-1]))
    while stack:
        j = stack.pop()
        out.append(j)
        stack.extend(reversed(kids.get(j, [])))
    return out


def write(path: Path, positions: np.ndarray, names: list[str], parents: np.ndarray, up: str = "y", unit_m: float = 0.01) -> Path:
    """A BVH whose file axes are Y up (or Z up) and whose unit is `unit_m` metres."""
    p = positions * (0.01 / unit_m)
    if up == "z":  # bvh_text turns Z-up into Y-up; undo it so the file keeps Z up
        p = p @ Z_UP_TO_Y_UP
    path.write_text(bvh_text(p, 30.0, parents, tuple(names)))
    return path


def test_name_pieces_and_sides() -> None:
    assert tokens("mixamorig:LeftUpLeg") == ["left", "up", "leg"]
    assert tokens("CC_Base_L_Thigh") == ["l", "thigh"]
    assert tokens("spine_01") == ["spine", "01"]
    assert [side(n) for n in ("thigh_l", "CC_Base_R_Calf", "LeftHand", "right_wrist", "Bip01 L Foot", "Head")] == ["l", "r", "l", "r", "l", None]


@pytest.mark.slow
@pytest.mark.parametrize("convention", sorted(CONVENTIONS))
def test_conventions_map_onto_the_canonical_joints(convention: str, walk: np.ndarray, tmp_path: Path) -> None:
    pos, names, parents = padded_rig(walk, CONVENTIONS[convention], "root" if convention in ("unreal", "smpl") else None, riders=True)
    up, unit = ("z", 1.0) if convention == "smpl" else ("y", 0.01)  # SMPL files: metres, Z up
    path = write(tmp_path / f"{convention}.bvh", pos, names, parents, up=up, unit_m=unit)
    motion = load_motion(path)
    assert motion.info["skeleton_map"] == "inferred" and motion.info["up_axis"] == up
    assert motion.info["unit_m"] == pytest.approx(unit)
    assert motion.info["inferred_map"]["joints"] == CONVENTIONS[convention]
    assert np.abs(motion.positions - walk).max() < 1e-3


@pytest.mark.slow
def test_a_rig_with_fewer_spine_joints_and_no_clavicles_gets_midpoints(walk: np.ndarray, tmp_path: Path) -> None:
    keep = [c for c in CANONICAL_JOINTS if c not in ("spine", "l_clavicle", "r_clavicle")]
    index = {c: i for i, c in enumerate(keep)}
    parent_of = {"chest": "pelvis", "l_shoulder": "chest", "r_shoulder": "chest"}
    parents = np.array([-1 if c == "pelvis" else index[parent_of.get(c, CANONICAL_JOINTS[CANONICAL_PARENTS[JOINT_INDEX[c]]])] for c in keep])
    names = {c: n for c, n in CONVENTIONS["rokoko"].items()}
    path = write(tmp_path / "short.bvh", walk[:, [JOINT_INDEX[c] for c in keep]], [names[c] for c in keep], parents)
    motion = load_motion(path)
    m = motion.info["inferred_map"]["joints"]
    assert m["spine"] == ["Hips", "Spine4"] and m["l_clavicle"] == ["Spine4", "LeftArm"]
    got = motion.positions
    np.testing.assert_allclose(got[:, JOINT_INDEX["spine"]], 0.5 * (walk[:, 0] + walk[:, JOINT_INDEX["chest"]]), atol=5e-3)  # the pelvis fit is rigid
    others = [JOINT_INDEX[c] for c in keep]
    assert np.abs(got[:, others] - walk[:, others]).max() < 1e-2  # this rig's BVH fits its bent spine rigidly


@pytest.mark.slow
def test_map_command_prints_and_writes_an_editable_map(walk: np.ndarray, tmp_path: Path, capsys) -> None:
    pos, names, parents = padded_rig(walk, CONVENTIONS["unreal"], "root", riders=True)
    path = write(tmp_path / "unreal.bvh", pos, names, parents)
    assert main(["map", str(path), "--out", str(tmp_path / "map.json")]) == 0
    text = capsys.readouterr().out
    assert re.search(r"^\s*l_knee\s+<-\s+calf_l\b", text, re.M) and "inferred" in text
    edited = load_map(tmp_path / "map.json")
    assert edited.joints["l_toe"] == "ball_l" and edited.up == "y"
    np.testing.assert_allclose(load_motion(path, edited).positions, load_motion(path).positions)


@pytest.mark.slow
def test_an_unmappable_skeleton_gets_one_short_error_per_skeleton(walk: np.ndarray, tmp_path: Path, capsys) -> None:
    from cosmo.data.build import BuildOptions, build_dataset

    names = {c: f"bone{i}" for i, c in enumerate(CANONICAL_JOINTS)}  # no name says what it is
    for k in range(3):
        write(tmp_path / f"anon_{k}.bvh", walk, [names[c] for c in CANONICAL_JOINTS], CANONICAL_PARENTS)
    with pytest.raises(SkeletonMappingError, match=r"could not find l_wrist .*; r_wrist") as err:
        load_motion(tmp_path / "anon_0.bvh")
    assert len(str(err.value)) < 800 and "python -m cosmo.data map" in str(err.value)
    write(tmp_path / "good.bvh", walk, list(CANONICAL_JOINTS), CANONICAL_PARENTS)
    build_dataset([tmp_path], BuildOptions(progress=False, workers=1))
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("FAILED")]
    assert len(lines) == 3 and sum("could not find" in line for line in lines) == 1
    assert all("the same as anon_0.bvh" in line for line in lines[1:])
