"""Classical transition fillers, the non-parametric rivals of global composition.

Each fills `steps` frames between the last pose before a gap and the first pose
after it (world positions, (21, 3)):
  - linear: every joint moves on a straight line (bones shrink mid-way);
  - slerp: the root moves on a straight line and every bone's direction turns on
    a great circle (the position analogue of SLERP of joint rotations: bone
    lengths stay those of the end poses, interpolated);
  - zero-velocity: the last pose is held, then the motion cuts to the next piece.
Copy-paste (hard cuts, real frames in the gap) lives in cosmo.compose because
it needs the bank.
"""

from __future__ import annotations

import numpy as np

from cosmo.data.skeletons import CANONICAL_PARENTS

CLASSICAL = ("linear", "slerp", "zero-velocity")


def _t(steps: int) -> np.ndarray:
    return np.arange(1, steps + 1) / (steps + 1)


def linear_fill(a: np.ndarray, b: np.ndarray, steps: int) -> np.ndarray:
    """Straight lines between two arrays of any shape: (...) ends -> (steps, ...)."""
    t = _t(steps).reshape((steps,) + (1,) * np.ndim(a))
    return (1 - t) * a[None] + t * b[None]


def slerp_vectors(u: np.ndarray, v: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Great-circle interpolation of unit vectors u, v (3,) at times t (S,) -> (S, 3)."""
    dot = float(np.clip(np.dot(u, v), -1.0, 1.0))
    omega = np.arccos(dot)
    if omega < 1e-6:
        out = (1 - t)[:, None] * u + t[:, None] * v
    elif np.pi - omega < 1e-6:  # opposite: turn about any perpendicular axis
        axis = np.cross(u, [1.0, 0, 0] if abs(u[0]) < 0.9 else [0, 1.0, 0])
        axis /= np.linalg.norm(axis)
        ang = t * np.pi
        out = np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * np.cross(axis, u)
    else:
        out = (np.sin((1 - t) * omega)[:, None] * u + np.sin(t * omega)[:, None] * v) / np.sin(omega)
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def slerp_fill(a: np.ndarray, b: np.ndarray, steps: int) -> np.ndarray:
    t = _t(steps)
    out = np.empty((steps, len(CANONICAL_PARENTS), 3))
    out[:, 0] = (1 - t)[:, None] * a[0] + t[:, None] * b[0]
    for j, p in enumerate(CANONICAL_PARENTS):
        if p < 0:
            continue
        da, db = a[j] - a[p], b[j] - b[p]
        la, lb = np.linalg.norm(da), np.linalg.norm(db)
        if la < 1e-9 or lb < 1e-9:  # zero-length source bones move with their parent
            out[:, j] = out[:, p] + ((1 - t)[:, None] * da + t[:, None] * db)
            continue
        length = (1 - t) * la + t * lb
        out[:, j] = out[:, p] + length[:, None] * slerp_vectors(da / la, db / lb, t)
    return out


def zero_velocity_fill(a: np.ndarray, b: np.ndarray, steps: int) -> np.ndarray:
    return np.repeat(a[None], steps, axis=0)


FILLS = {"linear": linear_fill, "slerp": slerp_fill, "zero-velocity": zero_velocity_fill}


class ClassicalFill:
    """Adapter with the transition networks' `fill(before, after, steps)` signature."""

    def __init__(self, name: str):
        if name not in FILLS:
            raise ValueError(f"unknown classical transition {name!r}; choices: {sorted(FILLS)}")
        self.name = name
        self.kind = name
        self.max_gap: int | None = None  # an interpolation fills a gap of any length

    def fill(self, before_w: np.ndarray, after_w: np.ndarray, steps: int) -> np.ndarray:
        return FILLS[self.name](before_w[-1], after_w[0], steps)

    def fill_many(self, before_w: np.ndarray, after_w: np.ndarray, steps: int) -> np.ndarray:
        return np.stack([self.fill(b, a, steps) for b, a in zip(before_w, after_w)])
