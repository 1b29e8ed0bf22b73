"""Toe articulation after IK: toes lie flat on the ground at push-off.

No target drives the toe hinges (the toe body origin, the ball of the foot, hangs from the
ankle body; the hinge only turns the toe box), so the IK leaves them at the posture's 0 and a
foot pitched toes-down at push-off pokes its toe box into the ground while it swings forward.
Here the toe hinge cancels the foot's world pitch, weighted by how close the ball is to the
ground: fully below `low_m`, not at all above `high_m`, linear between. Body origins, hence
the IK residual, do not change.
"""

from __future__ import annotations

import mujoco
import numpy as np


def flatten_toes(model: mujoco.MjModel, qpos: np.ndarray, low_m: float, high_m: float) -> np.ndarray:
    """Copy of qpos (T, nq) with the toe hinges set as in the module docstring."""
    if not high_m > low_m:
        raise ValueError(f"toe flattening needs high_m > low_m, got {low_m}, {high_m}")
    out = qpos.copy()
    data = mujoco.MjData(model)
    sides = []
    for side in ("l", "r"):
        joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{side}_toe_y")
        ankle = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{side}_ankle")
        toe = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{side}_toe")
        if min(joint, ankle, toe) < 0:
            raise ValueError(f"model lacks {side}_toe_y, {side}_ankle or {side}_toe")
        sides.append((int(model.jnt_qposadr[joint]), ankle, toe, model.jnt_range[joint].copy()))
    for t in range(qpos.shape[0]):
        data.qpos[:] = out[t]
        mujoco.mj_kinematics(model, data)
        for adr, ankle, toe, (lo, hi) in sides:
            forward = data.xmat[ankle].reshape(3, 3)[:, 0]
            pitch = np.arctan2(-forward[2], np.hypot(forward[0], forward[1]))  # positive = toes down
            weight = np.clip((high_m - data.xpos[toe, 2]) / (high_m - low_m), 0.0, 1.0)
            out[t, adr] = np.clip(-pitch * weight, lo, hi)
    return out
