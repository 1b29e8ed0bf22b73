"""Toe articulation after IK: toes lie flat on the ground at push-off (optionally easing back after lift-off).

No target drives the toe hinges (the toe body origin, the ball of the foot, hangs from the
ankle body; the hinge only turns the toe box), so the IK leaves them at the posture's 0 and a
foot pitched toes-down at push-off pokes its toe box into the ground while it swings forward.
Here the toe hinge cancels the foot's world pitch, weighted by how close the ball is to the
ground: fully below `low_m`, not at all above `high_m`, linear between.

That weight falls from 1 to 0 within a frame or two as the ball leaves the ground at lift-off,
while the foot is still steeply pitched, so the flat-toe angle (up to 60-70 deg of dorsiflexion)
snaps back to 0 at 15-27 rad/s on real walks: an artefact of the weighting, which the tracking reward's
velocity term would ask a policy to follow. With a finite `release_rate_rad_s` (RetargetConfig's
toe_release_rate_rad_s; None by default, see its docstring) the toe may move back toward its
flat-toe angle at most at that rate, and follows it at once wherever the flat-toe angle asks
for more bend in the same direction (a toe on the ground is always flat). Body origins, hence the
IK residual, do not change.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np


def release_limited(angle_rad: np.ndarray, max_step_rad: float) -> np.ndarray:
    """(T,) copy of a toe-angle trajectory that moves toward `angle_rad` at most `max_step_rad` per
    frame, except that it takes `angle_rad` at once where that bends further than the last
    frame in the same direction (never less bend than asked for while bending)."""
    out = np.asarray(angle_rad, dtype=np.float64).copy()
    if not math.isfinite(max_step_rad):
        return out
    for t in range(1, len(out)):
        prev, want = out[t - 1], out[t]
        if want * prev >= 0 and abs(want) >= abs(prev):
            continue  # more bend in the same direction (or from 0): follow at once
        out[t] = prev + np.clip(want - prev, -max_step_rad, max_step_rad)
    return out


def flatten_toes(
    model: mujoco.MjModel, qpos: np.ndarray, low_m: float, high_m: float,
    release_rate_rad_s: float | None = None, fps: float = 30.0,
) -> np.ndarray:
    """Copy of qpos (T, nq) with the toe hinges set as in the module docstring; `fps` converts
    `release_rate_rad_s` (None: no limit) into a per-frame step."""
    if not high_m > low_m:
        raise ValueError(f"toe flattening needs high_m > low_m, got {low_m}, {high_m}")
    if (release_rate_rad_s is not None and not release_rate_rad_s > 0) or not fps > 0:
        raise ValueError(f"toe flattening needs release_rate_rad_s > 0 (or None) and fps > 0, got {release_rate_rad_s}, {fps}")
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
    if release_rate_rad_s is not None:
        for adr, *_ in sides:
            out[:, adr] = release_limited(out[:, adr], release_rate_rad_s / fps)
    return out
