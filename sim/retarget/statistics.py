"""The retargeting's clip-wide statistics, and a clip that pins them.

Everything else in the retargeting is per frame or local (the IK is warm-started frame by frame,
the ground offset and the qvel smoothing reach a few frames), but three inputs of the targets are
statistics over the whole clip:
  * `scale`: the humanoid's leg length over the clip's median one (targets.clip_scale);
  * `degenerate_joints`: joints at the end of a near zero-length median bone (targets.degenerate_joints);
  * `foot_pitch_offset_rad`: the humanoid's rest foot pitch minus the clip's median flat-foot
    pitch, per side (targets.foot_pitch_offsets).
So the retargeting of a clip's first frames moves when a later part of the clip changes: a later
reference drawn again in a composition moved the median flat-foot pitch from -15 to -17 deg, and
the qpos of frames it never touched by up to 0.08 rad. A clip whose meta carries
`meta["retarget_statistics"]` (imitation.generate writes it: the statistics of the
first composition it judged) is retargeted with those instead, so that what the check judged and
what any later stage retargets are the same motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosmo.data.skeletons import JOINT_INDEX
from sim.retarget.config import RetargetConfig
from sim.retarget.errors import RetargetError
from sim.retarget.targets import clip_scale, degenerate_joints, foot_pitch_offsets

#: The clip meta key whose statistics `retarget_clip` uses instead of computing them.
PINNED_KEY = "retarget_statistics"


@dataclass(frozen=True)
class ClipStatistics:
    """The clip-wide statistics the IK targets are made with (module docstring)."""

    scale: float
    """Uniform scale of the source skeleton onto the humanoid."""
    degenerate_joints: tuple[str, ...]
    """Joints whose source bone is degenerate; their targets lie on the parent-child line."""
    foot_pitch_offset_rad: tuple[float, float]
    """Left, right: added to the source's ankle-toe pitch (rad, positive = toes down); (0, 0)
    with proportions "source"."""

    def to_dict(self) -> dict:
        return {
            "scale": self.scale,
            "degenerate_joints": list(self.degenerate_joints),
            "foot_pitch_offset_rad": list(self.foot_pitch_offset_rad),
        }

    @classmethod
    def from_dict(cls, d: object, where: str = f"meta[{PINNED_KEY!r}]") -> ClipStatistics:
        """From `to_dict`'s form; errors name the missing, unknown or wrong key."""
        keys = ("scale", "degenerate_joints", "foot_pitch_offset_rad")
        if not isinstance(d, dict):
            raise RetargetError(f"{where} must be an object with keys {list(keys)}, got {type(d).__name__}")
        missing, unknown = [k for k in keys if k not in d], sorted(set(d) - set(keys))
        if missing or unknown:
            raise RetargetError(f"{where}: missing keys {missing}, unknown keys {unknown}; valid: {list(keys)}")
        scale = d["scale"]
        if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not np.isfinite(scale) or scale <= 0:
            raise RetargetError(f"{where}['scale'] must be a finite number > 0, got {scale!r}")
        pitch = d["foot_pitch_offset_rad"]
        if (not isinstance(pitch, (list, tuple)) or len(pitch) != 2
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and np.isfinite(x) for x in pitch)):
            raise RetargetError(f"{where}['foot_pitch_offset_rad'] must be two finite numbers (left, right), got {pitch!r}")
        joints = d["degenerate_joints"]
        if not isinstance(joints, (list, tuple)) or not all(isinstance(j, str) for j in joints):
            raise RetargetError(f"{where}['degenerate_joints'] must be a list of joint names, got {joints!r}")
        bad = [j for j in joints if j not in JOINT_INDEX or j == "pelvis"]
        if bad:
            raise RetargetError(f"{where}['degenerate_joints'] names {bad}, not joints with a parent; valid: {list(JOINT_INDEX)[1:]}")
        return cls(float(scale), tuple(joints), (float(pitch[0]), float(pitch[1])))


def clip_statistics(pos_w: np.ndarray, rest_w: np.ndarray, config: RetargetConfig) -> ClipStatistics:
    """The statistics of the clip `pos_w` (T, 21, 3) onto the humanoid's rest pose `rest_w` (21, 3)."""
    return ClipStatistics(
        scale=clip_scale(pos_w, rest_w, config.scale_from),
        degenerate_joints=degenerate_joints(pos_w, rest_w, config.degenerate_bone_fraction),
        foot_pitch_offset_rad=foot_pitch_offsets(pos_w, rest_w) if config.proportions != "source" else (0.0, 0.0),
    )


def pinned_statistics(meta: dict, config: RetargetConfig) -> ClipStatistics | None:
    """The statistics a clip's meta pins (module docstring), or None when it pins none. What
    `config` switches off stays off: scale_from "none" reads as scale 1, proportions "source"
    as no foot pitch offset."""
    if PINNED_KEY not in meta:
        return None
    pinned = ClipStatistics.from_dict(meta[PINNED_KEY])
    return ClipStatistics(
        scale=1.0 if config.scale_from == "none" else pinned.scale,
        degenerate_joints=pinned.degenerate_joints,
        foot_pitch_offset_rad=(0.0, 0.0) if config.proportions == "source" else pinned.foot_pitch_offset_rad,
    )
