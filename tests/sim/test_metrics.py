"""sim.metrics: constructed cases with hand-computed answers, then real walks against broken copies."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from cosmo.data.clip import Clip, save_clip
from cosmo.data.contacts import foot_contacts
from cosmo.data.loader import load_motion
from sim import humanoid
from sim.metrics import (
    MetricsConfig,
    RootForceConfig,
    clip_metrics,
    float_mm,
    foot_skate,
    joint_limit_violation,
    joint_metrics,
    penetration_mm,
)
from sim.metrics.__main__ import main as metrics_main
from sim.metrics.humanoid import hinge_positions
from sim.retarget import RetargetConfig, retarget_clip
from sim.retarget.kinematics import body_positions
from sim.retarget.velocity import qvel_from_qpos

FPS = 30.0


# -- kinematic metrics on points --------------------------------------------------------------------
def test_foot_sliding_at_a_known_speed() -> None:
    n = 31
    height = np.zeros((n, 1))
    fast = np.full((n - 1, 1), 1.0 / FPS)  # 1 m/s on the ground
    assert foot_skate(fast, height, FPS) == pytest.approx((1000.0 / 30.0, 1.0))
    slow = np.full((n - 1, 1), 0.3 / FPS)  # 0.3 m/s: skates 10 mm/frame, never faster than 0.5 m/s
    assert foot_skate(slow, height, FPS) == pytest.approx((10.0, 0.0))
    # above 5 cm nothing counts; a pair counts only if both frames are low
    assert foot_skate(fast, height + 0.06, FPS) == (0.0, 0.0)
    h = np.zeros((3, 1))
    h[1] = 0.06
    assert foot_skate(np.full((2, 1), 0.1), h, FPS) == (0.0, 0.0)


def test_skate_averages_over_qualifying_samples_and_ratio_over_frames() -> None:
    # two points: one static on the ground, one sliding at 1 m/s on the ground in half the frames
    height = np.zeros((5, 2))
    disp = np.zeros((4, 2))
    disp[:2, 1] = 1.0 / FPS
    skate, ratio = foot_skate(disp, height, FPS)
    assert skate == pytest.approx(1000.0 / 30.0 * 2 / 8)
    assert ratio == pytest.approx(0.5)


def test_float_and_penetration_count_beyond_5_mm() -> None:
    assert float_mm(np.full(10, 0.10)) == pytest.approx(95.0)  # floating 10 cm: 100 mm - 5 mm tolerance
    assert penetration_mm(np.full(10, 0.10)) == 0.0
    assert penetration_mm(np.full(10, -0.02)) == pytest.approx(15.0)
    assert float_mm(np.full(10, 0.004)) == 0.0 and penetration_mm(np.full(10, -0.004)) == 0.0
    assert float_mm(np.r_[np.zeros(5), np.full(5, 0.105)]) == pytest.approx(50.0)


def test_joint_metrics_use_the_lowest_foot_joint() -> None:
    pos = np.zeros((10, 21, 3))
    pos[:, :, 2] = 0.5  # body high up ...
    pos[:, [15, 19], 2] = 0.08  # ... ankles 8 cm, toes 10 cm above the ground
    pos[:, [16, 20], 2] = 0.10
    m = joint_metrics(pos, FPS)
    assert m["float_mm"] == pytest.approx(75.0) and m["penetration_mm"] == 0.0
    assert m["skate_mm_per_frame"] == 0.0 and m["skating_ratio"] == 0.0
    pos[:, [16, 20], 2] = 0.0  # toes on the ground, sliding at 1.2 m/s along x
    pos[:, [16, 20], 0] = 1.2 * np.arange(10)[:, None] / FPS
    m = joint_metrics(pos, FPS)
    assert m["skate_mm_per_frame"] == pytest.approx(40.0) and m["skating_ratio"] == 1.0
    assert m["float_mm"] == 0.0


# -- joint limits ----------------------------------------------------------------------------------
@pytest.mark.slow
def test_joint_beyond_its_range(model) -> None:
    qpos = np.repeat(humanoid.home_qpos(model)[None], 10, axis=0)
    knee = model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "l_knee_y")]
    qpos[[2, 5, 7], knee] = np.radians(-5.0)  # knee range 0..150 deg: 5 deg of hyperextension
    angles, ranges = hinge_positions(model, qpos)
    fraction, excess = joint_limit_violation(angles, ranges)
    assert fraction == pytest.approx(0.3) and excess == pytest.approx(5.0)
    elbow = model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "r_elbow_y")]
    qpos[2, elbow] = np.radians(160.0)  # 10 deg past 150, in a frame that already violates
    fraction, excess = joint_limit_violation(*hinge_positions(model, qpos))
    assert fraction == pytest.approx(0.3) and excess == pytest.approx((5.0 * 3 + 10.0) / 4)
    assert joint_limit_violation(*hinge_positions(model, humanoid.home_qpos(model)[None])) == (0.0, 0.0)


# -- the humanoid in constructed states -------------------------------------------------------------
def _humanoid_clip(model, qpos: np.ndarray) -> Clip:
    qvel = qvel_from_qpos(model, qpos, 1.0 / FPS)
    return Clip(body_positions(model, qpos).astype(np.float32), FPS, "test", qpos=qpos, qvel=qvel)


@pytest.fixture(scope="module")
def standing(model) -> np.ndarray:
    return np.repeat(humanoid.home_qpos(model)[None], 12, axis=0)


@pytest.mark.slow
def test_standing_still_is_plausible(model, standing) -> None:
    m = clip_metrics(_humanoid_clip(model, standing), model=model)["humanoid"]
    assert m["penetration_mm"] == pytest.approx(0.0, abs=1e-9) and m["float_mm"] == pytest.approx(0.0, abs=1e-9)
    assert m["skate_mm_per_frame"] == pytest.approx(0.0, abs=1e-9) and m["skating_ratio"] == 0.0
    assert m["limit_violation_fraction"] == 0.0
    assert m["root_force_ratio"] < 0.01 and m["root_torque_ratio"] < 0.01
    assert m["ik_residual_mm"] is None  # not made by sim.retarget: no targets to compare with


@pytest.mark.slow
def test_mujoco_soft_contacts_as_is_carry_no_weight(model, standing) -> None:
    """Why the default contact model is not mj_inverse with MuJoCo's contacts at the pose as is."""
    clip = _humanoid_clip(model, standing)
    cfg = MetricsConfig(root_force=RootForceConfig(contact_model="mujoco"))
    assert clip_metrics(clip, cfg, model=model)["humanoid"]["root_force_ratio"] > 0.9


