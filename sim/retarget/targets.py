"""IK targets from clip joint positions: per-clip scale, degenerate bones, ground offset.

The targets of frame t are
    target_t = proportion(origin + scale * (fix(positions_t) - origin)) + (0, 0, ground_offset_t)
where
  * `fix` moves the joint at the end of a degenerate (near zero-length) source bone onto the
    line from its parent to its only child, at the humanoid's proportion (CMU BVH clavicles sit
    on the chest);
  * `origin` is the first-frame pelvis projected on the ground, so the ground stays at z = 0 and
    stride lengths scale with the legs (`scale` = humanoid leg length / clip leg length);
  * `proportion` ("humanoid", the default) rebuilds the skeleton with the humanoid's own bone
    lengths while keeping the source's directions, so that the IK need not bend the humanoid to
    reach points its bones cannot, and the pose (segment directions, knee bends) survives:
      - legs are rooted at the hips: the humanoid's hip centre sits on the source's hip centre
        (the pelvis target is placed from it: rigs put their pelvis joint 2-11 cm above the hips,
        the humanoid 5 cm), the hips at the humanoid's rest offsets in the source's pelvis frame;
      - ankles: from the humanoid hip, a blend by the stance weight (the foot's contact labels,
        widened and smoothed) of the *planted* placement, the source's hip -> ankle vector times
        the humanoid's over the source's hip-knee-ankle length on that frame and side (a planted
        foot stays where the source plants it; the leg's extension, so the knee bend, is the
        source's, on legs of unequal length and on generated clips whose bones stretch too), and the *swing* placement, the source's
        thigh and shank directions at the humanoid's bone lengths (exact directions, where a
        thigh : shank ratio unlike the source's would otherwise turn both segments);
      - knees: two-bone solution between the placed hip and ankle with the humanoid's thigh and
        shank, in the source's knee-bend plane (a leg that cannot reach stays straight);
      - spine, chest, neck, head, elbows and wrists are placed from their (already placed)
        parent along the source bone's direction at the humanoid's bone length;
      - clavicles and shoulders, whose placement differs most between rigs (CMU shoulders sit
        17 cm lower on the trunk than the humanoid's), sit at the humanoid's rest offsets in a
        chest frame estimated from the source (up = to the neck, left = between the shoulders);
      - toes: from the ankle at the humanoid's foot length along the source's ankle-toe
        direction, its pitch shifted by a per-side constant so that the source's flat-foot pitch
        (median over frames where ankle and toe are both planted) becomes the humanoid's rest
        pitch (24.8 deg down to the ball): a flat source foot gives a flat humanoid foot.
    "source_ankles" is recipe 1 (pelvis and ankles at the scaled source positions, hips at the
    humanoid's offsets from that pelvis: the hip -> ankle distance changes by the rigs'
    pelvis-to-hip difference, so legs crouch on Bandai and stretch on CMU); kept for comparison.
    "source" skips all this (pure uniform scaling). Everything needed to rebuild the targets from the clip's
positions lies in `TargetFrame` (recorded in clip.meta["retarget"]), so `sim.metrics` can
measure the IK residual against exactly the targets the retargeter used.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.ndimage import gaussian_filter1d, maximum_filter1d

from cosmo.data.skeletons import CANONICAL_PARENTS, JOINT_INDEX, N_JOINTS
from sim.retarget.errors import RetargetError

_LEG_CHAINS = (("l_hip", "l_knee", "l_ankle"), ("r_hip", "r_knee", "r_ankle"))
_TRUNK_CHAIN = ("pelvis", "spine", "chest", "neck")
PROPORTIONS = ("humanoid", "source_ankles", "source")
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
    proportions: str
    """"humanoid" (skeleton rebuilt with the humanoid's bone lengths, legs rooted at the hips),
    "source_ankles" (the same with the pelvis and ankles at the source's positions; recipe 1)
    or "source" (uniform scaling only)."""
    foot_pitch_offset_rad: tuple[float, float]
    """Left, right: added to the source's ankle-toe pitch (rad, positive = toes down)."""
    ground_offset_m: np.ndarray | None
    """(T,) per-frame vertical root offset of the ground correction (m), or None before it."""
    stance_weight: np.ndarray | None = None
    """(T, 2) left, right ("humanoid" legs only): 1 = the ankle keeps the source's hip -> ankle
    vector (a planted foot stays where the source plants it), 0 = the leg takes the source's
    thigh and shank directions at the humanoid's bone lengths (swing); None = all 1."""

    def to_dict(self) -> dict:
        return {
            "scale": self.scale,
            "origin_w": list(self.origin_w),
            "degenerate_joints": list(self.degenerate_joints),
            "proportions": self.proportions,
            "foot_pitch_offset_rad": list(self.foot_pitch_offset_rad),
            "ground_offset_m": None if self.ground_offset_m is None else self.ground_offset_m.tolist(),
            "stance_weight": None if self.stance_weight is None else self.stance_weight.tolist(),
        }

    @classmethod
    def from_dict(cls, d: dict, n_frames: int) -> TargetFrame:
        """From clip.meta["retarget"]["targets"]; errors name the missing or wrong key."""
        for key in ("scale", "origin_w", "degenerate_joints", "proportions", "foot_pitch_offset_rad",
                    "ground_offset_m"):
            if key not in d:
                raise RetargetError(f"meta['retarget']['targets'] lacks key {key!r}")
        offset = d["ground_offset_m"]
        if offset is not None:
            offset = np.asarray(offset, dtype=np.float64)
            if offset.shape != (n_frames,):
                raise RetargetError(
                    f"meta['retarget']['targets']['ground_offset_m'] has {offset.shape} values for {n_frames} frames"
                )
        weight = d.get("stance_weight")  # absent before recipe version 2
        if weight is not None:
            weight = np.asarray(weight, dtype=np.float64)
            if weight.shape != (n_frames, 2):
                raise RetargetError(
                    f"meta['retarget']['targets']['stance_weight'] has shape {weight.shape} for {n_frames} frames"
                )
        unknown = [j for j in d["degenerate_joints"] if j not in JOINT_INDEX]
        if unknown:
            raise RetargetError(f"meta['retarget']['targets']['degenerate_joints'] names unknown joints {unknown}")
        if d["proportions"] not in PROPORTIONS:
            raise RetargetError(f"meta['retarget']['targets']['proportions'] must be one of {PROPORTIONS}")
        return cls(
            float(d["scale"]), tuple(float(x) for x in d["origin_w"]), tuple(d["degenerate_joints"]),
            str(d["proportions"]), tuple(float(x) for x in d["foot_pitch_offset_rad"]), offset, weight,
        )


def target_frame_from_meta(retarget_meta: dict, n_frames: int) -> TargetFrame:
    """The TargetFrame of a clip's meta["retarget"], read by the recipe version that wrote it.

    Version 1 had one "humanoid" recipe, which kept the source pelvis and ankles: it reads as
    "source_ankles", so that a version-1 clip's IK residual is measured against its own targets.
    """
    version = retarget_meta.get("version")
    if version not in (1, 2):
        raise RetargetError(f"meta['retarget']['version'] is {version!r}; this code reads versions 1 and 2")
    if "targets" not in retarget_meta:
        raise RetargetError("meta['retarget'] lacks key 'targets'")
    frame = TargetFrame.from_dict(retarget_meta["targets"], n_frames)
    if version == 1 and frame.proportions == "humanoid":
        frame = replace(frame, proportions="source_ankles")
    return frame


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


#: Stance weights are stored (and applied) rounded to this, so the meta rebuilds them exactly.
STANCE_WEIGHT_QUANTUM = 1e-4


def stance_weights(contacts: np.ndarray, dilate_frames: int, sigma_frames: float) -> np.ndarray:
    """(T, 2) in [0, 1]: each foot's contact labels (T, 2) widened by `dilate_frames` on both
    sides (a foot is anchored from just before touch-down to just after lift-off), then
    Gaussian-smoothed (`sigma_frames`) so the ankle eases between placement and swing."""
    contacts = np.asarray(contacts, dtype=bool)
    if contacts.ndim != 2 or contacts.shape[1] != 2:
        raise RetargetError(f"contacts must have shape [T, 2], got {list(contacts.shape)}")
    wide = contacts.astype(np.float64)
    if dilate_frames > 0:
        wide = maximum_filter1d(wide, size=2 * dilate_frames + 1, axis=0, mode="nearest")
    if sigma_frames > 0 and wide.shape[0] > 1:
        wide = gaussian_filter1d(wide, sigma_frames, axis=0, mode="nearest")
    return np.round(np.clip(wide, 0.0, 1.0) / STANCE_WEIGHT_QUANTUM) * STANCE_WEIGHT_QUANTUM


def ground_origin(pos_w: np.ndarray) -> tuple[float, float, float]:
    """First-frame pelvis projected on the ground plane."""
    p = pos_w[0, JOINT_INDEX["pelvis"]]
    return (float(p[0]), float(p[1]), 0.0)


def make_targets(pos_w: np.ndarray, rest_w: np.ndarray, frame: TargetFrame, knees_flexion_only: bool = True) -> np.ndarray:
    """(T, 21, 3) float64 IK targets of clip positions `pos_w` (T, 21, 3).

    `knees_flexion_only=False` keeps a source knee bent backward on its own side (the humanoid's
    knee only flexes, so the retargeter mirrors it; sim.metrics.limits asks what the source wants).
    """
    pos = np.asarray(pos_w, dtype=np.float64)
    pos = fix_degenerate(pos, rest_w, frame.degenerate_joints)
    origin = np.asarray(frame.origin_w)
    targets = origin + frame.scale * (pos - origin)
    if frame.proportions in ("humanoid", "source_ankles"):
        legs = "hip_rooted" if frame.proportions == "humanoid" else "source_ankles"
        targets = humanoid_proportions(
            targets, rest_w, frame.foot_pitch_offset_rad, legs, frame.stance_weight, knees_flexion_only
        )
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


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Rows of v (..., 3) normalised; rows shorter than 1e-9 take the matching fallback row."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    fb = fallback / np.maximum(np.linalg.norm(fallback, axis=-1, keepdims=True), 1e-12)
    return np.where(n > 1e-9, v / np.maximum(n, 1e-12), fb)


def _frame(up: np.ndarray, left: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations with columns (forward, left, up): up exact, left orthogonalised."""
    z = _unit(up, np.broadcast_to([0.0, 0.0, 1.0], up.shape))
    y = left - np.sum(left * z, axis=-1, keepdims=True) * z
    y = _unit(y, np.cross(z, np.broadcast_to([1.0, 0.0, 0.0], z.shape)))
    x = np.cross(y, z)
    return np.stack([x, y, z], axis=-1)


def humanoid_proportions(
    pos_w: np.ndarray, rest_w: np.ndarray, foot_pitch_offset_rad=(0.0, 0.0), legs: str = "hip_rooted",
    stance_weight: np.ndarray | None = None, knees_flexion_only: bool = True,
) -> np.ndarray:
    """Targets with the humanoid's bone lengths (module docstring), (T, 21, 3).

    `legs`: "hip_rooted" (pelvis placed from the source hips; ankles from the humanoid hips,
    blended by `stance_weight` (T, 2) between the source's hip -> ankle vector times the frame's
    leg-length ratio and the source's thigh and shank directions) or "source_ankles" (pelvis and ankles at the source positions:
    recipe 1).
    """
    J = JOINT_INDEX
    src = pos_w
    out = pos_w.copy()
    rest_offset = rest_w - rest_w[CANONICAL_PARENTS]  # rest_w is world-aligned in the home pose
    rest_len = bone_lengths(rest_w)

    def along(child: str, parent: str, fallback: np.ndarray) -> None:
        d = _unit(src[..., J[child], :] - src[..., J[parent], :], fallback)
        out[..., J[child], :] = out[..., J[parent], :] + rest_len[J[child]] * d

    up = np.broadcast_to([0.0, 0.0, 1.0], src[..., 0, :].shape)
    pelvis_r = _frame(src[..., J["spine"], :] - src[..., J["pelvis"], :], src[..., J["l_hip"], :] - src[..., J["r_hip"], :])
    if legs == "hip_rooted":
        # the humanoid's hip centre on the source's; each ankle keeps its hip -> ankle vector
        src_hip_mid = 0.5 * (src[..., J["l_hip"], :] + src[..., J["r_hip"], :])
        rest_hip_mid = 0.5 * (rest_offset[J["l_hip"]] + rest_offset[J["r_hip"]])
        out[..., J["pelvis"], :] = src_hip_mid - pelvis_r @ rest_hip_mid
    for hip in ("l_hip", "r_hip"):
        out[..., J[hip], :] = out[..., J["pelvis"], :] + pelvis_r @ rest_offset[J[hip]]
    if legs == "hip_rooted":
        for s, side in enumerate(("l", "r")):
            hip, knee, ankle = J[f"{side}_hip"], J[f"{side}_knee"], J[f"{side}_ankle"]
            thigh = np.linalg.norm(src[..., knee, :] - src[..., hip, :], axis=-1)
            shank = np.linalg.norm(src[..., ankle, :] - src[..., knee, :], axis=-1)
            ratio = (rest_len[knee] + rest_len[ankle]) / np.maximum(thigh + shank, 1e-6)
            planted = ratio[..., None] * (src[..., ankle, :] - src[..., hip, :])
            thigh_dir = _unit(src[..., knee, :] - src[..., hip, :], planted)
            shank_dir = _unit(src[..., ankle, :] - src[..., knee, :], planted)
            swing = rest_len[knee] * thigh_dir + rest_len[ankle] * shank_dir
            w = 1.0 if stance_weight is None else stance_weight[..., s, None]
            out[..., ankle, :] = out[..., hip, :] + w * planted + (1.0 - w) * swing
    along("spine", "pelvis", up)
    along("chest", "spine", out[..., J["spine"], :] - out[..., J["pelvis"], :])
    along("neck", "chest", out[..., J["chest"], :] - out[..., J["spine"], :])
    along("head", "neck", out[..., J["neck"], :] - out[..., J["chest"], :])
    chest_r = _frame(
        out[..., J["neck"], :] - out[..., J["chest"], :], src[..., J["l_shoulder"], :] - src[..., J["r_shoulder"], :]
    )
    chest = out[..., J["chest"], :]
    for side in ("l", "r"):
        clav, shoulder = J[f"{side}_clavicle"], J[f"{side}_shoulder"]
        out[..., clav, :] = chest + chest_r @ rest_offset[clav]
        out[..., shoulder, :] = chest + chest_r @ (rest_offset[clav] + rest_offset[shoulder])
        arm_down = -(chest_r[..., :, 2])
        along(f"{side}_elbow", f"{side}_shoulder", arm_down)
        along(f"{side}_wrist", f"{side}_elbow", out[..., J[f"{side}_elbow"], :] - out[..., shoulder, :])
    pelvis_fwd = pelvis_r[..., :, 0]
    for s, side in enumerate(("l", "r")):
        hip, knee, ankle, toe = (J[f"{side}_{n}"] for n in ("hip", "knee", "ankle", "toe"))
        foot = src[..., toe, :] - src[..., ankle, :]
        knee_offset = src[..., knee, :] - src[..., hip if legs == "hip_rooted" else J["pelvis"], :]
        knee_root = out[..., hip if legs == "hip_rooted" else J["pelvis"], :]
        out[..., knee, :] = _two_bone_knee(
            out[..., hip, :], out[..., ankle, :], knee_root + knee_offset, rest_len[knee], rest_len[ankle], pelvis_fwd,
            knees_flexion_only,
        )
        d = _pitched(foot, foot_pitch_offset_rad[s], pelvis_fwd)
        out[..., toe, :] = out[..., ankle, :] + rest_len[toe] * d
    return out


def _two_bone_knee(hip, ankle, knee_src, thigh_m, shank_m, forward, flexion_only: bool = True) -> np.ndarray:
    """Knee at distances thigh/shank from hip/ankle, in the plane of the source knee (..., 3).

    The humanoid's knee only flexes (the knee moves toward `forward`, the pelvis' forward
    direction): with `flexion_only` a source knee bent backward (a few degrees of hyperextension
    of a straight leg) is mirrored to the front, a straight one bends toward `forward`.
    """
    u = _unit(ankle - hip, np.broadcast_to([0.0, 0.0, -1.0], hip.shape))
    dist = np.clip(np.linalg.norm(ankle - hip, axis=-1), abs(thigh_m - shank_m) + 1e-6, thigh_m + shank_m)
    along = (thigh_m**2 - shank_m**2 + dist**2) / (2.0 * dist)
    radius = np.sqrt(np.maximum(thigh_m**2 - along**2, 0.0))
    front = _unit(forward - np.sum(forward * u, axis=-1, keepdims=True) * u, np.cross(u, [0.0, 1.0, 0.0]))
    bend = knee_src - hip
    bend = bend - np.sum(bend * u, axis=-1, keepdims=True) * u
    if flexion_only:
        ahead = np.sum(bend * front, axis=-1, keepdims=True)
        bend = bend - 2.0 * np.minimum(ahead, 0.0) * front
    w = _unit(bend, front)
    return hip + along[..., None] * u + radius[..., None] * w


def foot_pitch(v: np.ndarray) -> np.ndarray:
    """Pitch (rad, positive = pointing down) of ankle-to-toe vectors (..., 3)."""
    return np.arctan2(-v[..., 2], np.linalg.norm(v[..., :2], axis=-1))


def _pitched(v: np.ndarray, delta_rad: float, forward: np.ndarray) -> np.ndarray:
    """Unit vectors of v (..., 3) with their pitch increased by delta_rad (same heading)."""
    horiz = v[..., :2]
    heading = _unit(np.concatenate([horiz, np.zeros_like(v[..., :1])], axis=-1), forward * [1.0, 1.0, 0.0])
    pitch = foot_pitch(v) + delta_rad
    return np.cos(pitch)[..., None] * heading - np.sin(pitch)[..., None] * np.array([0.0, 0.0, 1.0])


#: A frame is flat-footed for a side when its ankle and toe are both within this of their planted heights.
FLAT_FOOT_MARGIN_M = 0.02
#: Fewer flat-footed frames than this: no pitch calibration for that side.
FLAT_FOOT_MIN_FRAMES = 5


def foot_pitch_offsets(pos_w: np.ndarray, rest_w: np.ndarray) -> tuple[float, float]:
    """Per side, humanoid rest foot pitch minus the source's median flat-foot pitch (rad)."""
    rest_pitch = float(foot_pitch(rest_w[JOINT_INDEX["l_toe"]] - rest_w[JOINT_INDEX["l_ankle"]]))
    out = []
    for side in ("l", "r"):
        ankle, toe = pos_w[:, JOINT_INDEX[f"{side}_ankle"]], pos_w[:, JOINT_INDEX[f"{side}_toe"]]
        flat = (ankle[:, 2] < np.percentile(ankle[:, 2], 5.0) + FLAT_FOOT_MARGIN_M) & (
            toe[:, 2] < np.percentile(toe[:, 2], 5.0) + FLAT_FOOT_MARGIN_M
        )
        if flat.sum() < FLAT_FOOT_MIN_FRAMES:
            out.append(0.0)
        else:
            out.append(rest_pitch - float(np.median(foot_pitch(toe[flat] - ankle[flat]))))
    return (out[0], out[1])
