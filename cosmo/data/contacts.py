"""Foot-contact labels from joint positions.

A foot (left or right) is in contact in a frame when either of its joints
(ankle, toe) is both
  - low: within HEIGHT_MARGIN_M of that joint's own planted height (its 5th
    percentile height over the clip: the ankle of a planted foot sits ~8 cm up,
    the toe ~0-3 cm), and
  - slow: its 3-D speed (central differences) below SPEED_MPS.
The thresholds match docs/DESIGN.md's skate definitions (5 cm, 0.5 m/s).
"""

from __future__ import annotations

import numpy as np

from cosmo.data.skeletons import FOOT_JOINTS

HEIGHT_MARGIN_M = 0.05
SPEED_MPS = 0.5


def joint_speed(positions: np.ndarray, fps: float) -> np.ndarray:
    """(T, J) speed in m/s by central differences (one-sided at the ends)."""
    if positions.shape[0] < 2:
        return np.zeros(positions.shape[:2])
    vel = np.gradient(positions, 1.0 / fps, axis=0)
    return np.linalg.norm(vel, axis=-1)


def planted_heights(positions: np.ndarray) -> np.ndarray:
    """(2, 2) each foot joint's planted height (m): its 5th-percentile z over the clip; rows left,
    right, columns as FOOT_JOINTS lists them (ankle, toe)."""
    return np.array([[float(np.percentile(positions[:, j, 2], 5.0)) for j in joints] for joints in FOOT_JOINTS.values()])


def foot_contacts(
    positions: np.ndarray,
    fps: float,
    height_margin_m: float = HEIGHT_MARGIN_M,
    speed_mps: float = SPEED_MPS,
    planted_z: np.ndarray | None = None,
) -> np.ndarray:
    """(T, 2) bool: left, right foot contact. `planted_z` (2, 2): the planted heights to measure
    "low" from (planted_heights' layout), default the clip's own: a clip-wide percentile, so a
    change anywhere in the clip can move every frame's labels (imitation.generate
    pins them at the first composition it judges)."""
    speed = joint_speed(positions, fps)
    planted = planted_heights(positions) if planted_z is None else np.asarray(planted_z, dtype=np.float64)
    if planted.shape != (2, 2) or not np.all(np.isfinite(planted)):
        raise ValueError(f"planted_z must be (2, 2) finite heights (left, right x ankle, toe), got {planted.tolist()}")
    out = np.zeros((positions.shape[0], 2), dtype=bool)
    for side, joints in enumerate(FOOT_JOINTS.values()):
        for k, j in enumerate(joints):
            z = positions[:, j, 2]
            out[:, side] |= (z < planted[side, k] + height_margin_m) & (speed[:, j] < speed_mps)
    return out
