"""Gait-phase matching of references to the motion before them (retrieval, step 2).

A transition of P frames joins the piece before it to the reference after it. Where the
reference starts at a phase of the gait that the motion before it would not reach in P frames
(the right foot in mid-swing where a real walk would have it planted), the global network must
re-time the steps inside the gap: in the demo's first transition the right foot lands, lifts
again and both feet slide at once for six frames, which asks the humanoid for more than its
weight in root force (sim.metrics.dynamics).

Real motion says which phase to expect: the take that the piece before the gap comes from goes
on, and its frame P + 1 after the piece's last frame is where a real walk would be when the
reference starts. `gait_features` describes a frame's phase (the feet relative to the pelvis, in
its heading frame, and their velocities), and `phase_cost` compares candidates with that frame.
"""

from __future__ import annotations

import numpy as np

from cosmo.models.features import FEET, heading_angle, rot_z

VELOCITY_SCALE_S = 0.1
"""Seconds that weight a foot's velocity against its position: 1 m/s counts as 10 cm."""


def gait_features(pair_w: np.ndarray, fps: float) -> np.ndarray:
    """(..., 2, 21, 3) two consecutive frames -> (..., 24): the ankles' and toes' positions relative
    to the pelvis in the first frame's heading frame (m), and their velocities there times
    VELOCITY_SCALE_S (m)."""
    pair_w = np.asarray(pair_w, dtype=np.float64)
    if pair_w.shape[-3:] != (2, 21, 3):
        raise ValueError(f"gait_features needs (..., 2, 21, 3) frame pairs, got {pair_w.shape}")
    first, second = pair_w[..., 0, :, :], pair_w[..., 1, :, :]
    to_heading = rot_z(heading_angle(first))  # x @ R: world -> heading frame for row vectors
    rel = (first[..., FEET, :] - first[..., :1, :]) @ to_heading
    vel = ((second[..., FEET, :] - first[..., FEET, :]) * fps * VELOCITY_SCALE_S) @ to_heading
    return np.concatenate([rel.reshape(*rel.shape[:-2], -1), vel.reshape(*vel.shape[:-2], -1)], axis=-1)


def phase_cost(candidates_pair_w: np.ndarray, expected_pair_w: np.ndarray, fps: float) -> np.ndarray:
    """(N,) RMS distance (m) between each candidate's gait features and the expected frame's."""
    a = gait_features(candidates_pair_w, fps)
    b = gait_features(expected_pair_w, fps)
    return np.sqrt(np.mean((a - b) ** 2, axis=-1))


def continuation(frames_w: np.ndarray | None, offset: int) -> np.ndarray | None:
    """(2, 21, 3) frames `offset` and `offset + 1` of a recorded continuation, or None when it is
    shorter than that (no phase is expected then)."""
    if frames_w is None or offset < 0 or offset + 2 > len(frames_w):
        return None
    return np.asarray(frames_w[offset : offset + 2], dtype=np.float64)
