"""Constant bone lengths: generated positions projected onto one skeleton (pure numpy).

The networks output joint positions, not rotations, so nothing keeps a bone's length from
changing from frame to frame. `project_bone_lengths` walks the canonical tree from the pelvis and
places every joint at its target bone length from its (already placed) parent, in the direction
the generated motion gives it: the motion's joint directions are kept, the bones stop stretching.
Walking down a leg moves the foot by the leg's change in length, so a reference taken from a
performer with other proportions would have its planted feet sink or float and slide;
`project_keeping_feet` places the knee by two-bone IK instead, so that the ankle stays where the
motion has it (where the leg reaches), and the toe at its length towards its generated place.
"""

from __future__ import annotations

import numpy as np

from cosmo.cleanup.foot_lock import LEGS, body_forward, two_bone_ik, unit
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
        out[:, j] = out[:, p] + lengths[:, j, None] * unit(positions[:, j] - positions[:, p])
    return out


def project_keeping_feet(
    positions: np.ndarray, lengths: np.ndarray, parents: np.ndarray = CANONICAL_PARENTS
) -> np.ndarray:
    """project_bone_lengths, but each leg (canonical skeleton) re-solved by two-bone IK from its
    projected hip to its generated ankle (as near as the leg reaches), the knee on the generated
    knee's side, and the toe at its bone length in the generated foot's direction. A leg whose
    bones the projection leaves as they are (lengths as generated) is not touched."""
    if not np.array_equal(parents, CANONICAL_PARENTS):
        raise ValueError("project_keeping_feet needs the canonical skeleton's legs")
    positions = np.asarray(positions, dtype=np.float64)
    lengths = np.broadcast_to(np.asarray(lengths, dtype=np.float64), positions.shape[:2])
    out = project_bone_lengths(positions, lengths, parents)
    forward = body_forward(out)
    for hip, knee, ankle, toe in LEGS:
        # the frames whose bones the projection changed (the others, e.g. s_0 and s_L, stay as they are)
        rows = np.flatnonzero(np.linalg.norm(out[:, [ankle, toe]] - positions[:, [ankle, toe]], axis=-1).max(axis=1) > 1e-9)
        if not len(rows):
            continue
        pole = out[rows, hip] + positions[rows, knee] - positions[rows, hip]
        out[rows, knee], out[rows, ankle] = two_bone_ik(out[rows, hip], pole, positions[rows, ankle], lengths[rows, knee].copy(),
                                                        lengths[rows, ankle].copy(), forward[rows])
        out[rows, toe] = out[rows, ankle] + lengths[rows, toe, None] * unit(positions[rows, toe] - positions[rows, ankle])
    return out
