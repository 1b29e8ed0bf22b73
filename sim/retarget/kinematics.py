"""Forward kinematics of the humanoid over whole trajectories."""

from __future__ import annotations

import mujoco
import numpy as np

from sim import humanoid


def body_positions(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """(T, 21, 3) world positions of the canonical body origins for each qpos row (m)."""
    data = mujoco.MjData(model)
    ids = humanoid.body_ids(model)
    out = np.empty((qpos.shape[0], len(ids), 3))
    for t, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        out[t] = data.xpos[ids]
    return out


def rest_body_positions(model: mujoco.MjModel) -> np.ndarray:
    """(21, 3) canonical body origins in the home pose (m)."""
    return humanoid.home_data(model).xpos[humanoid.body_ids(model)].copy()


def foot_lowest_z(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """(T, 2) lowest world z of the left and right foot geoms per frame (m)."""
    data = mujoco.MjData(model)
    feet = humanoid.foot_geom_ids(model)
    out = np.empty((qpos.shape[0], 2))
    for t, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        for s, side in enumerate(("left", "right")):
            out[t, s] = min(humanoid.geom_z_range(model, data, int(g))[0] for g in feet[side])
    return out
