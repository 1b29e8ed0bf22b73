"""What the tracking environment reads of a MuJoCo state: canonical body poses and velocities.

`BodyState` holds the 21 canonical bodies of one state, or of a batch of states (a leading batch
dimension on every field); `read_body_states` fills it from `MjData`s whose kinematics, com
positions and com velocities are current (`refresh_kinematics`), `read_body_state` from one.
Body linear velocities are those of the body origins (the joint centres), from MuJoCo's cvel,
which is given at the subtree centre of mass of the body's root: v_origin = v_c + w x (p - c).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import mujoco
import numpy as np


@dataclass(frozen=True)
class BodyState:
    """The 21 canonical bodies of one humanoid state, world frame (Z up, m, rad). The shapes are
    one state's; a batch of B states has (B, ...) on every field."""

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
    """Row-wise cross product of (..., 3) arrays of one shape (np.cross without its axis handling,
    which costs more than the product itself at this size)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty_like(a)
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def read_body_states(
    model: mujoco.MjModel, datas: list[mujoco.MjData], body_ids: np.ndarray, root_body: int, hinge_dofs: np.ndarray
) -> BodyState:
    """The canonical bodies' states of every `MjData` in `datas` (one model; kinematics current),
    as one BodyState with a leading batch dimension len(datas)."""
    centre_ids = model.body_rootid[body_ids]
    # whole arrays stacked (np.array: cheaper than np.stack for a short list), then one gather for the batch
    xpos = np.array([d.xpos for d in datas])
    cvel = np.array([d.cvel for d in datas])[:, body_ids]
    subtree_com = np.array([d.subtree_com for d in datas])
    pos = xpos[:, body_ids]
    angvel = cvel[..., :3]
    linvel = cvel[..., 3:] + cross3(angvel, pos - subtree_com[:, centre_ids])
    return BodyState(
        pos_w=pos,
        quat_w=np.array([d.xquat for d in datas])[:, body_ids],
        mat_w=np.array([d.xmat for d in datas])[:, body_ids].reshape(len(datas), -1, 3, 3),
        linvel_w=linvel,
        angvel_w=angvel,
        com_w=subtree_com[:, root_body],
        hinge_vel=np.array([d.qvel for d in datas])[:, hinge_dofs],
    )


def body_state_at(states: BodyState, i: int) -> BodyState:
    """State `i` of a batch (views into the batch's arrays)."""
    return BodyState(*(getattr(states, f.name)[i] for f in fields(BodyState)))


def read_body_state(
    model: mujoco.MjModel, data: mujoco.MjData, body_ids: np.ndarray, root_body: int, hinge_dofs: np.ndarray
) -> BodyState:
    """The canonical bodies' state from `data` (kinematics must be current)."""
    return body_state_at(read_body_states(model, [data], body_ids, root_body, hinge_dofs), 0)
