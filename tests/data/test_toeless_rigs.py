"""Rigs whose feet have no toe joint (DAZ / Poser-style, like the "Daz-friendly" CMU conversion),
made from real files by renaming the joints and cutting the toe joints out of the BVH text, map by
themselves and get their toes from the foot (cosmo.data.toes).

"Without an End Site" is tested two ways a file can say it: a foot End Site of zero length (what
the Bandai files write for every end: a marker at the joint, no toe in it) and a foot with no End
Site block at all (a leaf joint, which the reader accepts)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from cosmo.data.__main__ import main
from cosmo.data.automap import infer_map
from cosmo.data.bvh import read_bvh
from cosmo.data.errors import SkeletonMappingError
from cosmo.data.loader import load_motion
from cosmo.data.skeletons import JOINT_INDEX, load_map
from cosmo.data.toes import ANKLE_HEIGHT_RATIO, foot_heights

WALK = "dataset-2_walk_normal_001.bvh"
#: Bandai Namco joint -> its DAZ / Poser name (joint_Root, above the hips, keeps its name)
DAZ = {"Hips": "hip", "Spine": "abdomen", "Chest": "chest", "Neck": "neck", "Head": "head",
       **{f"{b}_{S}": f"{s}{d}" for S, s in (("L", "l"), ("R", "r"))
          for b, d in (("Shoulder", "Collar"), ("UpperArm", "Shldr"), ("LowerArm", "ForeArm"), ("Hand", "Hand"),
                       ("UpperLeg", "Thigh"), ("LowerLeg", "Shin"), ("Foot", "Foot"))}}
TOES = [JOINT_INDEX["l_toe"], JOINT_INDEX["r_toe"]]
BODY = [j for j in range(21) if j not in TOES]


def without_toes(text: str, toes: tuple[str, ...], end_site: str, rename: dict[str, str]) -> str:
    """BVH text with the joints renamed and each joint in `toes` cut out with everything below it;
    the foot then ends in an End Site at the toe's OFFSET (end_site="toe"), in a zero-length End
    Site ("zero") or in nothing ("none"), and the toe's channels leave every frame."""
    head, motion = re.split(r"(?m)^MOTION\s*$", text, maxsplit=1)
    out, drop, column, lines, i = [], [], 0, head.splitlines(), 0
    while i < len(lines):
        tok = lines[i].split()
        if tok[:1] == ["JOINT"] and tok[1] in toes:
            depth, offset, j = 0, None, i + 1
            while True:
                part = lines[j].split()
                depth += lines[j].count("{") - lines[j].count("}")
                if part[:1] == ["OFFSET"] and offset is None:
                    offset = " ".join(part[1:])
                if part[:1] == ["CHANNELS"]:
                    drop += range(column, column + int(part[1]))
                    column += int(part[1])
                j += 1
                if depth == 0:
                    break
            pad = lines[i][: len(lines[i]) - len(lines[i].lstrip())]
            if end_site != "none":
                out += [f"{pad}End Site", f"{pad}{{", f"{pad}\tOFFSET {offset if end_site == 'toe' else '0 0 0'}", f"{pad}}}"]
            i = j
            continue
        if tok[:1] == ["CHANNELS"]:
            column += int(tok[1])
        if tok[:1] in (["ROOT"], ["JOINT"]) and tok[1] in rename:
            lines[i] = lines[i].replace(tok[1], rename[tok[1]])
        out.append(lines[i])
        i += 1
    frames = motion.strip().splitlines()
    keep = np.setdiff1d(np.arange(column), drop)
    data = [" ".join(np.array(line.split())[keep]) for line in frames[2:]]
    return "\n".join([*out, "MOTION", *frames[:2], *data]) + "\n"


@pytest.fixture(scope="module")
def walk(bandai_dir: Path) -> tuple[str, np.ndarray]:
    path = bandai_dir / WALK
    return path.read_text(), load_motion(path).positions


def daz_walk(walk: tuple[str, np.ndarray], folder: Path, end_site: str) -> Path:
    path = folder / f"daz_{end_site}.bvh"
    path.write_text(without_toes(walk[0], ("Toes_L", "Toes_R"), end_site, DAZ))
    return path


def test_a_daz_rig_with_end_sites_gets_its_toes_from_them(walk, tmp_path: Path) -> None:
    motion = load_motion(daz_walk(walk, tmp_path, "toe"))
    joints = motion.info["inferred_map"]["joints"]
    assert motion.info["skeleton_map"] == "inferred" and joints["l_ankle"] == "lFoot" and joints["r_hip"] == "rThigh"
    assert joints["l_toe"] == joints["r_toe"] == {"synthesized": "end_site"}
    made = motion.info["synthesized_toes"]
    assert made["l_toe"]["how"] == "end_site" and made["r_toe"]["foot"] == "rFoot" and made["l_toe"]["in_ground_estimate"]
    assert made["l_toe"]["length_m"] == pytest.approx(0.1175, abs=1e-3)
    err = np.linalg.norm(motion.positions - walk[1], axis=-1)
    assert err[:, BODY].max() < 1e-3
    assert err[:, TOES].max() < 1e-3  # the End Site is the toe's own offset, turned by the recorded foot rotation


