"""The humanoid's performed bodies back on the composition's skeleton and frame.

The closed loop (imitation.perform.loop) plans each transition from the state the humanoid reached.
The transition network works on the bank's skeleton in the composition's frame, while the humanoid
has its own proportions and stands in the retargeting's frame (scaled by s about the first frame's
ground-projected pelvis: sim.retarget.targets.make_targets). Mapping the bodies back joint by joint
leaves a floor of 35-75 mm even where the tracking is perfect (the humanoid's pelvis, clavicles and
shoulders sit elsewhere than any mocap skeleton's), and a transition filled from such a context starts
that far from the body; adding each body's offset from the reference body to the reference joint
breaks the bones (a foot 0.2 m behind its reference leaves the mocap ankle 0.2 m from its knee), and the
transition network, given a broken skeleton, fills garbage. `onto_reference` turns the reference
instead: each bone of the kinematic reference followed, turned as the humanoid's bone is turned from
the same bone posed at the reference's qpos, the pelvis moved by its offset over s. A perfect tracker
maps to the reference itself, and the bones keep their lengths.
"""

from __future__ import annotations

import numpy as np

from cosmo.data.skeletons import CANONICAL_PARENTS


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def rotated(u: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(..., 3) unit vectors `u` turned by the least rotation that takes unit vector `a` onto unit vector `b`
    (row-wise, Rodrigues). Where a and b are opposite no least rotation exists, and `u` comes back
    negated (a bone turned fully round: the humanoid folded on itself)."""
    axis = np.cross(a, b)
    sin = np.linalg.norm(axis, axis=-1, keepdims=True)
    cos = np.sum(a * b, axis=-1, keepdims=True)
    k = axis / np.maximum(sin, 1e-12)
    return u * cos + np.cross(k, u) * sin + k * np.sum(k * u, axis=-1, keepdims=True) * (1 - cos)


def onto_reference(reference_w: np.ndarray, body_pos_w: np.ndarray, reference_body_pos_w: np.ndarray, scale: float) -> np.ndarray:
    """(T, 21, 3) the performed frames on the composition's skeleton and frame (module docstring): the pelvis
    at the reference's plus the simulated pelvis' offset from the reference body's, over `scale`; every other
    joint at its parent plus its reference bone (length kept), turned by the least rotation that takes the
    humanoid's bone at the reference qpos onto its simulated bone. `reference_w` (T, 21, 3) the reference
    joints, `body_pos_w` (T, 21, 3) the simulated body origins, `reference_body_pos_w` (T, 21, 3) the
    humanoid's body origins at the reference qpos."""
    ref = np.asarray(reference_w, dtype=np.float64)
    body, ref_body = np.asarray(body_pos_w, dtype=np.float64), np.asarray(reference_body_pos_w, dtype=np.float64)
    if not ref.shape == body.shape == ref_body.shape or ref.shape[1:] != (21, 3):
        raise ValueError(f"reference, body and reference-body frames must be (T, 21, 3) alike, got {ref.shape}, {body.shape}, {ref_body.shape}")
    out = np.empty_like(ref)
    for j, p in enumerate(np.asarray(CANONICAL_PARENTS)):  # canonical order: every parent before its children
        if p < 0:
            out[:, j] = ref[:, j] + (body[:, j] - ref_body[:, j]) / scale
            continue
        bone = ref[:, j] - ref[:, p]
        length = np.linalg.norm(bone, axis=-1, keepdims=True)
        turned = rotated(_unit(bone), _unit(ref_body[:, j] - ref_body[:, p]), _unit(body[:, j] - body[:, p]))
        out[:, j] = out[:, p] + length * turned
    return out


def blended_fill(fill_w: np.ndarray, context_w: np.ndarray, blend_frames: int) -> np.ndarray:
    """(P, 21, 3) a transition `fill_w` filled from `context_w` (the frames just before it) made to leave the
    context without a jump: the offset between the context's next frame at constant velocity and the fill's
    first frame is added to the fill and faded out over `blend_frames` frames (smoothstep; offset blending,
    as inertialization does at a seam). The network's first frame is 1.5-3 frame-steps from a performed
    context's last one, which the tracker cannot follow."""
    fill = np.asarray(fill_w, dtype=np.float64)
    ctx = np.asarray(context_w, dtype=np.float64)
    offset = (2 * ctx[-1] - ctx[-2]) - fill[0]
    n = max(1, min(int(blend_frames), len(fill)))
    x = np.arange(len(fill)) / n
    weight = np.where(x < 1, 1 - (3 * x**2 - 2 * x**3), 0.0)
    return fill + weight[:, None, None] * offset
