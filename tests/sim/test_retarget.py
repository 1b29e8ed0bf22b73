"""sim.retarget: targets, IK, ground correction, qvel, the clip it writes and its command line."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from cosmo.data.clip import Clip, load_clip, save_clip
from cosmo.data.contacts import foot_contacts
from cosmo.data.loader import load_motion
from cosmo.data.skeletons import JOINT_INDEX
from cosmo.dataclass_cli import field_docs
from sim import humanoid
from sim.metrics import MetricsConfig, clip_metrics
from sim.retarget import RetargetConfig, RetargetError, TargetFrame, make_targets, retarget_clip
from sim.retarget.__main__ import main as retarget_main
from sim.retarget.ground import ground_offset
from sim.retarget.kinematics import body_positions, rest_body_positions
from sim.retarget.targets import (
    clip_scale,
    degenerate_joints,
    fix_degenerate,
    heading_yaw,
    stance_weights,
    target_frame_from_meta,
)
from sim.retarget.velocity import clip_qvel, qvel_from_qpos


def clip_from(path: Path, frames: int | None = None) -> Clip:
    """A mocap clip straight from the real file (contacts from cosmo.data.contacts)."""
    motion = load_motion(path)
    pos = motion.positions[:frames].astype(np.float32)
    return Clip(pos, motion.fps, "mocap", {"source": str(path)}, contacts=foot_contacts(pos, motion.fps))


@pytest.fixture(scope="module")
def walk(bandai_dir: Path) -> Clip:
    return clip_from(bandai_dir / "dataset-2_walk_normal_001.bvh", frames=120)


@pytest.fixture(scope="module")
def walk_result(walk, model):
    return retarget_clip(walk, RetargetConfig(), model=model)


# -- config ----------------------------------------------------------------------------------------
def test_every_config_field_is_documented() -> None:
    docs = field_docs(RetargetConfig)
    assert set(docs) == {f.name for f in dataclasses.fields(RetargetConfig)}
    assert all(len(d) > 10 for d in docs.values())


@pytest.mark.parametrize(
    ("change", "needle"),
    [({"backend": "pinocchio"}, "backend"), ({"max_iters": 0}, "max_iters"), ({"limit_gain": 0.0}, "limit_gain"),
     ({"body_weights": (1.0,) * 20}, "body_weights"), ({"qvel_smooth_window": 4}, "qvel_smooth_window"),
     ({"toe_flatten_heights_m": (0.08, 0.03)}, "toe_flatten"), ({"proportions": "mixamo"}, "proportions")],
)
def test_bad_config_names_the_field(change: dict, needle: str) -> None:
    with pytest.raises(RetargetError, match=needle):
        RetargetConfig(**change)


def test_config_dict_round_trip_and_unknown_key() -> None:
    cfg = RetargetConfig(max_iters=7, body_weights=tuple(range(1, 22)))
    assert RetargetConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg
    with pytest.raises(RetargetError, match="max_iter.*valid keys"):
        RetargetConfig.from_dict({"max_iter": 3})


# -- targets ---------------------------------------------------------------------------------------
@pytest.mark.slow
def test_scale_origin_and_heading_on_a_scaled_rest_pose(rest) -> None:
    # The humanoid's own rest pose, 1.25x larger, turned to face +y, standing at (2, 3).
    yaw = np.pi / 2
    rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    pos = (1.25 * rest) @ rot.T + [2.0, 3.0, 0.0]
    pos = np.repeat(pos[None], 4, axis=0)
    scale = clip_scale(pos, rest, "legs")
    assert scale == pytest.approx(0.8)
    assert heading_yaw(pos[0]) == pytest.approx(yaw)
    frame = TargetFrame(scale, (2.0, 3.0, 0.0), (), "source", (0.0, 0.0), None)
    targets = make_targets(pos, rest, frame)
    np.testing.assert_allclose(targets[0], rest @ rot.T + [2.0, 3.0, 0.0], atol=1e-12)
    # humanoid proportions rebuild exactly the humanoid's own skeleton from it
    frame = dataclasses.replace(frame, proportions="humanoid")
    np.testing.assert_allclose(make_targets(pos, rest, frame)[0], rest @ rot.T + [2.0, 3.0, 0.0], atol=1e-9)


def test_degenerate_clavicles_go_onto_the_chest_shoulder_line(rest) -> None:
    pos = np.repeat(rest[None], 3, axis=0).copy()
    for side in ("l", "r"):  # CMU BVH style: the clavicle joint sits on the chest
        pos[:, JOINT_INDEX[f"{side}_clavicle"]] = pos[:, JOINT_INDEX["chest"]]
    assert degenerate_joints(pos, rest, 0.25) == ("l_clavicle", "r_clavicle")
    fixed = fix_degenerate(pos, rest, ("l_clavicle", "r_clavicle"))
    chest, clav, shoulder = (fixed[0, JOINT_INDEX[n]] for n in ("chest", "l_clavicle", "l_shoulder"))
    assert np.linalg.norm(np.cross(clav - chest, shoulder - chest)) == pytest.approx(0.0, abs=1e-12)
    assert 0.3 < np.linalg.norm(clav - chest) / np.linalg.norm(shoulder - chest) < 0.6


def test_legless_clip_is_refused(rest) -> None:
    pos = np.zeros((3, 21, 3))
    with pytest.raises(RetargetError, match="legs have no length"):
        clip_scale(pos, rest, "legs")


# -- IK --------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_ik_recovers_a_known_humanoid_motion(model) -> None:
    """Body origins of a known humanoid trajectory, as a clip: the IK must put them back (< 1 mm)."""
    rng = np.random.default_rng(0)
    hinges = humanoid.hinge_joint_ids(model)
    lo, hi = model.jnt_range[hinges].T
    q0 = humanoid.home_qpos(model)
    pose = np.clip(rng.normal(0.0, 0.25, len(hinges)), lo + 0.05, hi - 0.05)
    n = 12
    qpos = np.repeat(q0[None], n, axis=0)
    for t in range(n):  # walk-ish: the root glides forward while the joints move smoothly
        qpos[t, 0] = 0.04 * t
        qpos[t, 7:] = np.clip(np.where(lo >= 0, np.abs(pose), pose) * (0.5 + 0.5 * np.sin(0.3 * t)), lo, hi)
    truth = body_positions(model, qpos)
    clip = Clip(truth.astype(np.float32), 30.0, "test")
    cfg = RetargetConfig(proportions="source", scale_from="none", ground_correction=False, posture_cost=1e-4,
                         toe_flatten_heights_m=(0.0, 0.0))
    result = retarget_clip(clip, cfg, model=model)
    assert result.residual_m.mean() < 1e-3
    np.testing.assert_allclose(result.body_pos_w, truth, atol=5e-3)


@pytest.mark.slow
def test_mink_backend_gives_the_same_qpos(walk, model) -> None:
    short = Clip(walk.positions[:20], walk.fps, walk.method, walk.meta, contacts=walk.contacts[:20])
    fast = retarget_clip(short, RetargetConfig(backend="fast"), model=model)
    slow = retarget_clip(short, RetargetConfig(backend="mink"), model=model)
    np.testing.assert_allclose(fast.clip.qpos, slow.clip.qpos, atol=1e-6)


@pytest.mark.slow
def test_real_walk_retargets_into_the_clip_format(walk, walk_result, model, tmp_path) -> None:
    out = walk_result.clip
    assert out.qpos.shape == (walk.n_frames, model.nq) and out.qpos.dtype == np.float64
    assert out.qvel.shape == (walk.n_frames, model.nv) and out.qvel.dtype == np.float64
    np.testing.assert_array_equal(out.positions, walk.positions)  # the clip's motion is kept as is
    info = out.meta["retarget"]
    assert info["residual_mean_mm"] < 10.0 and info["converged_fraction"] > 0.95
    assert info["iterations_mean"] < 8.0
    assert info["config"] == RetargetConfig().to_dict()
    hinges = humanoid.hinge_joint_ids(model)
    q = out.qpos[:, model.jnt_qposadr[hinges]]
    assert np.all(q >= model.jnt_range[hinges, 0]) and np.all(q <= model.jnt_range[hinges, 1])
    np.testing.assert_allclose(np.linalg.norm(out.qpos[:, 3:7], axis=1), 1.0, atol=1e-9)
    path = save_clip(tmp_path / "walk_qpos.npz", out)
    again = load_clip(path)
    np.testing.assert_array_equal(again.qpos, out.qpos)
    # the targets rebuilt from the meta are the ones the retargeter used
    frame = TargetFrame.from_dict(again.meta["retarget"]["targets"], again.n_frames)
    np.testing.assert_allclose(make_targets(again.positions, rest_body_positions(model), frame), walk_result.targets_w, atol=1e-9)


@pytest.mark.slow
def test_rerunning_on_its_own_output_gives_the_same_qpos(walk_result, model) -> None:
    again = retarget_clip(walk_result.clip, RetargetConfig(), model=model)
    np.testing.assert_allclose(again.clip.qpos, walk_result.clip.qpos, atol=1e-9)
    np.testing.assert_allclose(again.clip.qvel, walk_result.clip.qvel, atol=1e-6)


def test_qvel_is_the_derivative_of_qpos(walk_result, model) -> None:
    raw = qvel_from_qpos(model, walk_result.clip.qpos, 1.0 / 30.0, window=1)
    q = walk_result.clip.qpos
    # integrating the central-difference velocity over two frames lands on q[t+1] from q[t-1]
    for t in (10, 50, 100):
        guess = q[t - 1].copy()
        mujoco.mj_integratePos(model, guess, raw[t], 2.0 / 30.0)
        assert np.abs(guess[7:] - q[t + 1][7:]).max() < 2e-2  # second order in the joint acceleration
    # a root gliding at a constant 1.5 m/s and turning at 1 rad/s
    qpos = np.repeat(humanoid.home_qpos(model)[None], 10, axis=0)
    t = np.arange(10) / 30.0
    qpos[:, 0] = 1.5 * t
    qpos[:, 3], qpos[:, 6] = np.cos(0.5 * t), np.sin(0.5 * t)
    qvel = qvel_from_qpos(model, qpos, 1.0 / 30.0)
    np.testing.assert_allclose(qvel[:, 0], 1.5, atol=1e-9)
    np.testing.assert_allclose(qvel[:, 5], 1.0, atol=1e-9)
    np.testing.assert_allclose(qvel[:, 6:], 0.0, atol=1e-12)


def test_a_simulated_trajectory_gets_the_retargeted_clips_qvel_convention(walk_result, model) -> None:
    np.testing.assert_allclose(clip_qvel(model, walk_result.clip.qpos, 30.0), walk_result.clip.qvel, atol=1e-12)
    # a 60-fps trajectory is differenced at its own rate: the same qpos twice as fast, twice the velocity
    np.testing.assert_allclose(clip_qvel(model, walk_result.clip.qpos, 60.0), 2 * walk_result.clip.qvel, atol=1e-9)


# -- ground correction -----------------------------------------------------------------------------
def test_ground_offset_grounds_contacts_and_keeps_flight() -> None:
    low = np.array([[0.02, 0.30], [0.03, 0.30], [0.30, 0.30], [0.30, 0.30], [0.30, 0.01]])
    contacts = np.array([[1, 0], [1, 0], [0, 0], [0, 0], [0, 1]], dtype=bool)
    off = ground_offset(low, contacts, max_offset_m=0.08, sigma_frames=0.0)
    np.testing.assert_allclose(off, [-0.02, -0.03, -0.0233333, -0.0166667, -0.01], atol=1e-6)
    # bounded: a clip floating 20 cm is not pulled down to the ground
    assert ground_offset(low + 0.2, contacts, 0.08, 0.0).min() == pytest.approx(-0.08)
    # never below ground: the sinking frame is raised
    assert ground_offset(np.array([[-0.04, -0.05]]), np.array([[True, False]]), 0.08, 0.0)[0] == pytest.approx(0.05)


@pytest.mark.slow
def test_feet_on_the_ground_after_retargeting(walk_result, model) -> None:
    m = clip_metrics(walk_result.clip, model=model)["humanoid"]
    assert m["penetration_mm"] < 1.0 and m["float_mm"] < 5.0
    assert m["limit_violation_fraction"] == 0.0


# -- acceptance on a subset of the real clips (the full list: benchmarks/retarget_speed.py) ----------
@pytest.mark.parametrize(
    ("folder", "name", "walking"),
    [("bandai_namco_2", "dataset-2_walk_youthful_005.bvh", True),
     ("bandai_namco_2", "dataset-2_walk-turn-left_normal_001.bvh", True),
     ("bandai_namco_2", "dataset-2_walk-turn-right_active_002.bvh", True),
     ("bandai_namco_2", "dataset-2_run_active_002.bvh", False),
     ("bandai_namco_2", "dataset-2_wave-both-hands_normal_001.bvh", False),
     ("bandai_namco_2", "dataset-2_raise-up-both-hands_feminine_002.bvh", False),
     ("cmu", "02_01.bvh", True), ("cmu", "12_01_walk.bvh", True), ("cmu", "131_01.bvh", False),
     ("cmu", "131_02.bvh", False), ("cmu", "01_01.bvh", False), ("cmu", "asf_amc/01_01.amc", False)],
)
@pytest.mark.slow
def test_acceptance_subset(mocap: Path, model, folder: str, name: str, walking: bool) -> None:
    clip = clip_from(mocap / folder / name)
    result = retarget_clip(clip, RetargetConfig(), model=model)
    m = clip_metrics(result.clip, MetricsConfig(limit_demand=False), model=model)
    h = m["humanoid"]
    assert h["ik_residual_mm"] < 30.0
    assert h["limit_violation_fraction"] == 0.0
    assert h["penetration_mm"] <= m["joints"]["penetration_mm"] + 1.0
    assert h["float_mm"] <= m["joints"]["float_mm"] + 5.0
    if walking:
        assert h["float_mm"] < 10.0
    # the pose survives, measured against the source clip (not the IK's targets)
    assert h["knee_bend_error_deg"] <= 3.0 and h["elbow_bend_error_deg"] <= 3.0
    assert h["segment_direction_error_deg"] <= 3.0
    assert h["stance_slide_mm"] <= h["source_stance_slide_mm"] + 5.0


@pytest.mark.slow
@pytest.mark.parametrize(("folder", "name"), [("bandai_namco_2", "dataset-2_walk_normal_001.bvh"), ("cmu", "02_01.bvh")])
def test_recipe_1_bent_the_knees(mocap: Path, model, folder: str, name: str) -> None:
    """The pelvis-and-ankles recipe (before issue 11) crouches Bandai legs and stretches CMU ones:
    the same check that recipe 2 passes fails on it (so the check can fail)."""
    clip = clip_from(mocap / folder / name, frames=150)
    config = MetricsConfig(limit_demand=False)
    old = clip_metrics(retarget_clip(clip, RetargetConfig(proportions="source_ankles"), model=model).clip, config, model)
    new = clip_metrics(retarget_clip(clip, RetargetConfig(), model=model).clip, config, model)
    assert old["humanoid"]["knee_bend_error_deg"] > 8.0 and new["humanoid"]["knee_bend_error_deg"] < 1.0
    assert old["humanoid"]["fidelity"]["direction_deg"]["shank"] > 5.0


@pytest.mark.slow
def test_user_map_rig_keeps_its_pose(mocap: Path, model, tmp_path) -> None:
    """A rig no built-in map knows (a real take with every joint renamed, unit inferred)."""
    from benchmarks.lib.retarget_clips import renamed_rig
    from cosmo.data.skeletons import load_map

    bvh, map_path = renamed_rig(mocap / "bandai_namco_2" / "dataset-2_walk_masculine_005.bvh", tmp_path)
    motion = load_motion(bvh, skeleton_map=load_map(map_path))
    pos = motion.positions[:150].astype(np.float32)
    clip = Clip(pos, motion.fps, "mocap", {}, contacts=foot_contacts(pos, motion.fps))
    h = clip_metrics(retarget_clip(clip, model=model).clip, MetricsConfig(limit_demand=False), model)["humanoid"]
    assert h["knee_bend_error_deg"] <= 3.0 and h["segment_direction_error_deg"] <= 3.0
    assert h["stance_slide_mm"] <= h["source_stance_slide_mm"] + 5.0


def test_stance_weights_widen_and_ease_the_contacts() -> None:
    contacts = np.zeros((30, 2), dtype=bool)
    contacts[10:20, 0] = True
    w = stance_weights(contacts, dilate_frames=2, sigma_frames=1.5)
    assert w.shape == (30, 2) and np.all((w >= 0) & (w <= 1)) and np.all(w[:, 1] == 0)
    assert np.all(w[10:20, 0] > 0.95) and np.all(w[12:18, 0] > 0.998) and w[0, 0] < 1e-3 and w[29, 0] < 1e-3
    assert 0.0 < w[7, 0] < 1.0  # eased in just before the labelled touch-down
    with pytest.raises(RetargetError, match=r"\[T, 2\]"):
        stance_weights(np.zeros((5, 3), dtype=bool), 2, 1.5)


def test_version_1_meta_reads_as_recipe_1(walk_result) -> None:
    meta = json.loads(json.dumps(walk_result.clip.meta["retarget"]))
    assert target_frame_from_meta(meta, walk_result.clip.n_frames).proportions == "humanoid"
    meta["version"] = 1
    assert target_frame_from_meta(meta, walk_result.clip.n_frames).proportions == "source_ankles"
    meta["version"] = 7
    with pytest.raises(RetargetError, match="versions 1 and 2"):
        target_frame_from_meta(meta, walk_result.clip.n_frames)


def test_unbounded_ik_goes_where_the_ranges_forbid(model, rest) -> None:
    """IKSolver(joint_limits=False) reaches a backward-bent knee that the bounded solver cannot."""
    from sim.retarget.ik import IKSolver

    qpos = humanoid.home_qpos(model)
    knee = model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "l_knee_y")]
    bent = qpos.copy()
    bent[knee] = np.radians(-20.0)
    target = body_positions(model, bent[None])[0]
    angles = {}
    for limits in (True, False):
        solver = IKSolver(model, RetargetConfig(posture_cost=1e-4), joint_limits=limits)
        solver.reset(qpos)
        solver.solve_frame(target, 100)
        angles[limits] = np.degrees(solver.qpos[knee])
    assert angles[True] >= -0.01 and angles[False] == pytest.approx(-20.0, abs=1.0)


# -- command line ----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def walk_file(walk, tmp_path_factory) -> Path:
    short = Clip(walk.positions[:30], walk.fps, walk.method, walk.meta, contacts=walk.contacts[:30])
    return save_clip(tmp_path_factory.mktemp("clips") / "walk.npz", short)


@pytest.mark.slow
def test_cli_writes_the_retargeted_clip(walk_file, tmp_path, capsys) -> None:
    out = tmp_path / "walk_qpos.npz"
    assert retarget_main([str(walk_file), "--out", str(out), "--max-iters", "15", "--no-progress-bar"]) == 0
    clip = load_clip(out)
    assert clip.qpos is not None and clip.meta["retarget"]["config"]["max_iters"] == 15
    assert list(tmp_path.iterdir()) == [out]  # no temp file left beside it


def _write_raw(path: Path, **changes) -> Path:
    """A clip file with some arrays replaced or removed (None), bypassing the clip writer's checks."""
    arrays = Clip(np.zeros((4, 21, 3), np.float32) + np.arange(21)[None, :, None] * 0.05, 30.0, "test")._as_arrays()
    for key, value in changes.items():
        if value is None:
            arrays.pop(key)
        else:
            arrays[key] = value
    np.savez(path, **arrays)
    return path