def test_floating_10_cm_needs_the_whole_weight(model, standing) -> None:
    lifted = standing.copy()
    lifted[:, 2] += 0.10
    m = clip_metrics(_humanoid_clip(model, lifted), model=model)["humanoid"]
    assert m["float_mm"] == pytest.approx(95.0, abs=1e-6)
    assert m["root_force_ratio"] == pytest.approx(1.0, abs=1e-6)


@pytest.mark.slow
def test_sinking_2_cm(model, standing) -> None:
    sunk = standing.copy()
    sunk[:, 2] -= 0.02
    m = clip_metrics(_humanoid_clip(model, sunk), model=model)["humanoid"]
    assert m["penetration_mm"] == pytest.approx(15.0, abs=1e-6)
    assert m["root_force_ratio"] < 0.01  # the contacts still carry it


@pytest.mark.slow
def test_sliding_on_the_ground_at_0_75_m_s(model, standing) -> None:
    sliding = standing.copy()
    sliding[:, 0] += 0.75 * np.arange(len(sliding)) / FPS
    m = clip_metrics(_humanoid_clip(model, sliding), model=model)["humanoid"]
    assert m["skate_mm_per_frame"] == pytest.approx(750.0 / 30.0, rel=1e-6)
    assert m["skating_ratio"] == 1.0
    # only kinetic friction (mu = 1, opposing the slide) can act: the best split leaves
    # |(0, 0, m g) - N (-1, 0, 1)| minimal at N = m g / 2, i.e. m g / sqrt(2) of residual force
    assert m["root_force_ratio"] == pytest.approx(1.0 / np.sqrt(2.0), abs=0.05)


