"""The MuJoCo humanoid model: structure, actuation, mass/size and short physics runs."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim import humanoid as h


@pytest.fixture(scope="module")
def scene() -> mujoco.MjModel:
    return h.load_model(scene=True)


@pytest.fixture(scope="module")
def robot() -> mujoco.MjModel:
    return h.load_model(scene=False)


def _no_warnings(data: mujoco.MjData) -> dict[str, int]:
    return {
        mujoco.mjtWarning(i).name: int(data.warning[i].number)
        for i in range(len(data.warning))
        if data.warning[i].number
    }


def _joint_id(model: mujoco.MjModel, name: str) -> int:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)


def test_asset_paths_do_not_depend_on_cwd() -> None:
    assert h.ASSETS_DIR.is_absolute()
    assert h.HUMANOID_XML.is_file() and h.SCENE_XML.is_file()


def test_both_files_compile(robot: mujoco.MjModel, scene: mujoco.MjModel) -> None:
    assert robot.nq == scene.nq == 7 + robot.nu
    assert mujoco.mj_name2id(scene, mujoco.mjtObj.mjOBJ_GEOM, "floor") >= 0
    assert mujoco.mj_name2id(robot, mujoco.mjtObj.mjOBJ_GEOM, "floor") < 0
    assert mujoco.mj_name2id(scene, mujoco.mjtObj.mjOBJ_CAMERA, "track") >= 0
    assert scene.vis.global_.offwidth >= 1280 and scene.vis.global_.offheight >= 720
    assert scene.opt.timestep == pytest.approx(1.0 / 300.0)
    assert scene.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def test_canonical_bodies_and_parents(scene: mujoco.MjModel) -> None:
    ids = h.body_ids(scene)
    assert len(ids) == len(h.CANONICAL_BODIES) == len(h.CANONICAL_PARENTS) == 21
    for i, parent in enumerate(h.CANONICAL_PARENTS):
        expected = 0 if parent < 0 else ids[parent]  # the pelvis hangs from the world
        assert scene.body_parentid[ids[i]] == expected, h.CANONICAL_BODIES[i]


def test_body_ids_names_missing_body() -> None:
    spec = mujoco.MjSpec.from_file(str(h.HUMANOID_XML))
    spec.body("l_toe").name = "l_toes_renamed"
    with pytest.raises(ValueError, match="l_toe"):
        h.body_ids(spec.compile())


def test_root_is_free_joint_on_pelvis(scene: mujoco.MjModel) -> None:
    root = _joint_id(scene, h.ROOT_JOINT)
    assert scene.jnt_type[root] == mujoco.mjtJoint.mjJNT_FREE
    assert scene.jnt_bodyid[root] == h.body_ids(scene)[0]
    assert scene.njnt == 1 + len(h.hinge_joint_names(scene))


def test_home_keyframe(scene: mujoco.MjModel) -> None:
    qpos = h.home_qpos(scene)
    assert qpos.shape == (scene.nq,)
    np.testing.assert_allclose(qpos[3:7], [1, 0, 0, 0])
    np.testing.assert_array_equal(qpos[7:], 0.0)
    np.testing.assert_array_equal(h.home_ctrl(scene), qpos[h.actuator_qpos_adr(scene)])


def test_every_hinge_limited_with_one_matching_position_actuator(scene: mujoco.MjModel) -> None:
    names = h.hinge_joint_names(scene)
    assert len(names) == scene.nu
    driven = h.actuated_joint_ids(scene)
    for name in names:
        j = _joint_id(scene, name)
        body = scene.body(int(scene.jnt_bodyid[j])).name
        assert name.rsplit("_", 1) == [body, name[-1]] and name[-1] in "xyz", name
        assert scene.jnt_limited[j], name
        assert scene.jnt_range[j, 0] < scene.jnt_range[j, 1], name
        acts = np.flatnonzero(driven == j)
        assert len(acts) == 1, name
        a = int(acts[0])
        assert scene.actuator(a).name == name
        assert scene.actuator_ctrllimited[a] and scene.actuator_forcelimited[a], name
        np.testing.assert_allclose(scene.actuator_ctrlrange[a], scene.jnt_range[j], err_msg=name)
        # a position servo: gain kp on ctrl, bias -kp * q
        assert scene.actuator_gainprm[a, 0] > 0
        assert scene.actuator_biasprm[a, 1] == pytest.approx(-scene.actuator_gainprm[a, 0])
    np.testing.assert_array_equal(
        h.actuator_qpos_adr(scene), scene.jnt_qposadr[driven]
    )


@pytest.mark.parametrize(
    ("joint", "body", "axis", "sign"),
    [
        ("l_knee_y", "l_ankle", 0, -1),  # knee flexion: the foot goes back
        ("r_knee_y", "r_ankle", 0, -1),
        ("l_elbow_y", "l_wrist", 0, +1),  # elbow flexion: the hand comes forward
        ("r_elbow_y", "r_wrist", 0, +1),
        ("l_hip_y", "l_knee", 0, -1),  # positive hip y = extension: the knee goes back
        ("l_hip_x", "l_knee", 1, +1),  # left hip abduction
        ("r_hip_x", "r_knee", 1, +1),  # right hip adduction (same world direction)
        ("spine_y", "head", 0, +1),  # trunk flexion: bend forward
        ("l_ankle_y", "l_toe", 2, -1),  # plantarflexion: toes down
    ],
)
@pytest.mark.slow
def test_flexion_sign_conventions(
    scene: mujoco.MjModel, joint: str, body: str, axis: int, sign: int
) -> None:
    data = h.home_data(scene)
    before = data.xpos[scene.body(body).id].copy()
    data.qpos[scene.jnt_qposadr[_joint_id(scene, joint)]] = 0.5
    mujoco.mj_kinematics(scene, data)
    assert sign * (data.xpos[scene.body(body).id][axis] - before[axis]) > 0.02


def test_ranges_allow_everyday_motion(scene: mujoco.MjModel) -> None:
    def rng(name: str) -> np.ndarray:
        return np.degrees(scene.jnt_range[_joint_id(scene, name)])

    for side, out in (("l", 1), ("r", -1)):
        assert rng(f"{side}_knee_y")[0] == pytest.approx(0) and rng(f"{side}_knee_y")[1] >= 140
        assert rng(f"{side}_elbow_y")[0] == pytest.approx(0) and rng(f"{side}_elbow_y")[1] >= 140
        assert rng(f"{side}_hip_y")[0] <= -120 and rng(f"{side}_hip_y")[1] >= 30
        assert rng(f"{side}_shoulder_y")[0] <= -170  # arm forward and overhead
        assert out * rng(f"{side}_shoulder_x")[::out][-1] >= 170  # arm sideways and overhead
        assert rng(f"{side}_ankle_y")[0] <= -30 and rng(f"{side}_ankle_y")[1] >= 45


def test_mass_and_size(scene: mujoco.MjModel) -> None:
    assert 60.0 <= h.total_mass(scene) <= 80.0
    assert 1.60 <= h.standing_height(scene) <= 1.80
    data = h.home_data(scene)
    assert 0.85 <= data.xpos[h.body_ids(scene)[0], 2] <= 1.0


def test_feet_are_the_lowest_geoms_and_touch_the_ground(scene: mujoco.MjModel) -> None:
    data = h.home_data(scene)
    feet = h.foot_geom_ids(scene)
    assert set(feet) == {"left", "right"}
    foot_ids = np.concatenate([feet["left"], feet["right"]])
    assert len(feet["left"]) >= 2 and len(feet["right"]) >= 2
    low = {int(g): h.geom_z_range(scene, data, int(g))[0] for g in h.humanoid_geom_ids(scene)}
    lowest_foot = min(low[int(g)] for g in foot_ids)
    assert abs(lowest_foot) < 2e-3
    for side in feet.values():  # both feet, ankle and toe boxes, flat on the ground
        for g in side:
            assert abs(low[int(g)]) < 2e-3, scene.geom(int(g)).name
    others = [z for g, z in low.items() if g not in set(foot_ids.tolist())]
    assert min(others) > lowest_foot + 0.05


@pytest.mark.slow
def test_exclusions_make_full_self_collision_contact_free_at_rest() -> None:
    spec = mujoco.MjSpec.from_file(str(h.SCENE_XML))
    for geom in spec.geoms:
        if geom.name != "floor":
            geom.contype, geom.conaffinity = 1, 1
    model = spec.compile()
    data = h.home_data(model)
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    self_contacts = [
        (model.geom(int(c.geom1)).name, model.geom(int(c.geom2)).name)
        for c in data.contact[: data.ncon]
        if floor not in (c.geom1, c.geom2)
    ]
    assert self_contacts == []


@pytest.mark.slow
def test_noisy_control_is_stable_and_warning_free(scene: mujoco.MjModel) -> None:
    rng = np.random.default_rng(1234)
    data = h.home_data(scene)
    low, high = scene.actuator_ctrlrange.T
    steps_per_control = 10  # 30 Hz control at 300 Hz physics
    for step in range(round(2.0 / scene.opt.timestep)):
        if step % steps_per_control == 0:
            noise = rng.normal(0.0, 0.3, scene.nu)
            data.ctrl[:] = np.clip(h.home_ctrl(scene) + noise, low, high)
        mujoco.mj_step(scene, data)
        assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel)), data.time
    assert _no_warnings(data) == {}


def test_standing_under_home_control(scene: mujoco.MjModel) -> None:
    data = h.home_data(scene)
    data.ctrl[:] = h.home_ctrl(scene)
    pelvis = h.body_ids(scene)[0]
    for _ in range(round(0.5 / scene.opt.timestep)):
        mujoco.mj_step(scene, data)
    assert data.xpos[pelvis, 2] > 0.7
    # the servos hold the pose under gravity: no joint off by more than a few degrees
    err = np.abs(data.qpos[h.actuator_qpos_adr(scene)] - data.ctrl)
    assert np.degrees(err.max()) < 5.0
    assert data.ncon > 0 and _no_warnings(data) == {}
    feet = set(np.concatenate(list(h.foot_geom_ids(scene).values())).tolist())
    for c in data.contact[: data.ncon]:  # only the feet touch the ground
        assert {int(c.geom1), int(c.geom2)} & feet


def test_load_model_names_missing_file(monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    monkeypatch.setattr(h, "SCENE_XML", tmp_path / "nope.xml")
    with pytest.raises(FileNotFoundError, match="nope.xml"):
        h.load_model(scene=True)
