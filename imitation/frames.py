"""The heading frame: the pelvis' forward direction projected on the ground (docs/DESIGN.md), Z up.

Vectors are turned into it by R_h^T v, with R_h the rotation about world z by the heading yaw;
written for row vectors as v @ R_h. Pure numpy.
"""

from __future__ import annotations

import numpy as np


def heading_yaw(root_mat_w: np.ndarray) -> float:
    """Yaw (rad) of the pelvis' x axis (the humanoid faces +x in its home pose) about world z."""
    return float(np.arctan2(root_mat_w[1, 0], root_mat_w[0, 0]))


def heading_rotation(yaw: float) -> np.ndarray:
    """(3, 3) rotation about world z by `yaw` (columns: the heading frame's axes in world)."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def to_heading(vectors_w: np.ndarray, heading_mat: np.ndarray) -> np.ndarray:
    """(..., 3) world vectors expressed in the heading frame."""
    return vectors_w @ heading_mat


def rotations_to_heading_6d(mats_w: np.ndarray, heading_mat: np.ndarray) -> np.ndarray:
    """(N, 3, 3) world rotations -> (N, 6): the first two columns of R_h^T R, the continuous
    6-D rotation representation (Zhou et al. 2019)."""
    local = np.matmul(heading_mat.T, mats_w)
    return local[:, :, :2].reshape(mats_w.shape[0], 6)
