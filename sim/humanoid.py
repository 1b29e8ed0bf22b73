"""The COSMO-Phys MuJoCo humanoid: where its files lie, how to load it, and its name maps.

The model (``assets/humanoid.xml``) has one body per canonical joint, named like the joint, with
the body origin at the joint centre; ``assets/scene.xml`` adds the ground plane at z = 0.
Hinges are named ``<body>_<axis>`` and every hinge has one position actuator of the same name.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from cosmo.data.skeletons import CANONICAL_JOINTS
from cosmo.data.skeletons import CANONICAL_PARENTS as _CANONICAL_PARENTS

ASSETS_DIR: Path = Path(__file__).resolve().parent.parent / "assets"
HUMANOID_XML: Path = ASSETS_DIR / "humanoid.xml"
SCENE_XML: Path = ASSETS_DIR / "scene.xml"

HOME_KEY = "home"
ROOT_JOINT = "root"

#: The humanoid's bodies are the canonical joints of docs/DESIGN.md, in canonical order.
CANONICAL_BODIES: tuple[str, ...] = CANONICAL_JOINTS
CANONICAL_PARENTS: tuple[int, ...] = tuple(int(p) for p in _CANONICAL_PARENTS)

FOOT_BODIES: dict[str, tuple[str, str]] = {
    "left": ("l_ankle", "l_toe"),
    "right": ("r_ankle", "r_toe"),
}


def load_model(scene: bool = True) -> mujoco.MjModel:
    """Compile the humanoid, on the ground plane (``scene=True``) or alone."""
    path = SCENE_XML if scene else HUMANOID_XML
    if not path.is_file():
        raise FileNotFoundError(f"humanoid model file not found: {path}")
    return mujoco.MjModel.from_xml_path(str(path))


def body_ids(model: mujoco.MjModel) -> np.ndarray:
    """Body ids of the 21 canonical joints, in canonical order."""
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) for name in CANONICAL_BODIES]
    missing = [name for name, i in zip(CANONICAL_BODIES, ids) if i < 0]
    if missing:
        raise ValueError(f"model lacks canonical bodies: {', '.join(missing)}")
    return np.asarray(ids, dtype=np.int64)


def hinge_joint_ids(model: mujoco.MjModel) -> np.ndarray:
    """Ids of all hinge joints, in model (= qpos) order."""
    return np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE).astype(np.int64)


def hinge_joint_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """Names of all hinge joints, in model (= qpos) order."""
    return tuple(model.joint(int(j)).name for j in hinge_joint_ids(model))


def actuated_joint_ids(model: mujoco.MjModel) -> np.ndarray:
    """For each actuator (in actuator order), the id of the joint it drives."""
    if np.any(model.actuator_trntype != mujoco.mjtTrn.mjTRN_JOINT):
        raise ValueError("every actuator of the humanoid must drive a joint")
    return model.actuator_trnid[:, 0].astype(np.int64)


def actuator_qpos_adr(model: mujoco.MjModel) -> np.ndarray:
    """For each actuator, the qpos address of its joint (``ctrl[i]`` targets ``qpos[adr[i]]``)."""
    return model.jnt_qposadr[actuated_joint_ids(model)].astype(np.int64)


def actuator_qvel_adr(model: mujoco.MjModel) -> np.ndarray:
    """For each actuator, the qvel (dof) address of its joint."""
    return model.jnt_dofadr[actuated_joint_ids(model)].astype(np.int64)


def _home_key_id(model: mujoco.MjModel) -> int:
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, HOME_KEY)
    if key < 0:
        raise ValueError(f"model has no keyframe named {HOME_KEY!r}")
    return key


def home_qpos(model: mujoco.MjModel) -> np.ndarray:
    """The standing ``home`` pose (copy of the keyframe's qpos)."""
    return model.key_qpos[_home_key_id(model)].copy()


def home_ctrl(model: mujoco.MjModel) -> np.ndarray:
    """The actuator targets that hold the ``home`` pose (copy of the keyframe's ctrl)."""
    return model.key_ctrl[_home_key_id(model)].copy()


def home_data(model: mujoco.MjModel) -> mujoco.MjData:
    """Fresh data reset to the ``home`` keyframe, with kinematics computed."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, _home_key_id(model))
    mujoco.mj_forward(model, data)
    return data


def total_mass(model: mujoco.MjModel) -> float:
    """Mass of the humanoid (every body but the world), kg."""
    return float(np.sum(model.body_mass[1:]))


def humanoid_geom_ids(model: mujoco.MjModel) -> np.ndarray:
    """Geoms attached to the humanoid's bodies (not the world's floor, props, ...)."""
    return np.flatnonzero(model.geom_bodyid > 0).astype(np.int64)


def geom_z_range(model: mujoco.MjModel, data: mujoco.MjData, geom_id: int) -> tuple[float, float]:
    """Lowest and highest world z of a geom's surface at the current kinematics."""
    rot_z = data.geom_xmat[geom_id].reshape(3, 3)[2]  # world z row of the geom rotation
    size = model.geom_size[geom_id]
    centre = float(data.geom_xpos[geom_id, 2])
    gtype = model.geom_type[geom_id]
    if gtype == mujoco.mjtGeom.mjGEOM_SPHERE:
        half = size[0]
    elif gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
        half = abs(rot_z[2]) * size[1] + size[0]
    elif gtype == mujoco.mjtGeom.mjGEOM_CYLINDER:
        half = abs(rot_z[2]) * size[1] + size[0] * np.sqrt(max(0.0, 1.0 - rot_z[2] ** 2))
    elif gtype == mujoco.mjtGeom.mjGEOM_BOX:
        half = float(np.abs(rot_z) @ size)
    elif gtype == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        half = float(np.linalg.norm(rot_z * size))
    elif gtype == mujoco.mjtGeom.mjGEOM_PLANE:
        raise ValueError(f"geom {geom_id} is a plane: it has no finite z range")
    else:  # meshes and the rest: the geom's local bounding box, rotated
        box_centre, box_half = model.geom_aabb[geom_id, :3], model.geom_aabb[geom_id, 3:]
        centre += float(rot_z @ box_centre)
        half = float(np.abs(rot_z) @ box_half)
    return centre - float(half), centre + float(half)


def standing_height(model: mujoco.MjModel) -> float:
    """Top of the head geoms minus the lowest humanoid geom point, in the ``home`` pose (m)."""
    data = home_data(model)
    head = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "head")
    ranges = {int(g): geom_z_range(model, data, int(g)) for g in humanoid_geom_ids(model)}
    top = max(hi for g, (_, hi) in ranges.items() if model.geom_bodyid[g] == head)
    bottom = min(lo for lo, _ in ranges.values())
    return top - bottom


def foot_geom_ids(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Geoms of the ankle and toe bodies, per side: ``{"left": ids, "right": ids}``."""
    result: dict[str, np.ndarray] = {}
    for side, names in FOOT_BODIES.items():
        bodies = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in names]
        if min(bodies) < 0:
            raise ValueError(f"model lacks foot bodies {names}")
        result[side] = np.flatnonzero(np.isin(model.geom_bodyid, bodies)).astype(np.int64)
    return result