@pytest.mark.parametrize("end_site", ["zero", "none"])
def test_a_daz_rig_without_end_sites_gets_estimated_toes(walk, tmp_path: Path, end_site: str) -> None:
    """The proportions of cosmo.data.toes are this skeleton's, so the body (the ground) comes out
    as recorded; what is left in the toe is the direction in the foot's frame: within 1.5 cm."""
    motion = load_motion(daz_walk(walk, tmp_path, end_site))
    assert motion.info["inferred_map"]["joints"]["r_toe"] == {"synthesized": "estimated"}
    made = motion.info["synthesized_toes"]
    assert made["l_toe"]["how"] == "estimated" and not made["l_toe"]["in_ground_estimate"] and made["r_toe"]["foot"] == "rFoot"
    err = np.linalg.norm(motion.positions - walk[1], axis=-1)
    assert err[:, BODY].max() < 1e-3
    assert np.median(err[:, TOES]) < 0.01 and err[:, TOES].max() < 0.015


def test_the_ground_of_estimated_toes_comes_from_the_ankles(walk, tmp_path: Path) -> None:
    """A toe estimated too low would lift the whole clip if it entered the ground estimate."""
    motion = load_motion(daz_walk(walk, tmp_path, "none"))
    p = motion.positions
    shank = np.linalg.norm(p[:, JOINT_INDEX["l_knee"]] - p[:, JOINT_INDEX["l_ankle"]], axis=-1)
    ankles = p[:, [JOINT_INDEX["l_ankle"], JOINT_INDEX["r_ankle"]], 2].min(axis=1)
    assert np.percentile(ankles, 5) == pytest.approx(ANKLE_HEIGHT_RATIO * np.median(shank), abs=1e-9)
    p[:, TOES, 2] -= 1.0  # toes a metre under the floor would not have moved it
    assert np.percentile(foot_heights(p, {"l_toe": "estimated", "r_toe": "estimated"}).min(axis=1), 5) == pytest.approx(0.0, abs=1e-9)


def test_estimated_toes_on_a_skeleton_they_were_not_measured_on(cmu_dir: Path, tmp_path: Path) -> None:
    """CMU's foot is flatter than Bandai's (its ankle joint sits lower), so the estimate is off
    there: the ground by the difference in ankle height (3.9 cm), the toes by up to 9 cm."""
    original = cmu_dir / "01_01.bvh"
    path = tmp_path / "cmu_toeless.bvh"
    path.write_text(without_toes(original.read_text(), ("LeftToeBase", "RightToeBase"), "none", {}))
    motion = load_motion(path)
    assert motion.info["synthesized_toes"]["l_toe"]["how"] == "estimated"
    diff = motion.positions - load_motion(original, infer_map(read_bvh(original))).positions  # the same map, toes aside
    assert np.abs(diff[:, BODY, :2]).max() < 1e-6 and 0.03 < diff[:, BODY, 2].min() <= diff[:, BODY, 2].max() < 0.05
    assert np.linalg.norm(diff[:, TOES], axis=-1).max() < 0.1


def test_the_map_command_writes_a_map_with_synthesized_toes_that_reads_back(walk, tmp_path: Path, capsys) -> None:
    path = daz_walk(walk, tmp_path, "toe")
    assert main(["map", str(path), "--out", str(tmp_path / "map.json")]) == 0
    assert "l_toe        <- lFoot's End Site" in capsys.readouterr().out
    edited = load_map(tmp_path / "map.json")
    assert edited.toes == {"l_toe": "end_site", "r_toe": "end_site"}
    np.testing.assert_allclose(load_motion(path, edited).positions, load_motion(path).positions)


def test_a_user_map_names_a_synthesized_toe_or_gets_a_named_error(walk, tmp_path: Path) -> None:
    path = daz_walk(walk, tmp_path, "none")
    assert main(["map", str(path), "--out", str(tmp_path / "map.json")]) == 0
    record = json.loads((tmp_path / "map.json").read_text())
    record["joints"]["l_toe"] = {"synthesized": "end_site"}  # this file's feet have no End Site
    (tmp_path / "wrong.json").write_text(json.dumps(record))
    with pytest.raises(SkeletonMappingError, match=r"takes l_toe from the End Site of 'lFoot', which has none"):
        load_motion(path, load_map(tmp_path / "wrong.json"))
    record["joints"]["l_toe"] = {"synthesized": "guess"}
    (tmp_path / "bad.json").write_text(json.dumps(record))
    with pytest.raises(SkeletonMappingError, match=r"joint 'l_toe' as a table must be .*'guess'"):
        load_map(tmp_path / "bad.json")
