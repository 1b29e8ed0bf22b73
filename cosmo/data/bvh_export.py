"""BVH out: any clip's joint positions as a BVH file that Blender, Maya, MotionBuilder and game
engines open (canonical joint names, centimetres, Y up, the clip's frame rate).

A clip holds joint positions, not rotations, so the rotations are solved from them:

  * the rest pose (the OFFSETs) is the clip's first frame, so every rotation is the identity
    there and a bone's length is its length in that frame;
  * a joint with several children (pelvis, chest) gets the rotation that best carries its
    children's rest offsets onto their current ones (Kabsch, scipy's align_vectors), unless
    they lie on one line (a twist bone along its bone), when it is solved as one child;
  * a joint with one child gets the shortest-arc turn, from its parent's rotation, that points
    the bone at the child: no twist is invented where the positions say nothing about it;
  * a leaf (head, wrists, toes) keeps its parent's rotation, with an End Site continuing its bone.

Reading the file back gives the clip's positions exactly where its bones keep their lengths
(mocap; the improved COSMO variant), and the best rigid fit where they do not.
Channels: the root Xposition Yposition Zposition Zrotation Xrotation Yrotation, every other
joint Zrotation Xrotation Yrotation (R = Rz Rx Ry, as most tools write them).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from cosmo.data.atomic import atomic_path
from cosmo.data.errors import MotionDataError
from cosmo.data.skeletons import CANONICAL_JOINTS, CANONICAL_PARENTS

#: Z-up (this project) to Y-up (BVH tools): (x, y, z) -> (x, z, -y), a proper rotation.
Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
CM_PER_M = 100.0
EULER = "ZXY"


def _children(parents: np.ndarray) -> list[list[int]]:
    kids: list[list[int]] = [[] for _ in parents]
    for j, p in enumerate(parents):
        if p >= 0:
            kids[p].append(j)
    return kids


def _shortest_arc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(T, 3, 3) rotations taking unit directions a (T, 3) onto b (T, 3) by the smallest angle."""
    axis = np.cross(a, b)
    sin = np.linalg.norm(axis, axis=-1)
    cos = np.sum(a * b, axis=-1)
    angle = np.arctan2(sin, cos)
    k = np.divide(axis, sin[:, None], out=np.zeros_like(axis), where=sin[:, None] > 1e-12)
    flip = (sin <= 1e-12) & (cos < 0)  # opposite: a half turn about any axis perpendicular to a
    if flip.any():
        helper = np.where(np.abs(a[flip, 0:1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        perp = np.cross(a[flip], helper)
        k[flip] = perp / np.linalg.norm(perp, axis=-1, keepdims=True)
    return Rotation.from_rotvec(k * angle[:, None]).as_matrix()


def _collinear(vectors: np.ndarray) -> bool:
    """Whether (K, 3) offsets span at most a line (their rotation about it is then undefined)."""
    sv = np.linalg.svd(np.asarray(vectors, dtype=np.float64), compute_uv=False)
    return bool(len(sv) < 2 or sv[1] <= 1e-6 * max(sv[0], 1e-12))


def solve_rotations(positions: np.ndarray, parents: np.ndarray = CANONICAL_PARENTS) -> tuple[np.ndarray, np.ndarray]:
    """(offsets (J, 3), world rotations (T, J, 3, 3)) reproducing (T, J, 3) positions by BVH
    forward kinematics from the first frame as rest pose (module docstring)."""
    positions = np.asarray(positions, dtype=np.float64)
    T, J, _ = positions.shape
    kids = _children(parents)
    rest = positions[0]
    offsets = np.zeros((J, 3))
    for j, p in enumerate(parents):
        if p >= 0:
            offsets[j] = rest[j] - rest[p]
    world = np.tile(np.eye(3), (T, J, 1, 1))
    for j, p in enumerate(parents):  # parents precede children
        parent_rot = world[:, p] if p >= 0 else np.tile(np.eye(3), (T, 1, 1))
        c = kids[j]
        if len(c) >= 2 and _collinear(offsets[c]):  # e.g. a twist bone along the bone: one direction to solve
            c = [max(c, key=lambda k: float(np.linalg.norm(offsets[k])))]
        if len(c) >= 2:
            current = positions[:, c] - positions[:, j : j + 1]
            for t in range(T):
                world[t, j] = Rotation.align_vectors(current[t], offsets[c])[0].as_matrix()
        elif len(c) == 1:
            rest_dir = np.einsum("tij,j->ti", parent_rot, offsets[c[0]])
            cur_dir = positions[:, c[0]] - positions[:, j]
            norm_rest = np.linalg.norm(rest_dir, axis=-1, keepdims=True)
            norm_cur = np.linalg.norm(cur_dir, axis=-1, keepdims=True)
            if (norm_rest < 1e-9).any() or (norm_cur < 1e-9).any():
                raise MotionDataError(f"joint {CANONICAL_JOINTS[c[0]]!r} sits on its parent: a bone of length 0 has no direction to solve")
            world[:, j] = _shortest_arc(rest_dir / norm_rest, cur_dir / norm_cur) @ parent_rot
        else:
            world[:, j] = parent_rot
    return offsets, world


def bvh_forward(offsets: np.ndarray, world: np.ndarray, root_pos: np.ndarray, parents: np.ndarray = CANONICAL_PARENTS) -> np.ndarray:
    """(T, J, 3) positions of BVH forward kinematics from offsets, world rotations and root positions."""
    out = np.zeros(world.shape[:2] + (3,))
    out[:, 0] = root_pos
    for j, p in enumerate(parents):
        if p >= 0:
            out[:, j] = out[:, p] + np.einsum("tij,j->ti", world[:, p], offsets[j])
    return out


def bvh_text(positions_w: np.ndarray, fps: float, parents: np.ndarray = CANONICAL_PARENTS,
             names: tuple[str, ...] = CANONICAL_JOINTS) -> str:
    """A BVH file's text for (T, J, 3) Z-up metre positions (module docstring)."""
    positions_w = np.asarray(positions_w, dtype=np.float64)
    if positions_w.ndim != 3 or positions_w.shape[1:] != (len(names), 3):
        raise MotionDataError(f"positions must be (T, {len(names)}, 3), got {positions_w.shape}")
    if not np.all(np.isfinite(positions_w)):
        raise MotionDataError("positions hold NaN or infinite values; nothing written")
    if positions_w.shape[0] < 1 or not fps > 0:
        raise MotionDataError(f"a BVH needs at least one frame and fps > 0 (got {positions_w.shape[0]} frames, {fps} fps)")
    offsets, world = solve_rotations(positions_w, parents)
    C = Z_UP_TO_Y_UP
    offsets_y = offsets @ C.T * CM_PER_M
    local = world.copy()
    for j, p in enumerate(parents):
        if p >= 0:
            local[:, j] = np.swapaxes(world[:, p], -1, -2) @ world[:, j]
    local_y = C @ local @ C.T  # the same rotations in the Y-up frame
    T, J = local_y.shape[:2]
    euler = Rotation.from_matrix(local_y.reshape(-1, 3, 3)).as_euler(EULER, degrees=True).reshape(T, J, 3)
    root_y = positions_w[:, 0] @ C.T * CM_PER_M
    kids = _children(parents)
    lines = ["HIERARCHY"]

    def joint(j: int, depth: int) -> None:
        pad = "  " * depth
        head = "ROOT" if parents[j] < 0 else "JOINT"
        lines.append(f"{pad}{head} {names[j]}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}  OFFSET {' '.join(f'{v:.6f}' for v in (offsets_y[j] if parents[j] >= 0 else np.zeros(3)))}")
        channels = "Zrotation Xrotation Yrotation"
        lines.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition {channels}" if parents[j] < 0 else f"{pad}  CHANNELS 3 {channels}")
        for c in kids[j]:
            joint(c, depth + 1)
        if not kids[j]:
            end = 0.25 * offsets_y[j]
            lines.append(f"{pad}  End Site")
            lines.append(f"{pad}  {{")
            lines.append(f"{pad}    OFFSET {' '.join(f'{v:.6f}' for v in end)}")
            lines.append(f"{pad}  }}")
        lines.append(f"{pad}}}")

    joint(int(np.flatnonzero(parents < 0)[0]), 0)
    order = []

    def visit(j: int) -> None:
        order.append(j)
        for c in kids[j]:
            visit(c)

    visit(int(np.flatnonzero(parents < 0)[0]))
    lines += ["MOTION", f"Frames: {T}", f"Frame Time: {1.0 / fps:.8f}"]
    for t in range(T):
        values = list(root_y[t])
        for j in order:
            values += list(euler[t, j])
        lines.append(" ".join(f"{v:.6f}" for v in values))
    return "\n".join(lines) + "\n"


def write_bvh(path: str | Path, positions_w: np.ndarray, fps: float) -> Path:
    """Write (T, 21, 3) canonical Z-up metre positions as a BVH file, atomically."""
    text = bvh_text(positions_w, fps)
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return path
