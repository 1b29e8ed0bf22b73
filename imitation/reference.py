"""The reference motion: a retargeted clip's qpos/qvel, with every per-frame quantity the reward,
the observation and the metrics read precomputed once by MuJoCo kinematics."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from cosmo.data.clip import Clip
from imitation.errors import ImitationError
from imitation.kinematics import BodyState, read_body_state, refresh_kinematics
from imitation.reward import local_rotations


@dataclass(frozen=True)
class ReferenceMotion:
    """Per-frame reference arrays (T frames, 21 canonical bodies, world frame)."""

    fps: float
    qpos: np.ndarray
    """(T, nq) humanoid trajectory."""
    qvel: np.ndarray
    """(T, nv)."""
    ctrl: np.ndarray
    """(T, nu) the hinge angles each actuator targets (qpos at the actuators' joints, rad)."""
    pos_w: np.ndarray
    """(T, 21, 3) body origins (m)."""
    quat_w: np.ndarray
    """(T, 21, 4) body rotations, wxyz."""
    mat_w: np.ndarray
    """(T, 21, 3, 3) body rotation matrices."""
    local_quat: np.ndarray
    """(T, 21, 4) body rotations relative to their parents (the root's: world)."""
    linvel_w: np.ndarray
    """(T, 21, 3) body origin velocities (m/s)."""
    angvel_w: np.ndarray
    """(T, 21, 3) body angular velocities (rad/s)."""
    com_w: np.ndarray
    """(T, 3) whole-body centre of mass (m)."""
    hinge_vel: np.ndarray
    """(T, 48) hinge velocities (rad/s)."""

    @property
    def n_frames(self) -> int:
        return int(self.qpos.shape[0])

    def state(self, t: int) -> BodyState:
        return BodyState(
            pos_w=self.pos_w[t],
            quat_w=self.quat_w[t],
            mat_w=self.mat_w[t],
            linvel_w=self.linvel_w[t],
            angvel_w=self.angvel_w[t],
            com_w=self.com_w[t],
            hinge_vel=self.hinge_vel[t],
        )


def reference_from_clip(
    clip: Clip,
    model: mujoco.MjModel,
    body_ids: np.ndarray,
    parents: np.ndarray,
    hinge_dofs: np.ndarray,
    actuator_qpos_adr: np.ndarray,
) -> ReferenceMotion:
    """Precompute the reference of a clip that carries qpos/qvel for this model."""
    if clip.qpos is None or clip.qvel is None:
        raise ImitationError("the clip has no qpos/qvel: retarget it first (sim.retarget.retarget_clip)")
    if clip.qpos.shape[1] != model.nq or clip.qvel.shape[1] != model.nv:
        raise ImitationError(
            f"the clip's qpos/qvel have {clip.qpos.shape[1]}/{clip.qvel.shape[1]} columns, the humanoid "
            f"needs nq={model.nq}/nv={model.nv}: retarget the clip onto this model again"
        )
    data = mujoco.MjData(model)
    states = []
    for q, v in zip(clip.qpos, clip.qvel):
        data.qpos[:] = q
        data.qvel[:] = v
        refresh_kinematics(model, data)
        states.append(read_body_state(model, data, body_ids, int(body_ids[0]), hinge_dofs))
    quat = np.stack([s.quat_w for s in states])
    return ReferenceMotion(
        fps=float(clip.fps),
        qpos=np.asarray(clip.qpos, dtype=np.float64),
        qvel=np.asarray(clip.qvel, dtype=np.float64),
        ctrl=np.asarray(clip.qpos, dtype=np.float64)[:, actuator_qpos_adr],
        pos_w=np.stack([s.pos_w for s in states]),
        quat_w=quat,
        mat_w=np.stack([s.mat_w for s in states]),
        local_quat=local_rotations(quat, parents),
        linvel_w=np.stack([s.linvel_w for s in states]),
        angvel_w=np.stack([s.angvel_w for s in states]),
        com_w=np.stack([s.com_w for s in states]),
        hinge_vel=np.stack([s.hinge_vel for s in states]),
    )
