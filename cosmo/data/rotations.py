"""Pure, batched rotation helpers over (..., 4) quaternions (w, x, y, z).

Quaternions are stored scalar-first (wxyz) as MuJoCo does. scipy's Rotation
(scalar-last by default) does the Euler conversions; these functions only
reorder and batch.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

AXES = "XYZ"


def quat_from_scipy(rot: Rotation) -> np.ndarray:
    """scipy Rotation -> (..., 4) wxyz."""
    return rot.as_quat(scalar_first=True)


def quat_to_scipy(quat_wxyz: np.ndarray) -> Rotation:
    """(N, 4) or (4,) wxyz -> scipy Rotation."""
    return Rotation.from_quat(np.asarray(quat_wxyz, dtype=np.float64), scalar_first=True)


def quat_from_euler(order: str, angles: np.ndarray, degrees: bool = True) -> np.ndarray:
    """Intrinsic Euler angles in `order` (e.g. "ZXY", as BVH channels list them).

    angles: (..., 3), angle k about axis order[k]. The rotation is
    R = R_order[0] @ R_order[1] @ R_order[2] (BVH / ASF convention).
    Returns (..., 4) wxyz.
    """
    order = order.upper()
    if len(order) != 3 or any(a not in AXES for a in order):
        raise ValueError(f"Euler order must be three of {AXES!r}, got {order!r}")
    angles = np.asarray(angles, dtype=np.float64)
    flat = angles.reshape(-1, 3)
    q = Rotation.from_euler(order, flat, degrees=degrees).as_quat(scalar_first=True)
    return q.reshape(angles.shape[:-1] + (4,))


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b of (..., 4) wxyz quaternions (broadcasting)."""
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (inverse of a unit quaternion)."""
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_normalize(q: np.ndarray) -> np.ndarray:
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate (..., 3) vectors v by (..., 4) unit quaternions q (broadcasting)."""
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 4) wxyz -> (..., 3, 3)."""
    flat = q.reshape(-1, 4)
    m = quat_to_scipy(flat).as_matrix()
    return m.reshape(q.shape[:-1] + (3, 3))


def quat_from_matrix(m: np.ndarray) -> np.ndarray:
    """(..., 3, 3) -> (..., 4) wxyz with w >= 0."""
    flat = m.reshape(-1, 3, 3)
    q = Rotation.from_matrix(flat).as_quat(scalar_first=True)
    q = np.where(q[:, :1] < 0, -q, q)
    return q.reshape(m.shape[:-2] + (4,))


def quat_slerp(q0: np.ndarray, q1: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Spherical interpolation along the shortest arc, batched.

    q0, q1: (..., 4) unit wxyz; t: broadcastable to (...,) in [0, 1].
    Falls back to normalised lerp where the quaternions are nearly equal.
    """
    t = np.asarray(t, dtype=np.float64)[..., None]
    dot = np.sum(q0 * q1, axis=-1, keepdims=True)
    q1 = np.where(dot < 0.0, -q1, q1)
    dot = np.abs(dot)
    near = dot > 0.9995
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin_theta = np.sin(theta)
    safe = np.where(near, 1.0, sin_theta)
    w0 = np.where(near, 1.0 - t, np.sin((1.0 - t) * theta) / safe)
    w1 = np.where(near, t, np.sin(t * theta) / safe)
    return quat_normalize(w0 * q0 + w1 * q1)


def angle_between(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """Geodesic angle (radians) between rotations, batched."""
    dot = np.abs(np.sum(q0 * q1, axis=-1))
    return 2.0 * np.arccos(np.clip(dot, -1.0, 1.0))
