"""sim.metrics.fidelity and sim.metrics.limits: constructed cases, then real clips and broken copies."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from cosmo.data.clip import Clip
from cosmo.data.contacts import foot_contacts
from cosmo.data.loader import load_motion
from cosmo.data.skeletons import JOINT_INDEX
from sim import humanoid
from sim.metrics import clip_metrics
from sim.metrics.fidelity import fidelity, interior_angle_deg, segment_direction_error_deg, stance_slide_mm
from sim.metrics.limits import excess_deg, joint_limit_use, limit_demand, summarize_excess
from sim.retarget import retarget_clip
from sim.retarget.kinematics import body_positions


# -- fidelity on constructed poses -------------------------------------------------------------------
def _rot_x(deg: float) -> np.ndarray:
    a = np.radians(deg)
    return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


@pytest.mark.slow
def test_same_pose_scores_zero_whatever_the_size(rest) -> None:
    pose = np.repeat(rest[None], 3, axis=0)
    f = fidelity(pose, 1.3 * pose + [1.0, 2.0, 0.0])  # directions and bends ignore scale and place
    assert max(f["direction_deg"].values()) == pytest.approx(0.0, abs=1e-6)
    assert max(f["bend_deg"].values()) == pytest.approx(0.0, abs=1e-6)


def test_a_shank_turned_by_30_deg(rest) -> None:
    """Turn the left shank (knee -> ankle, toe carried along) by 30 deg about the knee."""
    src = np.repeat(rest[None], 2, axis=0)
    moved = src.copy()
    knee = src[:, JOINT_INDEX["l_knee"]]
    for j in ("l_ankle", "l_toe"):
        moved[:, JOINT_INDEX[j]] = knee + (src[:, JOINT_INDEX[j]] - knee) @ _rot_x(30.0).T
    f = fidelity(src, moved)
    pairs = (("l_knee", "l_ankle"), ("r_knee", "r_ankle"))
    np.testing.assert_allclose(segment_direction_error_deg(src, moved, pairs), [[30.0, 0.0]] * 2, atol=1e-9)
    assert f["direction_deg"]["shank"] == pytest.approx(15.0)  # mean over both sides
    assert f["direction_deg"]["thigh"] == pytest.approx(0.0, abs=1e-9)
    assert f["bend_deg"]["knee"] == pytest.approx(15.0)  # 180 -> 150 on one side of two
    knees = interior_angle_deg(moved, (("l_hip", "l_knee", "l_ankle"),))
    np.testing.assert_allclose(knees, 150.0, atol=1e-9)
    assert f["judged_direction_deg"] == pytest.approx(15.0)


def test_fidelity_refuses_mismatched_shapes(rest) -> None:
    with pytest.raises(ValueError, match="same shape"):
        fidelity(np.repeat(rest[None], 3, axis=0), np.repeat(rest[None], 2, axis=0))


def test_stance_slide_counts_contact_pairs_only(rest) -> None:
    pos = np.repeat(rest[None], 5, axis=0).copy()
    pos[:, [JOINT_INDEX["l_ankle"], JOINT_INDEX["l_toe"]], 0] += 0.01 * np.arange(5)[:, None]  # 10 mm/frame
    contacts = np.zeros((5, 2), dtype=bool)
    assert stance_slide_mm(pos, contacts) == 0.0
    contacts[:, 0] = True
    assert stance_slide_mm(pos, contacts) == pytest.approx(10.0)
    contacts[:, 1] = True  # the still right foot halves the mean
    assert stance_slide_mm(pos, contacts) == pytest.approx(5.0)


# -- limits: pure parts --------------------------------------------------------------------------------
def test_excess_and_summary() -> None:
    ranges = np.radians([[0.0, 150.0], [-40.0, 40.0]])
    angles = np.radians([[10.0, 0.0], [-30.0, 0.0], [160.0, 41.0], [20.0, -45.0]])
    ex = excess_deg(angles, ranges)
    np.testing.assert_allclose(ex, [[0, 0], [30, 0], [10, 1], [0, 5]], atol=1e-9)
    d = summarize_excess(ex, ("knee", "wrist"), tolerance_deg=2.0)
    assert d.fraction == pytest.approx(0.75)  # the 1-deg excess is within the tolerance
    assert d.worst_joint == "knee" and d.max_excess_deg == pytest.approx(30.0)
    assert d.per_joint_max_deg == pytest.approx({"knee": 30.0, "wrist": 5.0})
    assert d.mean_excess_deg == pytest.approx((30 + 10 + 5) / 3)
    # periodic: two whole turns past the knee's range is as far as none, 300 deg is 60 below its 0
    np.testing.assert_allclose(excess_deg(np.radians([[720.0 + 75.0, 0.0], [300.0, 0.0]]), ranges)[:, 0], [0.0, 60.0], atol=1e-9)
    none = summarize_excess(np.zeros((4, 2)), ("knee", "wrist"), 2.0)
    assert none.fraction == 0.0 and none.worst_joint is None and none.per_joint_max_deg == {}


def test_joint_limit_use_of_simulated_frames(model) -> None:
    qpos = np.repeat(humanoid.home_qpos(model)[None], 10, axis=0)
    bendable = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in ("l_knee_y", "r_knee_y", "l_elbow_y", "r_elbow_y")]
    for j in bendable:  # home has straight knees and elbows: on their 0 bound
        qpos[:, model.jnt_qposadr[j]] = np.radians(20.0)
    assert joint_limit_use(model, qpos) == {"joint_limit_fraction": 0.0, "joint_limit_worst": None}
    spine = model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "spine_y")]
    qpos[[1, 4, 8], spine] = np.radians(60.0)  # its upper bound
    use = joint_limit_use(model, qpos)
    assert use["joint_limit_fraction"] == pytest.approx(0.3) and use["joint_limit_worst"] == "spine_y"


# -- limits and skate on real clips ---------------------------------------------------------------------
def _clip(path: Path, frames: int | None = None) -> Clip:
    motion = load_motion(path)
    pos = motion.positions[:frames].astype(np.float32)
    return Clip(pos, motion.fps, "mocap", {}, contacts=foot_contacts(pos, motion.fps))


@pytest.fixture(scope="module")
def walk(bandai_dir: Path) -> Clip:
    return _clip(bandai_dir / "dataset-2_walk_normal_001.bvh", frames=150)


def _bend_knee_backward(pos: np.ndarray, frames: slice, side: str = "l") -> np.ndarray:
    """Reflect the knee through its hip-ankle line on `frames`: the leg bends backward as far as it bent forward."""
    out = pos.copy()
    h, k, a = (out[:, JOINT_INDEX[f"{side}_{n}"]] for n in ("hip", "knee", "ankle"))
    u = (a - h) / np.linalg.norm(a - h, axis=-1, keepdims=True)
    foot = h + np.sum((k - h) * u, axis=-1, keepdims=True) * u
    out[frames, JOINT_INDEX[f"{side}_knee"]] = (2.0 * foot - k)[frames]
    return out


@pytest.mark.slow
def test_a_real_walk_asks_nothing_beyond_range_a_backward_knee_does(walk, model) -> None:
    normal = limit_demand(walk.positions, walk.contacts, model)
    assert normal.fraction < 0.02 and normal.max_excess_deg < 5.0
    pos = _bend_knee_backward(np.asarray(walk.positions, np.float64), slice(40, 80))
    src_bend = 180.0 - interior_angle_deg(pos[40:80], (("l_hip", "l_knee", "l_ankle"),))[:, 0]
    broken = limit_demand(pos, foot_contacts(pos, walk.fps), model)
    assert broken.worst_joint == "l_knee_y"
    assert broken.per_joint_fraction["l_knee_y"] > 0.2  # 40 of 150 frames bend it back
    assert broken.per_joint_max_deg["l_knee_y"] == pytest.approx(src_bend.max(), abs=5.0)
    # the retargeted (bounded) humanoid cannot follow: it stays inside its range, the bend error shows it
    clip = Clip(pos.astype(np.float32), walk.fps, "test", {}, contacts=foot_contacts(pos, walk.fps))
    m = clip_metrics(retarget_clip(clip, model=model).clip, model=model)["humanoid"]
    assert m["limit_violation_fraction"] == 0.0 and m["limit_demand_worst_joint"] == "l_knee_y"
    assert m["limit_demand_fraction"] > 0.2


@pytest.mark.parametrize(
    ("folder", "name"),
    [("bandai_namco_2", "dataset-2_walk_normal_001.bvh"), ("bandai_namco_2", "dataset-2_walk-turn-left_normal_001.bvh"),
     ("bandai_namco_2", "dataset-2_run_normal_001.bvh"), ("cmu", "12_01_walk.bvh"), ("cmu", "02_01.bvh")],
)
@pytest.mark.slow
def test_real_mocap_skates_on_the_humanoid_no_more_than_on_its_joints(mocap: Path, model, folder, name) -> None:
    clip = _clip(mocap / folder / name)
    m = clip_metrics(retarget_clip(clip, model=model).clip, model=model)
    assert m["humanoid"]["skate_mm_per_frame"] <= 1.3 * m["joints"]["skate_mm_per_frame"]


@pytest.mark.slow
def test_humanoid_fidelity_of_a_real_walk_uses_the_source(walk, model) -> None:
    """The reported fidelity is the humanoid's body origins against the clip's own positions."""
    result = retarget_clip(walk, model=model)
    m = clip_metrics(result.clip, model=model)["humanoid"]
    again = fidelity(np.asarray(walk.positions, np.float64), body_positions(model, result.clip.qpos))
    assert m["fidelity"] == again and m["knee_bend_error_deg"] == again["bend_deg"]["knee"] < 3.0