@pytest.mark.parametrize(
    ("changes", "needle"),
    [({"positions": np.full((4, 21, 3), np.nan, np.float32)}, "positions"),
     ({"positions": np.zeros((4, 20, 3), np.float32)}, "positions"),
     ({"fps": None}, "missing key"),
     ({"meta": np.asarray("{not json")}, "meta")],
)
@pytest.mark.slow
def test_cli_bad_input_is_a_clear_error_and_no_output(tmp_path, capsys, changes, needle) -> None:
    bad = _write_raw(tmp_path / "bad.npz", **changes)
    out = tmp_path / "out.npz"
    assert retarget_main([str(bad), "--out", str(out), "--no-progress-bar"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and needle in err
    assert not out.exists()


def test_cli_missing_file_and_bad_option(tmp_path, capsys) -> None:
    out = tmp_path / "out.npz"
    assert retarget_main([str(tmp_path / "nope.npz"), "--out", str(out)]) == 2
    assert "not found" in capsys.readouterr().err and not out.exists()
    with pytest.raises(SystemExit, match="^2$") as exit_info:  # a Literal field: argparse refuses it, naming the choices
        retarget_main([str(tmp_path / "nope.npz"), "--out", str(out), "--warm-start", "psychic"])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "--warm-start" in err and "extrapolate" in err
    assert retarget_main([str(tmp_path / "nope.npz"), "--out", str(out), "--body-weights", "1", "2"]) == 2
    assert "body_weights" in capsys.readouterr().err


def test_cli_options_reach_the_config() -> None:
    from sim.retarget.__main__ import _parser, config_from_args

    args = _parser().parse_args(["c.npz", "--out", "o.npz", "--backend", "mink", "--no-ground-correction",
                                 "--toe-flatten-heights-m", "0", "0", "--max-iters", "7"])
    config = config_from_args(args)
    assert config == RetargetConfig(backend="mink", ground_correction=False, toe_flatten_heights_m=(0.0, 0.0), max_iters=7)
    assert config_from_args(_parser().parse_args(["c.npz", "--out", "o.npz"])) == RetargetConfig()


@pytest.mark.slow
def test_cli_runs_as_a_module() -> None:
    done = subprocess.run([sys.executable, "-m", "sim.retarget", "--help"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "--max-iters" in done.stdout and "--backend" in done.stdout
