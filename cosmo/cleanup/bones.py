"""Constant bone lengths: generated positions projected onto one skeleton (pure numpy).

The networks output joint positions, not rotations, so nothing keeps a bone's length from
changing from frame to frame. `project_bone_lengths` walks the canonical tree from the pelvis and
places every joint at its target bone length from its (already placed) parent, in the direction
the generated motion gives it: the motion's joint directions are kept, the bones stop stretching.
"""

from __future__ import annotations

import numpy as np

from cosmo.data.skeletons import CANONICAL_PARENTS


def bone_lengths(positions: np.ndarray, parents: np.ndarray = CANONICAL_PARENTS) -> np.ndarray:
    """(T, J, 3) -> (T, J) length of the bone into each joint (m); 0 for the root."""
    positions = np.asarray(positions, dtype=np.float64)
    parent_pos = positions[:, np.maximum(parents, 0)]
    out = np.linalg.norm(positions - parent_pos, axis=-1)
    out[:, parents < 0] = 0.0
    return out


def bone_length_std_mm(positions: np.ndarray, parents: np.ndarray = CANONICAL_PARENTS) -> float:
    """Mean over bones of the within-clip std of the bone's length (mm): 0 for a rigid skeleton."""
    lengths = bone_lengths(positions, parents)[:, parents >= 0]
    return float(1e3 * lengths.std(axis=0).mean())


def end_state_lengths(positions: np.ndarray, parents: np.ndarray = CANONICAL_PARENTS) -> np.ndarray:
    """(T, J) target lengths: the first frame's bones, moving linearly to the last frame's (the
    start and end states may come from different performers); constant when they agree."""
    lengths = bone_lengths(positions[[0, -1]], parents)
    s = np.linspace(0.0, 1.0, len(positions))[:, None]
    return (1.0 - s) * lengths[0] + s * lengths[1]


def project_bone_lengths(
    positions: np.ndarray, lengths: np.ndarray, parents: np.ndarray = CANONICAL_PARENTS
) -> np.ndarray:
    """(T, J, 3) positions with every bone set to `lengths` ((T, J) or (J,), m), directions kept.

    The root stays where it is; parents must precede their children (the canonical order does).
    A zero-length bone in the input keeps its child on the parent."""
    positions = np.asarray(positions, dtype=np.float64)
    lengths = np.broadcast_to(np.asarray(lengths, dtype=np.float64), positions.shape[:2])
    out = positions.copy()
    for j, p in enumerate(parents):
        if p < 0:
            continue
        if p >= j:
            raise ValueError(f"joint {j}'s parent {p} does not precede it; parents must be in topological order")
        bone = positions[:, j] - positions[:, p]
        norm = np.linalg.norm(bone, axis=-1, keepdims=True)
        unit = np.divide(bone, norm, out=np.zeros_like(bone), where=norm > 1e-9)
        out[:, j] = out[:, p] + lengths[:, j, None] * unit
    return out
