"""Batched forward kinematics of a joint tree.

A skeleton is given by `parents` (topologically ordered: parent index < child
index, -1 for the root), rest `offsets_local` (J, 3) and, per frame, local
rotations (T, J, 4) wxyz and local translations (T, J, 3). The loop runs over
joints (tens), vectorised over frames.
"""

from __future__ import annotations

import numpy as np

from cosmo.data.rotations import quat_mul, quat_rotate


def check_topological(parents: np.ndarray) -> None:
    parents = np.asarray(parents)
    for j, p in enumerate(parents):
        if p >= j or (p < 0 and j != 0) or (j == 0 and p != -1):
            raise ValueError(
                f"parents must be topologically ordered with a single root at 0; joint {j} has parent {p}"
            )


def forward_kinematics(
    parents: np.ndarray,
    local_quat_wxyz: np.ndarray,
    local_pos: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Global joint positions (T, J, 3) and rotations (T, J, 4).

    local_pos: (T, J, 3) or (J, 3) translation of each joint in its parent's
    frame (for the root: in the world frame).
    """
    parents = np.asarray(parents)
    check_topological(parents)
    local_quat_wxyz = np.asarray(local_quat_wxyz, dtype=np.float64)
    n_frames, n_joints = local_quat_wxyz.shape[:2]
    local_pos = np.broadcast_to(np.asarray(local_pos, dtype=np.float64), (n_frames, n_joints, 3))
    pos_w = np.empty((n_frames, n_joints, 3))
    quat_w = np.empty((n_frames, n_joints, 4))
    for j, p in enumerate(parents):
        if p < 0:
            pos_w[:, j] = local_pos[:, j]
            quat_w[:, j] = local_quat_wxyz[:, j]
        else:
            pos_w[:, j] = pos_w[:, p] + quat_rotate(quat_w[:, p], local_pos[:, j])
            quat_w[:, j] = quat_mul(quat_w[:, p], local_quat_wxyz[:, j])
    return pos_w, quat_w


def bone_lengths(positions: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """(..., J-1) distances between each non-root joint and its parent."""
    parents = np.asarray(parents)
    child = np.arange(len(parents))[parents >= 0]
    return np.linalg.norm(positions[..., child, :] - positions[..., parents[child], :], axis=-1)
