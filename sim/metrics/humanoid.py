"""Metrics on the retargeted humanoid: foot geoms, joint limits, IK residual.

Foot geoms: for each of the four foot geoms (ankle and toe boxes of both feet) and frame t,
  * height = the geom's lowest surface point (sim.humanoid.geom_z_range);
  * displacement = horizontal motion from t to t+1 of the geom's *material* point that is
    lowest at t (a box's lowest corner, edge or face centre, fixed in the geom frame). A foot
    rolling over its heel or toe edge has no displacement there; a sliding foot does. Using the
    geom centre instead would count rolling as skate.
"""

from __future__ import annotations

import mujoco
import numpy as np

from sim import humanoid

#: A local component of the down direction below this counts as zero when picking a box's
#: lowest point (a flat foot's lowest point is its face centre, not a corner chosen by round-off).
TIE_TOLERANCE = 1e-2


def lowest_point_local(model: mujoco.MjModel, geom_id: int, down_local: np.ndarray) -> np.ndarray:
    """The geom-frame point of the geom's surface lowest along `down_local` (unit, geom frame)."""
    size = model.geom_size[geom_id]
    gtype = model.geom_type[geom_id]
    sign = np.where(np.abs(down_local) < TIE_TOLERANCE, 0.0, np.sign(down_local))
    if gtype == mujoco.mjtGeom.mjGEOM_BOX:
        return sign * size
    if gtype == mujoco.mjtGeom.mjGEOM_SPHERE:
        return size[0] * down_local
    if gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return np.array([0.0, 0.0, sign[2] * size[1]]) + size[0] * down_local
    if gtype == mujoco.mjtGeom.mjGEOM_CYLINDER:
        radial = np.array([down_local[0], down_local[1], 0.0])
        n = np.linalg.norm(radial)
        return np.array([0.0, 0.0, sign[2] * size[1]]) + (size[0] * radial / n if n > TIE_TOLERANCE else 0.0)
    if gtype == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return size**2 * down_local / max(float(np.linalg.norm(size * down_local)), 1e-12)
    centre, half = model.geom_aabb[geom_id, :3], model.geom_aabb[geom_id, 3:]
    return centre + sign * half


def foot_geom_samples(model: mujoco.MjModel, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(displacements (T-1, 4), heights (T, 4), geom ids (4,)) of the foot geoms (module docstring)."""
    feet = humanoid.foot_geom_ids(model)
    geoms = np.concatenate([feet["left"], feet["right"]])
    data = mujoco.MjData(model)
    n = qpos.shape[0]
    height = np.empty((n, len(geoms)))
    centre = np.empty((n, len(geoms), 3))
    rot = np.empty((n, len(geoms), 3, 3))
    for t in range(n):
        data.qpos[:] = qpos[t]
        mujoco.mj_kinematics(model, data)
        for k, g in enumerate(geoms):
            height[t, k] = humanoid.geom_z_range(model, data, int(g))[0]
            centre[t, k] = data.geom_xpos[g]
            rot[t, k] = data.geom_xmat[g].reshape(3, 3)
    disp = np.zeros((max(n - 1, 0), len(geoms)))
    for t in range(n - 1):
        for k, g in enumerate(geoms):
            local = lowest_point_local(model, int(g), -rot[t, k][2])  # world -z in the geom frame
            now = centre[t, k] + rot[t, k] @ local
            nxt = centre[t + 1, k] + rot[t + 1, k] @ local
            disp[t, k] = np.linalg.norm((nxt - now)[:2])
    return disp, height, geoms


def limited_hinge_ids(model: mujoco.MjModel) -> np.ndarray:
    """Ids of the hinges that have a range, in qpos order."""
    hinges = humanoid.hinge_joint_ids(model)
    return hinges[model.jnt_limited[hinges].astype(bool)]


def limited_hinge_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """Names of `limited_hinge_ids`, in the same order."""
    return tuple(model.joint(int(j)).name for j in limited_hinge_ids(model))


def hinge_positions(model: mujoco.MjModel, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(hinge angles (T, H) rad, ranges (H, 2) rad) of the limited hinges."""
    hinges = limited_hinge_ids(model)
    return qpos[:, model.jnt_qposadr[hinges]], model.jnt_range[hinges].copy()


def joint_limit_violation(angles_rad: np.ndarray, ranges_rad: np.ndarray) -> tuple[float, float]:
    """(fraction of frames with any hinge beyond its range, mean excess in degrees).

    The mean excess is over the (frame, hinge) samples beyond range (0 when none is): how far,
    on average, a violating joint is past its limit.
    """
    angles_rad = np.asarray(angles_rad, dtype=np.float64)
    excess = np.maximum(ranges_rad[:, 0] - angles_rad, 0.0) + np.maximum(angles_rad - ranges_rad[:, 1], 0.0)
    beyond = excess > 0.0
    if angles_rad.shape[0] == 0:
        return 0.0, 0.0
    mean_deg = float(np.degrees(excess[beyond].mean())) if beyond.any() else 0.0
    return float(beyond.any(axis=1).mean()), mean_deg


def ik_residual_mm(body_pos_w: np.ndarray, targets_w: np.ndarray) -> float:
    """Mean distance (mm) between body origins (T, 21, 3) and their targets (T, 21, 3)."""
    return float(1e3 * np.linalg.norm(np.asarray(body_pos_w) - np.asarray(targets_w), axis=-1).mean())