@pytest.mark.slow
def test_feet_on_the_ground_faster_than_stance_read_as_swing_but_cost_root_force(model, standing) -> None:
    """The humanoid's skate counts stance (low and slower than 1 m/s): a foot brushing the ground
    at swing speed is not skate. A body gliding at 2 m/s on its feet shows in the joint-based
    skate and in the residual root force (kinetic friction only)."""
    gliding = standing.copy()
    gliding[:, 0] += 2.0 * np.arange(len(gliding)) / FPS
    m = clip_metrics(_humanoid_clip(model, gliding), model=model)
    assert m["humanoid"]["skate_mm_per_frame"] == 0.0 and m["humanoid"]["skating_ratio"] == 0.0
    assert m["joints"]["skate_mm_per_frame"] == pytest.approx(2000.0 / 30.0, rel=1e-3)
    assert m["humanoid"]["root_force_ratio"] == pytest.approx(1.0 / np.sqrt(2.0), abs=0.05)


# -- real walk against broken copies ----------------------------------------------------------------
@pytest.fixture(scope="module")
def walk(bandai_dir: Path, model) -> Clip:
    motion = load_motion(bandai_dir / "dataset-2_walk_normal_001.bvh")
    pos = motion.positions[:150].astype(np.float32)
    clip = Clip(pos, motion.fps, "mocap", {}, contacts=foot_contacts(pos, motion.fps))
    return retarget_clip(clip, RetargetConfig(), model=model).clip


def _broken(model, clip: Clip, shift_w) -> Clip:
    """The clip (positions and qpos) moved by shift_w(t) (T, 3) metres per frame."""
    qpos = clip.qpos.copy()
    qpos[:, :3] += shift_w
    pos = clip.positions + shift_w[:, None, :].astype(np.float32)
    return Clip(pos, clip.fps, clip.method, clip.meta, qpos=qpos, qvel=qvel_from_qpos(model, qpos, 1.0 / clip.fps))


@pytest.mark.slow
def test_real_walk_scores_better_than_lifted_or_dragged_copies(walk, model) -> None:
    n = walk.n_frames
    real = clip_metrics(walk, model=model)
    lifted = clip_metrics(_broken(model, walk, np.tile([0.0, 0.0, 0.2], (n, 1))), model=model)
    drag = np.zeros((n, 3))
    drag[:, 1] = 0.6 * np.arange(n) / walk.fps  # +0.6 m/s sideways: the stance feet slide
    dragged = clip_metrics(_broken(model, walk, drag), model=model)
    r, lf, dr = real["humanoid"], lifted["humanoid"], dragged["humanoid"]
    assert r["ik_residual_mm"] < 10.0 and r["root_force_ratio"] < 0.15
    assert r["float_mm"] < 5.0 and r["penetration_mm"] < 1.0
    assert lf["float_mm"] > 190.0 and lifted["joints"]["float_mm"] > 190.0
    assert lf["root_force_ratio"] > 0.95
    assert dr["skate_mm_per_frame"] > r["skate_mm_per_frame"] + 10.0  # + 20 mm/frame sideways in stance
    assert dragged["joints"]["skate_mm_per_frame"] > real["joints"]["skate_mm_per_frame"] + 8.0
    assert dr["skating_ratio"] > r["skating_ratio"]
    assert dr["root_force_ratio"] > r["root_force_ratio"] + 0.3


@pytest.mark.slow
def test_ik_residual_from_meta_matches_the_retargeter(walk, model) -> None:
    m = clip_metrics(walk, model=model)["humanoid"]
    assert m["ik_residual_mm"] == pytest.approx(walk.meta["retarget"]["residual_mean_mm"], rel=1e-9)


# -- command line ----------------------------------------------------------------------------------
@pytest.mark.slow
def test_cli_table_and_json(walk, model, tmp_path, capsys) -> None:
    a = save_clip(tmp_path / "walk_qpos.npz", walk)
    b = save_clip(tmp_path / "walk_positions.npz", Clip(walk.positions, walk.fps, walk.method, {}))
    out = tmp_path / "metrics.json"
    assert metrics_main([str(a), str(b), "--json", str(out)]) == 0
    table = capsys.readouterr().out
    assert "walk_qpos" in table and "walk_positions" in table and "F/mg" in table
    record = json.loads(out.read_text())
    assert [c["name"] for c in record["clips"]] == ["walk_qpos", "walk_positions"]
    assert "humanoid" in record["clips"][0] and "humanoid" not in record["clips"][1]


def test_cli_missing_file(tmp_path, capsys) -> None:
    assert metrics_main([str(tmp_path / "nope.npz")]) == 2
    assert capsys.readouterr().err.startswith("error: ")
