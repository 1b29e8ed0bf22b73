"""IK targets from clip joint positions: per-clip scale, degenerate bones, ground offset.

The targets of frame t are
    target_t = origin + scale * (fix(positions_t) - origin) + (0, 0, ground_offset_t)
where `fix` moves the joint at the end of a degenerate (near zero-length) source bone onto the
line from its parent to its only child, at the humanoid's proportion, and `origin` is the
first-frame pelvis projected on the ground, so that the ground stays at z = 0 and stride
lengths scale with the legs. Everything needed to rebuild the targets from the clip's
positions lies in `TargetFrame` (recorded in clip.meta["retarget"]), so `sim.metrics` can
measure the IK residual against exactly the targets the retargeter used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosmo.data.skeletons import CANONICAL_PARENTS, JOINT_INDEX, N_JOINTS
from sim.retarget.errors import RetargetError

_LEG_CHAINS = (("l_hip", "l_knee", "l_ankle"), ("r_hip", "r_knee", "r_ankle"))
_TRUNK_CHAIN = ("pelvis", "spine", "chest", "neck")
_CHILDREN: tuple[tuple[int, ...], ...] = tuple(
    tuple(int(c) for c in np.flatnonzero(CANONICAL_PARENTS == j)) for j in range(N_JOINTS)
)


@dataclass(frozen=True)
class TargetFrame:
    """How clip positions become IK targets (JSON-able through `to_dict`)."""

    scale: float
    """Uniform scale of the source skeleton onto the humanoid."""
    origin_w: tuple[float, float, float]
    """Fixed point of the scaling: first-frame pelvis projected on the ground (m, world)."""
    degenerate_joints: tuple[str, ...]
    """Joints whose source bone was degenerate; their targets lie on the parent-child line."""
    ground_offset_m: np.ndarray | None
    """(T,) per-frame vertical root offset of the ground correction (m), or None before it."""

    def to_dict(self) -> dict:
        return {
            "scale": self.scale,
            "origin_w": list(self.origin_w),
            "degenerate_joints": list(self.degenerate_joints),
            "ground_offset_m": None if self.ground_offset_m is None else self.ground_offset_m.tolist(),
        }

    @classmethod
    def from_dict(cls, d: dict, n_frames: int) -> TargetFrame:
        """From clip.meta["retarget"]["targets"]; errors name the missing or wrong key."""
        for key in ("scale", "origin_w", "degenerate_joints", "ground_offset_m"):
            if key not in d:
                raise RetargetError(f"meta['retarget']['targets'] lacks key {key!r}")
        offset = d["ground_offset_m"]
        if offset is not None:
            offset = np.asarray(offset, dtype=np.float64)
            if offset.shape != (n_frames,):
                raise RetargetError(
                    f"meta['retarget']['targets']['ground_offset_m'] has {offset.shape} values for {n_frames} frames"
                )
        unknown = [j for j in d["degenerate_joints"] if j not in JOINT_INDEX]
        if unknown:
            raise RetargetError(f"meta['retarget']['targets']['degenerate_joints'] names unknown joints {unknown}")
        return cls(float(d["scale"]), tuple(float(x) for x in d["origin_w"]), tuple(d["degenerate_joints"]), offset)


def bone_lengths(pos_w: np.ndarray) -> np.ndarray:
    """(..., 21) length of the bone from each joint's parent to it (0 for the pelvis)."""
    out = np.zeros(pos_w.shape[:-1])
    out[..., 1:] = np.linalg.norm(pos_w[..., 1:, :] - pos_w[..., CANONICAL_PARENTS[1:], :], axis=-1)
    return out


def _chain_length(lengths: np.ndarray, chain: tuple[str, ...]) -> np.ndarray:
    return sum(lengths[..., JOINT_INDEX[name]] for name in chain[1:])


def leg_length(pos_w: np.ndarray) -> float:
    """Median over frames and both sides of hip-knee + knee-ankle (m)."""
    lengths = bone_lengths(pos_w)
    return float(np.median(np.concatenate([np.atleast_1d(_chain_length(lengths, c)) for c in _LEG_CHAINS])))


