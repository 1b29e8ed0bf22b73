"""Residual root force: the wrench the free root would need beyond what contacts can supply.

Why not mj_inverse with MuJoCo's contacts as they are: MuJoCo's soft contacts are
spring-dampers in inverse dynamics (force = impedance x (reference acceleration from
penetration and contact velocity - J qacc)). A retargeted foot resting exactly on z = 0
neither penetrates nor accelerates into the floor, so the contacts supply ~nothing and a
perfect walk "needs" its whole weight at the root (contact_model="mujoco" reports that number;
see the benchmark). Sinking the feet by an assumed depth would make the support depend on how
many box corners touch, not on the motion.

What is computed instead (contact_model="coulomb", the default), per frame t:
  1. tau = qfrc_inverse[:6] of mj_inverse(qpos, qvel, qacc) with every constraint disabled:
     the root wrench the motion needs (gravity + rate of momentum) when nothing touches it;
     qacc = d(qvel)/dt by central differences.
  2. Contact candidates: the 8 corners of every foot geom box within `contact_distance_m` of
     the ground (below it counts too). A corner slower than `static_speed_mps` horizontally can
     push with any force in its friction pyramid (4 edges, mu = the geom's sliding friction); a
     faster one slides, so it can push only along n - mu * v_t/|v_t| (kinetic friction opposes
     the slip): a foot skating on the ground costs root force, as it should.
  3. Non-negative least squares over the pyramid-edge magnitudes lambda >= 0:
        min || S (tau - sum_c J_c[:, :6]^T D_c lambda_c) ||^2,   S = diag(1/(m g) x3, 1/(m g 1m) x3)
     with J_c the translational Jacobian of corner c (mj_jac); the residual is the remainder.
Reported: mean over frames of |force| / (m g) and |torque| / (m g 1 m); the force is in the
world frame, the torque about the pelvis origin in the pelvis frame (MuJoCo's free joint dofs).
A floating clip gets 1 (its whole weight), a real walk little.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.optimize import nnls

from sim import humanoid

_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)


@dataclass(frozen=True)
class RootForceConfig:
    """Settings of the residual root force."""

    contact_model: str = "coulomb"
    """"coulomb": best contact forces at the foot corners (module docstring); "mujoco": mj_inverse
    with MuJoCo's soft contacts at the pose as is (qfrc_inverse[:6] directly)."""
    contact_distance_m: float = 0.01
    """A foot-box corner closer to the ground than this (or below it) may carry contact force (m)."""
    static_speed_mps: float = 0.3
    """A contact corner slower than this (horizontal, m/s) sticks (full friction pyramid); a
    faster one slides (kinetic friction only)."""

    def __post_init__(self) -> None:
        if self.contact_model not in ("coulomb", "mujoco"):
            raise ValueError(f"contact_model must be 'coulomb' or 'mujoco', got {self.contact_model!r}")
        if self.contact_distance_m < 0 or self.static_speed_mps < 0:
            raise ValueError("contact_distance_m and static_speed_mps must be >= 0")


def qacc_from_qvel(qvel: np.ndarray, dt_s: float) -> np.ndarray:
    """(T, nv) accelerations by central differences of qvel (one-sided at the ends)."""
    if qvel.shape[0] < 2:
        return np.zeros_like(qvel)
    return np.gradient(qvel, dt_s, axis=0)


def _box_geoms(model: mujoco.MjModel) -> np.ndarray:
    feet = humanoid.foot_geom_ids(model)
    geoms = np.concatenate([feet["left"], feet["right"]])
    not_box = [int(g) for g in geoms if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX]
    if not_box:
        raise ValueError(f"residual root force expects box foot geoms; geoms {not_box} are not boxes")
    return geoms


def _contact_generators(model, data, geoms, contact_distance_m, static_speed_mps):
    """(6, K) root-space generalised forces of the K friction-cone generators of all candidates."""
    cols = []
    jacp = np.zeros((3, model.nv))
    vel = np.zeros(6)
    up = np.array([0.0, 0.0, 1.0])
    for g in geoms:
        rot = data.geom_xmat[g].reshape(3, 3)
        centre = data.geom_xpos[g]
        corners = centre + (_CORNERS * model.geom_size[g]) @ rot.T
        near = corners[:, 2] < contact_distance_m
        if not near.any():
            continue
        mu = float(model.geom_friction[g, 0])
        body = int(model.geom_bodyid[g])
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_GEOM, int(g), vel, 0)  # world frame: ang, lin
        for p in corners[near]:
            v = vel[3:] + np.cross(vel[:3], p - centre)
            v_t = np.array([v[0], v[1], 0.0])
            speed = float(np.linalg.norm(v_t))
            if speed < static_speed_mps:
                dirs = [up + mu * e for e in (np.array([1.0, 0, 0]), np.array([-1.0, 0, 0]),
                                              np.array([0, 1.0, 0]), np.array([0, -1.0, 0]))]
            else:
                dirs = [up - mu * v_t / speed]
            mujoco.mj_jac(model, data, jacp, None, p, body)
            root = jacp[:, :6].T  # (6, 3): contact force -> root generalised force
            cols.extend(root @ d for d in dirs)
    return np.array(cols).T if cols else np.zeros((6, 0))


def residual_root_wrench(
    model: mujoco.MjModel, qpos: np.ndarray, qvel: np.ndarray, fps: float, config: RootForceConfig = RootForceConfig()
) -> np.ndarray:
    """(T, 6) root wrench beyond contacts per frame: force (N, world), torque (N m, pelvis frame)."""
    if qpos.shape[0] != qvel.shape[0] or qpos.shape[1] != model.nq or qvel.shape[1] != model.nv:
        raise ValueError(f"qpos {qpos.shape} / qvel {qvel.shape} do not fit the model (nq={model.nq}, nv={model.nv})")
    qacc = qacc_from_qvel(qvel, 1.0 / fps)
    m = copy.copy(model)  # a full mjModel copy: the caller's flags stay untouched
    if config.contact_model == "coulomb":
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    else:
        m.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    data = mujoco.MjData(m)
    weight = humanoid.total_mass(model) * float(np.linalg.norm(model.opt.gravity))
    geoms = _box_geoms(m) if config.contact_model == "coulomb" else None
    out = np.empty((qpos.shape[0], 6))
    for t in range(qpos.shape[0]):
        data.qpos[:], data.qvel[:], data.qacc[:] = qpos[t], qvel[t], qacc[t]
        mujoco.mj_inverse(m, data)
        tau = data.qfrc_inverse[:6].copy()
        if config.contact_model == "coulomb":
            gen = _contact_generators(m, data, geoms, config.contact_distance_m, config.static_speed_mps)
            if gen.shape[1]:
                lam, _ = nnls(gen / weight, tau / weight)  # S = 1/(m g): torque rows per m g x 1 m
                tau = tau - gen @ lam
        out[t] = tau
    return out


def root_force_ratios(wrench: np.ndarray, model: mujoco.MjModel) -> tuple[float, float]:
    """(mean |force| / (m g), mean |torque| / (m g 1 m)) of per-frame root wrenches (T, 6)."""
    weight = humanoid.total_mass(model) * float(np.linalg.norm(model.opt.gravity))
    force = np.linalg.norm(wrench[:, :3], axis=1) / weight
    torque = np.linalg.norm(wrench[:, 3:], axis=1) / weight
    return float(force.mean()), float(torque.mean())
