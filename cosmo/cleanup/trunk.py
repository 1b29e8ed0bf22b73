"""The transitions' trunk interpolated between the pieces either side, pure numpy.

The global network predicts every joint's position independently, with an error of 30-35 mm on
each trunk joint about the pelvis (held-out 30-frame gaps of the bank's walks). On the trunk's
short segments (pelvis-spine-chest-neck-head, 10-20 cm each) that error is a direction error of
tens of degrees: mid-gap, the neck-to-head segment leans 30 deg from vertical against 12 deg in
the recorded motion, and the head and chest of a generated transition bend (up to 70 deg) and
straighten again within one second. A simulated humanoid cannot follow
that without falling, and a trunk changes little across one second of walking: here each trunk
segment's direction, in the frame of the pelvis' heading (from the hips), is interpolated along
the transition (spherical, smootherstep weights) from the frame before it to the frame after it.
The pelvis, the legs and the network's arm motion are kept: everything that hangs from the chest
outside the trunk (clavicles and arms) moves with the chest. Each frame's bone lengths are kept.
"""

from __future__ import annotations

import numpy as np

from cosmo.cleanup.foot_lock import unit
from cosmo.cleanup.warp import smootherstep, transition_spans
from cosmo.data.skeletons import CANONICAL_PARENTS, JOINT_INDEX
from cosmo.models.features import rot_z

#: The trunk's joints in chain order, each the child of the one before (the pelvis first).
TRUNK = tuple(JOINT_INDEX[n] for n in ("pelvis", "spine", "chest", "neck", "head"))
_CHEST = JOINT_INDEX["chest"]
_LH, _RH = JOINT_INDEX["l_hip"], JOINT_INDEX["r_hip"]
assert all(CANONICAL_PARENTS[c] == p for p, c in zip(TRUNK[:-1], TRUNK[1:]))


def _hanging_from_chest() -> np.ndarray:
    """Joints below the chest that are not trunk joints (the clavicles and the arms)."""
    below = set()
    for j in range(len(CANONICAL_PARENTS)):
        k = j
        while k >= 0 and k != _CHEST:
            k = int(CANONICAL_PARENTS[k])
        if k == _CHEST and j != _CHEST and j not in TRUNK:
            below.add(j)
    return np.array(sorted(below), dtype=np.int64)


ARMS = _hanging_from_chest()


def hip_heading(positions: np.ndarray) -> np.ndarray:
    """(...,) yaw of the pelvis' forward direction (radians, 0 = +x), from the hips alone (the
    trunk's own joints are what is being corrected)."""
    left = positions[..., _LH, :] - positions[..., _RH, :]
    return np.arctan2(-left[..., 0], left[..., 1])


def _turned(vectors: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(n, k, 3) vectors, those of frame i turned by yaw[i] about z."""
    return np.einsum("nij,nkj->nki", rot_z(yaw), vectors)


def slerp_directions(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Unit vectors a (k, 3) -> b (k, 3) at fractions w (n,): (n, k, 3) along the great circle
    (a straight blend, renormalised, where a and b are (anti)parallel)."""
    a, b = unit(a), unit(b)
    omega = np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0))[None, :, None]
    w = np.asarray(w, dtype=np.float64)[:, None, None]
    sin_o = np.sin(omega)
    safe = sin_o > 1e-6
    ca = np.where(safe, np.sin((1 - w) * omega) / np.where(safe, sin_o, 1.0), 1 - w)
    cb = np.where(safe, np.sin(w * omega) / np.where(safe, sin_o, 1.0), w)
    return unit(ca * a[None] + cb * b[None])


def trunk_directions(positions: np.ndarray) -> np.ndarray:
    """(T, 4, 3) unit directions of the trunk's segments (pelvis->spine ... neck->head) in each
    frame's hip-heading frame."""
    seg = unit(positions[:, list(TRUNK[1:])] - positions[:, list(TRUNK[:-1])])
    return _turned(seg, -hip_heading(positions))


def interpolate_trunk(positions: np.ndarray, first: int, end: int) -> np.ndarray:
    """Positions (T, 21, 3) with the trunk of frames first..end-1 interpolated between frame
    first-1 and frame end (module docstring); unchanged where the span lacks a neighbour."""
    out = np.asarray(positions, dtype=np.float64).copy()
    n = end - first
    if n < 1 or first < 1 or end > len(out) - 1:
        return out
    ends = trunk_directions(out[[first - 1, end]])
    w = smootherstep(np.arange(1, n + 1) / (n + 1))
    seg = out[first:end]
    dirs_w = _turned(slerp_directions(ends[0], ends[1], w), hip_heading(seg))
    lengths = np.linalg.norm(seg[:, list(TRUNK[1:])] - seg[:, list(TRUNK[:-1])], axis=-1)
    new = seg.copy()
    for k, (parent, child) in enumerate(zip(TRUNK[:-1], TRUNK[1:])):
        new[:, child] = new[:, parent] + lengths[:, k, None] * dirs_w[:, k]
    new[:, ARMS] += (new[:, _CHEST] - seg[:, _CHEST])[:, None, :]
    out[first:end] = new
    return out


def interpolate_trunks(positions: np.ndarray, seams: list[int]) -> np.ndarray:
    """Every transition of COSMO's layout with its trunk interpolated (interpolate_trunk)."""
    out = np.asarray(positions, dtype=np.float64)
    for first, end in transition_spans(seams, len(out)):
        out = interpolate_trunk(out, first, end)
    return out
