"""Low-pass filtering of joint trajectories with the end frames kept (numpy + scipy.signal).

The local network decodes every frame of a re-styled reference with an error of its own, so the
references jitter from frame to frame (their jerk is ~7x that of the transitions around them and
of real motion). Mocap pipelines remove such noise with a zero-phase Butterworth low-pass at a
few hertz (6 Hz is the biomechanics default for walking); `low_pass` does the same, then puts the
first and last frames back where they were with a correction that fades out over `end_blend`
frames, so that s_0 and s_L stay exact.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import butter, sosfiltfilt

from cosmo.cleanup.seams import decay_curve


def low_pass(positions: np.ndarray, fps: float, cutoff_hz: float, order: int = 4, end_blend: int = 10) -> np.ndarray:
    """(T, ...) positions filtered along time (zero phase), first and last frames unchanged."""
    positions = np.asarray(positions, dtype=np.float64)
    if not 0 < cutoff_hz < fps / 2:
        raise ValueError(f"cutoff_hz must be in (0, {fps / 2:g}) (the Nyquist rate of {fps:g} fps), got {cutoff_hz}")
    T = len(positions)
    if T < 3 * (2 * order + 1):  # too short for filtfilt's padding: leave as is
        return positions.copy()
    sos = butter(order, cutoff_hz, btype="low", fs=fps, output="sos")
    out = sosfiltfilt(sos, positions, axis=0)
    n = min(end_blend, T // 2)
    out[:n] += decay_curve(positions[0] - out[0], np.zeros_like(out[0]), n)
    out[T - n :] += decay_curve(positions[-1] - out[-1], np.zeros_like(out[0]), n)[::-1]
    return out
