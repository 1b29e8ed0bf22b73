"""Kinematic plausibility metrics of docs/DESIGN.md, on sampled foot points (pure numpy).

A "foot point" is anything whose height and frame-to-frame horizontal displacement are known:
the ankle and toe joints of a clip, or the humanoid's foot geoms (sim.metrics.humanoid).

  * Foot skate (mm/frame): mean horizontal displacement between adjacent frames over every
    (foot point, frame pair) whose point is within `near_ground_m` (5 cm) of the ground in
    both frames; 0 when no point ever is. Optionally (`stance_speed_mps`) the pair must also be
    slower than a stance speed: the humanoid's foot geoms use that (sim.metrics.report).
  * Skating ratio: fraction of the T-1 frame pairs in which some foot point within 5 cm of the
    ground (both frames) moves horizontally faster than `speed_mps` (0.5 m/s).
  * Penetration (mm): mean over frames of max(0, -z_low - 5 mm), z_low the frame's lowest point
    (the depth beyond the 5 mm tolerance).
  * Float (mm): mean over frames of max(0, z_low - 5 mm) (the height beyond the tolerance); a
    run's flight phases count too (as PhysDiff), so compare methods on the same content.
"""

from __future__ import annotations

import numpy as np

from cosmo.data.skeletons import FOOT_JOINTS

NEAR_GROUND_M = 0.05
SKATE_SPEED_MPS = 0.5
HEIGHT_TOLERANCE_M = 0.005


def foot_skate(
    disp_xy_m: np.ndarray, height_m: np.ndarray, fps: float, near_ground_m: float = NEAR_GROUND_M,
    speed_mps: float = SKATE_SPEED_MPS, stance_speed_mps: float | None = None,
) -> tuple[float, float]:
    """(skate mm/frame, skating ratio) from displacements (T-1, P) and heights (T, P) of P points.

    `stance_speed_mps`: if given, a (point, frame pair) counts only when the point also moves
    slower than this (a foot in stance is low *and* slow, as cosmo.data.contacts labels it);
    None counts every low pair (docs/DESIGN.md's rule for joints)."""
    disp_xy_m = np.asarray(disp_xy_m, dtype=np.float64)
    height_m = np.asarray(height_m, dtype=np.float64)
    if height_m.shape[0] < 2:
        return 0.0, 0.0
    if disp_xy_m.shape != (height_m.shape[0] - 1, height_m.shape[1]):
        raise ValueError(f"displacements {disp_xy_m.shape} do not match heights {height_m.shape} (need T-1 rows)")
    low = height_m < near_ground_m
    near = low[:-1] & low[1:]
    if stance_speed_mps is not None:
        near &= disp_xy_m * fps < stance_speed_mps
    skate_mm = float(1e3 * disp_xy_m[near].mean()) if near.any() else 0.0
    fast = near & (disp_xy_m * fps > speed_mps)
    return skate_mm, float(fast.any(axis=1).mean())


def penetration_mm(lowest_z_m: np.ndarray, tolerance_m: float = HEIGHT_TOLERANCE_M) -> float:
    """Mean depth below z = 0 beyond `tolerance_m` of the per-frame lowest point (mm)."""
    return float(1e3 * np.maximum(-np.asarray(lowest_z_m) - tolerance_m, 0.0).mean())


def float_mm(lowest_z_m: np.ndarray, tolerance_m: float = HEIGHT_TOLERANCE_M) -> float:
    """Mean height above z = 0 beyond `tolerance_m` of the per-frame lowest point (mm)."""
    return float(1e3 * np.maximum(np.asarray(lowest_z_m) - tolerance_m, 0.0).mean())


def point_metrics(
    disp_xy_m: np.ndarray, height_m: np.ndarray, fps: float, near_ground_m: float = NEAR_GROUND_M,
    speed_mps: float = SKATE_SPEED_MPS, tolerance_m: float = HEIGHT_TOLERANCE_M,
    stance_speed_mps: float | None = None,
) -> dict[str, float]:
    """The four kinematic metrics from point displacements (T-1, P) and heights (T, P)."""
    skate, ratio = foot_skate(disp_xy_m, height_m, fps, near_ground_m, speed_mps, stance_speed_mps)
    lowest = np.asarray(height_m).min(axis=1)
    return {
        "skate_mm_per_frame": skate,
        "skating_ratio": ratio,
        "penetration_mm": penetration_mm(lowest, tolerance_m),
        "float_mm": float_mm(lowest, tolerance_m),
    }


def foot_joint_samples(positions_w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(displacements (T-1, 4), heights (T, 4)) of the ankle and toe joints of a clip (T, 21, 3)."""
    idx = np.array([j for pair in FOOT_JOINTS.values() for j in pair])
    feet = np.asarray(positions_w, dtype=np.float64)[:, idx]
    disp = np.linalg.norm(np.diff(feet[..., :2], axis=0), axis=-1)
    return disp, feet[..., 2]


def joint_metrics(positions_w: np.ndarray, fps: float, **thresholds: float) -> dict[str, float]:
    """The four metrics on a clip's foot joints; the lowest point of a frame is its lowest foot
    joint (ankle or toe), as a clip has no foot geometry."""
    disp, height = foot_joint_samples(positions_w)
    return point_metrics(disp, height, fps, **thresholds)
