"""What the tracking environment reads of a MuJoCo state: canonical body poses and velocities.

`BodyState` holds one state's 21 canonical bodies (world frame); `read_body_state` fills it from
an `MjData` whose kinematics, com positions and com velocities are current (`refresh_kinematics`).
Body linear velocities are those of the body origins (the joint centres), from MuJoCo's cvel,
which is given at the subtree centre of mass of the body's root: v_origin = v_c + w x (p - c).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class BodyState:
    """The 21 canonical bodies of one humanoid state, world frame (Z up, m, rad)."""

    pos_w: np.ndarray
    """(21, 3) body origins (m)."""
    quat_w: np.ndarray
    """(21, 4) body rotations, wxyz."""
    mat_w: np.ndarray
    """(21, 3, 3) body rotation matrices (columns: the body's x, y, z axes in world)."""
    linvel_w: np.ndarray
    """(21, 3) linear velocities of the body origins (m/s)."""
    angvel_w: np.ndarray
    """(21, 3) angular velocities (rad/s)."""
    com_w: np.ndarray
    """(3,) whole-body centre of mass (m)."""
    hinge_vel: np.ndarray
    """(48,) hinge velocities (rad/s), qvel order."""


def refresh_kinematics(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Bring positions, com positions and com velocities in line with data.qpos / data.qvel
    (what mj_step leaves one substep stale); no collision or constraint solve."""
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    mujoco.mj_comVel(model, data)


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (N, 3) arrays (np.cross without its axis handling, which costs
    more than the product itself at this size)."""
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    out = np.empty_like(a)
    out[:, 0] = a1 * b2 - a2 * b1
    out[:, 1] = a2 * b0 - a0 * b2
    out[:, 2] = a0 * b1 - a1 * b0
    return out


def read_body_state(
    model: mujoco.MjModel, data: mujoco.MjData, body_ids: np.ndarray, root_body: int, hinge_dofs: np.ndarray
) -> BodyState:
    """The canonical bodies' state from `data` (kinematics must be current)."""
    pos = data.xpos[body_ids].copy()
    cvel = data.cvel[body_ids]
    centre = data.subtree_com[model.body_rootid[body_ids]]
    angvel = cvel[:, :3].copy()
    linvel = cvel[:, 3:] + cross3(angvel, pos - centre)
    return BodyState(
        pos_w=pos,
        quat_w=data.xquat[body_ids].copy(),
        mat_w=data.xmat[body_ids].reshape(-1, 3, 3).copy(),
        linvel_w=linvel,
        angvel_w=angvel,
        com_w=data.subtree_com[root_body].copy(),
        hinge_vel=data.qvel[hinge_dofs].copy(),
    )
