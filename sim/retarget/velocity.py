"""Generalised velocities of a qpos trajectory (finite differences on the configuration manifold)."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.signal import savgol_filter

from sim.retarget.config import RetargetConfig


def qpos_differences(model: mujoco.MjModel, qpos: np.ndarray, dt_s: float) -> np.ndarray:
    """(T-1, nv) velocity between consecutive frames, mj_differentiatePos(q[t], q[t+1]) / dt."""
    out = np.empty((qpos.shape[0] - 1, model.nv))
    for t in range(qpos.shape[0] - 1):
        mujoco.mj_differentiatePos(model, out[t], dt_s, qpos[t], qpos[t + 1])
    return out


def qvel_from_qpos(model: mujoco.MjModel, qpos: np.ndarray, dt_s: float, window: int = 5, order: int = 2) -> np.ndarray:
    """(T, nv) qvel: central differences (one-sided at the ends), then Savitzky-Golay smoothing.

    The free joint's angular part is in the root body frame (MuJoCo's convention), as
    mj_differentiatePos returns it. `window` <= 1 (or a clip shorter than the window) skips
    the smoothing.
    """
    n = qpos.shape[0]
    if n < 2:
        return np.zeros((n, model.nv))
    diff = qpos_differences(model, qpos, dt_s)
    qvel = np.empty((n, model.nv))
    qvel[0], qvel[-1] = diff[0], diff[-1]
    qvel[1:-1] = 0.5 * (diff[:-1] + diff[1:])
    if window > 1 and n >= window:
        qvel = savgol_filter(qvel, window, order, axis=0, mode="interp")
    return qvel


def clip_qvel(model: mujoco.MjModel, qpos: np.ndarray, fps: float) -> np.ndarray:
    """(T, nv) a simulated trajectory's qvel by the clip format's convention for every retargeted clip:
    smoothed finite differences of its qpos at the clip's frame rate (qvel_from_qpos with RetargetConfig's
    smoothing). Not the simulator's instantaneous qvel at each frame: that carries the contact impacts and
    servo chatter inside a control step, which a clip at its frame rate cannot show, and a tracker that
    follows the clip (its PD targets led by the reference's velocity) or the root-force metric (its
    accelerations differenced from it) would read that chatter as the motion's."""
    config = RetargetConfig()
    return qvel_from_qpos(model, qpos, 1.0 / fps, config.qvel_smooth_window, config.qvel_smooth_order)
