"""The heading frame: the pelvis' forward direction projected on the ground (docs/DESIGN.md), Z up.

Vectors are turned into it by R_h^T v, with R_h the rotation about world z by the heading yaw;
written for row vectors as v @ R_h. Pure numpy, batched: every function takes any leading batch
dimensions (one humanoid state, or one per environment of a batch).
"""

from __future__ import annotations

import numpy as np


def heading_yaw(root_mat_w: np.ndarray) -> np.ndarray:
    """(...) yaw (rad) of the pelvis' x axis (the humanoid faces +x in its home pose) about world z,
    of (..., 3, 3) pelvis rotations; a 0-d array (usable as a float) for one."""
    return np.arctan2(root_mat_w[..., 1, 0], root_mat_w[..., 0, 0])


def heading_rotation(yaw: np.ndarray | float) -> np.ndarray:
    """(..., 3, 3) rotations about world z by `yaw` (...) (columns: the heading frame's axes in world)."""
    yaw = np.asarray(yaw, dtype=np.float64)
    c, s = np.cos(yaw), np.sin(yaw)
    out = np.zeros(yaw.shape + (3, 3))
    out[..., 0, 0] = c
    out[..., 0, 1] = -s
    out[..., 1, 0] = s
    out[..., 1, 1] = c
    out[..., 2, 2] = 1.0
    return out


def to_heading(vectors_w: np.ndarray, heading_mat: np.ndarray) -> np.ndarray:
    """(..., M, 3) world vectors expressed in the heading frame(s) (..., 3, 3); one frame (3, 3)
    applies to any number of vectors (..., 3)."""
    return vectors_w @ heading_mat


def rotations_to_heading_6d(mats_w: np.ndarray, heading_mat: np.ndarray) -> np.ndarray:
    """(..., N, 3, 3) world rotations in the heading frame(s) (..., 3, 3) -> (..., N, 6): the first
    two columns of R_h^T R, the continuous 6-D rotation representation (Zhou et al. 2019)."""
    local = np.matmul(np.swapaxes(heading_mat, -1, -2)[..., None, :, :], mats_w)
    return local[..., :2].reshape(mats_w.shape[:-2] + (6,))
