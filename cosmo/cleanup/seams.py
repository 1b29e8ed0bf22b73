"""Seam continuity by inertialization (Bollo 2016, as used in game animation), pure numpy.

Where two composed pieces meet, the later piece starts at a position and velocity of its own;
the jump shows as a pop (the seam jerk of generation_quality). Inertialization removes it without
touching either piece's content: at the seam the offset between where the earlier piece was going
(its last frame moved on by its last velocity) and where the later piece starts, position and
velocity, is added to the later piece and decays to zero over `blend_frames` with a quintic that
has zero velocity and acceleration at its end, so the joined motion is continuous in position and
velocity and both pieces are exact beyond the blend.

A seam next to the end state decays backwards instead (the offset is added to the piece before
the seam, moving towards the seam), so that the last frame, s_L, is never moved; the first
frame, s_0, is never moved either (a forward blend starts after it). The clean-up pipeline blends
every seam into the transition beside it (forward at a transition's start, backwards at its end),
so that the references keep their frames.
"""

from __future__ import annotations

import numpy as np


def decay_curve(x0: np.ndarray, v0: np.ndarray, n: int) -> np.ndarray:
    """(n, ...) offsets x(t), t = 0..n-1 frames: x(0) = x0, x'(0) = v0 (per frame), x''(0) = 0,
    and x, x', x'' zero at t = n (Bollo's inertialization quintic)."""
    if n < 1:
        return np.zeros((0,) + np.shape(x0))
    T = float(n)
    t = np.arange(n, dtype=np.float64).reshape((n,) + (1,) * np.ndim(x0))
    x0 = np.asarray(x0, dtype=np.float64)
    v0 = np.asarray(v0, dtype=np.float64)
    a0 = np.zeros_like(x0)
    # coefficients of x(t) = A t^5 + B t^4 + C t^3 + a0/2 t^2 + v0 t + x0 with x(T) = x'(T) = x''(T) = 0
    A = -(a0 * T**2 + 6 * v0 * T + 12 * x0) / (2 * T**5)
    B = (3 * a0 * T**2 + 16 * v0 * T + 30 * x0) / (2 * T**4)
    C = -(3 * a0 * T**2 + 12 * v0 * T + 20 * x0) / (2 * T**3)
    return A * t**5 + B * t**4 + C * t**3 + 0.5 * a0 * t**2 + v0 * t + x0


def inertialize_seam(positions: np.ndarray, seam: int, blend_frames: int, backwards: bool = False) -> np.ndarray:
    """Positions (T, ...) with the seam before frame `seam` (frames seam-1 | seam) made C1.

    Forward: the offset goes onto frames seam, seam+1, ... (at most up to the last frame but one).
    Backwards: onto frames seam-1, seam-2, ... (never frame 0)."""
    out = np.asarray(positions, dtype=np.float64).copy()
    T = len(out)
    if not 2 <= seam <= T - 2:
        return out
    if not backwards:
        predicted = out[seam - 1] + (out[seam - 1] - out[seam - 2])
        x0 = predicted - out[seam]
        v0 = (out[seam - 1] - out[seam - 2]) - (out[seam + 1] - out[seam])
        n = min(blend_frames, T - 1 - seam)
        out[seam : seam + n] += decay_curve(x0, v0, n)
    else:  # the time-reversed motion, blended forward from the seam
        predicted = out[seam] + (out[seam] - out[seam + 1])
        x0 = predicted - out[seam - 1]
        v0 = (out[seam] - out[seam + 1]) - (out[seam - 2] - out[seam - 1])
        n = min(blend_frames, seam - 1)
        out[seam - n : seam] += decay_curve(x0, v0, n)[::-1]
    return out


def inertialize_seams(positions: np.ndarray, seams: list[int], blend_frames: int, end_seams: int = 1,
                      backwards_at: set[int] | None = None) -> np.ndarray:
    """All seams in order; those in `backwards_at` blend backwards, or when it is None the last
    `end_seams` of them (those next to s_L)."""
    out = np.asarray(positions, dtype=np.float64)
    ordered = sorted(set(int(s) for s in seams))
    for k, seam in enumerate(ordered):
        backwards = (seam in backwards_at) if backwards_at is not None else k >= len(ordered) - end_seams
        out = inertialize_seam(out, seam, blend_frames, backwards=backwards)
    return out
