"""From a source motion to canonical world motion, once, at the edge.

Steps, in order: resample the source's local rotations (slerp) and
translations (lerp) to the target rate, forward kinematics, pick the canonical
joints, source up axis -> Z up, source units -> metres, and put the feet on
the ground plane z = 0.

Ground: the ground height is the 5th percentile over frames of the lowest
canonical foot joint (ankles, toes). A percentile, not the minimum, so that a
single glitch frame does not lift the whole clip, and not a per-frame shift,
so that jumps and flight phases stay in the air. A toe the map estimates (a
foot without a toe joint or End Site, cosmo.data.toes) stays out of it: that
foot counts as its ankle lowered by a proportion of the shank.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from cosmo.data.errors import MotionDataError
from cosmo.data.fk import forward_kinematics
from cosmo.data.motion import SourceMotion
from cosmo.data.rotations import angle_between, quat_normalize, quat_slerp
from cosmo.data.skeletons import JOINT_INDEX, UNITS, SkeletonMap
from cosmo.data.toes import foot_heights, place_toes

TARGET_FPS = 30.0
GROUND_PERCENTILE = 5.0
#: Adult standing height used only to infer an unknown length unit.
REFERENCE_HEIGHT_M = 1.7

@dataclass(frozen=True)
class CanonicalMotion:
    """World motion on the canonical skeleton (Z up, metres, ground z = 0)."""

    positions: np.ndarray
    """(T, 21, 3) world joint positions, metres."""
    fps: float
    """Frames per second (the target rate)."""
    info: dict
    """How it was converted: map, unit, source fps, ground shift, etc. (JSON-able)."""


def snap_fps(fps: float) -> float:
    """Snap a rate read from a rounded frame time (0.0333333 -> 30) to the nearest integer."""
    nearest = round(fps)
    return float(nearest) if nearest > 0 and abs(fps - nearest) < 1e-3 * fps else float(fps)


def resample(motion: SourceMotion, target_fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Local rotations (slerp) and translations (lerp) at `target_fps`."""
    src_fps = snap_fps(motion.fps)
    n = motion.n_frames
    duration = (n - 1) / src_fps
    n_out = int(np.floor(duration * target_fps + 1e-6)) + 1
    t_src = np.arange(n_out) * (src_fps / target_fps)
    i0 = np.clip(np.floor(t_src + 1e-9).astype(np.int64), 0, n - 1)
    i1 = np.minimum(i0 + 1, n - 1)
    alpha = np.clip(t_src - i0, 0.0, 1.0)
    q0 = motion.local_quat_wxyz[i0]
    q1 = motion.local_quat_wxyz[i1]
    quat = quat_slerp(q0, q1, np.broadcast_to(alpha[:, None], q0.shape[:2]))
    a = alpha[:, None, None]
    pos = (1.0 - a) * motion.local_pos[i0] + a * motion.local_pos[i1]
    return quat_normalize(quat), pos


#: A leading frame whose pose jump to the next frame is this many times the
#: clip's median frame-to-frame change (and at least REST_FRAME_MIN_DEG) is a
#: prepended rest pose (the CMU BVH conversion starts every file with one).
REST_FRAME_RATIO = 20.0
REST_FRAME_MIN_DEG = 5.0


def leading_rest_frames(motion: SourceMotion) -> int:
    """1 if the first frame is a discontinuous rest pose, else 0."""
    q = motion.local_quat_wxyz[: min(motion.n_frames, 241)]
    if q.shape[0] < 4:
        return 0
    step = np.degrees(angle_between(q[1:], q[:-1]).mean(axis=1))
    typical = float(np.median(step[1:]))
    return int(step[0] > REST_FRAME_MIN_DEG and step[0] > REST_FRAME_RATIO * max(typical, 1e-3))


def y_up_to_z_up(p: np.ndarray) -> np.ndarray:
    """Rotate +90 deg about x: (x, y, z) -> (x, -z, y). Right-handed stays right-handed."""
    return np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)


def infer_unit(positions_src_z_up: np.ndarray, toes: dict[str, str] | None = None) -> float:
    """Metres per unit, chosen among UNITS so that the body height is closest to 1.7 m (log scale);
    `toes`: the map's synthesized toes (SkeletonMap.toes)."""
    head = positions_src_z_up[:, JOINT_INDEX["head"], 2]
    feet = foot_heights(positions_src_z_up, toes or {}).min(axis=1)
    height = float(np.median(head - feet))
    if not np.isfinite(height) or height <= 0:
        raise MotionDataError("cannot infer the length unit: the head is not above the feet; pass --unit")
    # head joint is ~0.9 of standing height
    return min(UNITS.values(), key=lambda u: abs(np.log(height * u / (0.9 * REFERENCE_HEIGHT_M))))


def canonicalize(
    motion: SourceMotion,
    skeleton_map: SkeletonMap,
    unit_m: float | None = None,
    target_fps: float = TARGET_FPS,
) -> CanonicalMotion:
    """Convert a source motion to canonical world motion.

    unit_m: metres per source unit, overriding the map's and the file's; when
    all are None the unit is inferred from the body height (reported in info).
    """
    skeleton_map.source_indices(motion.joint_names, motion.source_path)  # a clear error before any work
    dropped = leading_rest_frames(motion)
    if dropped:
        motion = replace(motion, local_quat_wxyz=motion.local_quat_wxyz[dropped:], local_pos=motion.local_pos[dropped:])
    if motion.n_frames < 2:
        raise MotionDataError(f"{motion.source_path}: needs at least 2 frames, has {motion.n_frames}")
    quat, pos = resample(motion, target_fps)
    world, world_quat = forward_kinematics(motion.parents, quat, pos)
    p = skeleton_map.canonical_positions(world, motion.joint_names, motion.source_path)
    toes = place_toes(p, world_quat, motion, skeleton_map)
    if skeleton_map.up == "y":
        p = y_up_to_z_up(p)
    unit_source = "override"
    if unit_m is None:
        unit_m, unit_source = skeleton_map.unit_m, f"map {skeleton_map.name}"
    if unit_m is None:
        unit_m, unit_source = motion.unit_m, "file"
    if unit_m is None:
        unit_m, unit_source = infer_unit(p, skeleton_map.toes), "inferred from body height"
    p = p * unit_m
    ground = float(np.percentile(foot_heights(p, skeleton_map.toes).min(axis=1), GROUND_PERCENTILE))
    p[..., 2] -= ground
    info = {
        "source": motion.source_path,
        "skeleton_map": skeleton_map.name,
        "unit_m": unit_m,
        "unit_source": unit_source,
        "up_axis": skeleton_map.up,
        "source_fps": snap_fps(motion.fps),
        "source_frames": motion.n_frames + dropped,
        "dropped_rest_frames": dropped,
        "ground_shift_m": -ground,
    }
    if toes:  # which toes were made from the foot, and how (cosmo.data.toes)
        info["synthesized_toes"] = {c: {k: v for k, v in t.items() if k != "length"} | {"length_m": round(t["length"] * unit_m, 4)}
                                    for c, t in toes.items()}
    return CanonicalMotion(positions=p, fps=float(target_fps), info=info)