def trunk_length(pos_w: np.ndarray) -> float:
    """Median over frames of pelvis-spine + spine-chest + chest-neck (m)."""
    return float(np.median(_chain_length(bone_lengths(pos_w), _TRUNK_CHAIN)))


def clip_scale(pos_w: np.ndarray, rest_w: np.ndarray, scale_from: str) -> float:
    """Scale of the clip onto the humanoid (rest pose `rest_w`, (21, 3)); see RetargetConfig.scale_from."""
    if scale_from == "none":
        return 1.0
    clip_leg = leg_length(pos_w)
    if not clip_leg > 1e-3:
        raise RetargetError(f"the clip's legs have no length (median hip-knee-ankle {clip_leg:.4f} m): cannot scale it")
    ratio = leg_length(rest_w) / clip_leg
    if scale_from == "legs_trunk":
        clip_trunk = trunk_length(pos_w)
        if not clip_trunk > 1e-3:
            raise RetargetError(f"the clip's trunk has no length ({clip_trunk:.4f} m): use scale_from='legs'")
        ratio = 0.5 * (ratio + trunk_length(rest_w) / clip_trunk)
    return float(ratio)


def degenerate_joints(pos_w: np.ndarray, rest_w: np.ndarray, fraction: float) -> tuple[str, ...]:
    """Joints with one child whose source bone's median length is below `fraction` x the humanoid's."""
    clip_len = np.median(bone_lengths(pos_w).reshape(-1, N_JOINTS), axis=0)
    rest_len = bone_lengths(rest_w)
    names = []
    for name, j in JOINT_INDEX.items():
        if j > 0 and len(_CHILDREN[j]) == 1 and clip_len[j] < fraction * rest_len[j]:
            names.append(name)
    return tuple(names)


def fix_degenerate(pos_w: np.ndarray, rest_w: np.ndarray, joints: tuple[str, ...]) -> np.ndarray:
    """Move each named joint onto its parent-child segment at the humanoid's length proportion."""
    out = pos_w.copy()
    rest_len = bone_lengths(rest_w)
    for name in joints:  # parents before children in canonical order, so chains resolve in order
        j = JOINT_INDEX[name]
        parent, (child,) = int(CANONICAL_PARENTS[j]), _CHILDREN[j]
        f = rest_len[j] / (rest_len[j] + rest_len[child])
        out[..., j, :] = out[..., parent, :] + f * (out[..., child, :] - out[..., parent, :])
    return out


def ground_origin(pos_w: np.ndarray) -> tuple[float, float, float]:
    """First-frame pelvis projected on the ground plane."""
    p = pos_w[0, JOINT_INDEX["pelvis"]]
    return (float(p[0]), float(p[1]), 0.0)


def make_targets(pos_w: np.ndarray, rest_w: np.ndarray, frame: TargetFrame) -> np.ndarray:
    """(T, 21, 3) float64 IK targets of clip positions `pos_w` (T, 21, 3)."""
    pos = np.asarray(pos_w, dtype=np.float64)
    pos = fix_degenerate(pos, rest_w, frame.degenerate_joints)
    origin = np.asarray(frame.origin_w)
    targets = origin + frame.scale * (pos - origin)
    if frame.ground_offset_m is not None:
        targets[..., 2] += frame.ground_offset_m[:, None]
    return targets


def heading_yaw(pos_w: np.ndarray) -> float:
    """Heading angle (rad) of one frame (21, 3): forward = cross(left, up), left = l_hip - r_hip."""
    left = pos_w[JOINT_INDEX["l_hip"]] - pos_w[JOINT_INDEX["r_hip"]]
    forward = np.cross(left, np.array([0.0, 0.0, 1.0]))
    if np.hypot(forward[0], forward[1]) < 1e-9:
        raise RetargetError("cannot find the first frame's heading: the hips coincide")
    return float(np.arctan2(forward[1], forward[0]))
