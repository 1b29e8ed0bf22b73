"""Toes for feet without a toe joint (DAZ / Poser-style rigs, whose feet end in an End Site).

cosmo.data.automap picks one of two ways per foot and records it in the map (SkeletonMap.toes);
the clip's conversion info names it again (`synthesized_toes`):

  * "end_site": the foot's End Site, the point the rig itself puts ahead of the ankle, moved by the
    recorded foot rotation: toe = ankle + R_foot offset. It is the rig's own data, as exact as a
    toe joint at that place, and it enters the ground estimate as a toe joint would.
  * "estimated": the foot has no End Site, or one shorter than END_SITE_MIN_RATIO x the shank (a
    marker at the ankle, as the Bandai files write for every end). The toe is TOE_SHANK_RATIO x the
    shank (knee to ankle) from the ankle, pointing along the body's heading (the hips' right-to-left
    axis crossed with the up axis, which assumes a right-handed file) turned TOE_OUT_DEG outwards
    and tipped TOE_PITCH_DEG below the ground plane. That direction is fixed in the foot's own
    frame from the stance frames (the ankle in the lowest STANCE_PERCENTILE % of its heights, where
    a foot stands flat) and then turns with the recorded foot rotation, so the toe follows the
    ankle's flexion (a file whose toeless feet carry no rotation gets a toe that turns with the shank). It is a guess and stays out
    of the ground estimate: the foot counts there as its ankle, lowered by ANKLE_HEIGHT_RATIO x the
    shank (the same proportions: the height at which the estimated toe of a flat foot touches the
    ground).

The proportions are the Bandai Namco skeleton's (one skeleton for all its files): ankle to toe
11.75 cm over knee to ankle 40.99 cm, and the ankle-to-toe line 39.6 degrees below the ground plane
in stance; the toe-out is the median over its walks (which range from -10 to 18 degrees with the
style). The CMU skeletons have 0.25-0.33 and about 15 degrees (a lower ankle joint), so on other
rigs an estimated toe can be several centimetres off, and the ground with it.
"""

from __future__ import annotations

import numpy as np

from cosmo.data.errors import SkeletonMappingError
from cosmo.data.motion import SourceMotion
from cosmo.data.rotations import quat_conj, quat_rotate
from cosmo.data.skeletons import JOINT_INDEX, SkeletonMap

TOE_SHANK_RATIO = 0.287
TOE_PITCH_DEG = 39.6
TOE_OUT_DEG = 10.0
ANKLE_HEIGHT_RATIO = TOE_SHANK_RATIO * float(np.sin(np.radians(TOE_PITCH_DEG)))
END_SITE_MIN_RATIO = 0.1
STANCE_PERCENTILE = 30.0


def shank_length(knee: np.ndarray, ankle: np.ndarray) -> float:
    """Median knee-to-ankle distance over frames ((T, 3) each)."""
    return float(np.median(np.linalg.norm(knee - ankle, axis=-1)))


def end_site_is_toe(offset: np.ndarray | None, shank: float) -> bool:
    """Whether an End Site offset is long enough to be a toe rather than a marker at the ankle."""
    return offset is not None and float(np.linalg.norm(offset)) >= END_SITE_MIN_RATIO * shank


def estimated_toe(ankle: np.ndarray, knee: np.ndarray, hips: tuple[np.ndarray, np.ndarray], foot_quat: np.ndarray,
                  up: np.ndarray, side: str) -> np.ndarray:
    """(T, 3) toe positions ahead of `ankle` (module docstring); hips = (left hip, right hip), side "l" or "r"."""
    left = hips[0] - hips[1]
    left -= (left @ up)[:, None] * up
    left /= np.maximum(np.linalg.norm(left, axis=-1, keepdims=True), 1e-12)
    forward = np.cross(left, up)
    pitch, out = np.radians(TOE_PITCH_DEG), np.radians(TOE_OUT_DEG) * (1.0 if side == "l" else -1.0)
    direction = np.cos(pitch) * (np.cos(out) * forward + np.sin(out) * left) - np.sin(pitch) * up
    height = ankle @ up
    stance = height <= np.percentile(height, STANCE_PERCENTILE)
    local = quat_rotate(quat_conj(foot_quat[stance]), direction[stance]).mean(axis=0)
    local /= max(float(np.linalg.norm(local)), 1e-12)
    return ankle + TOE_SHANK_RATIO * shank_length(knee, ankle) * quat_rotate(foot_quat, local)


def place_toes(p: np.ndarray, world_quat: np.ndarray, motion: SourceMotion, skeleton_map: SkeletonMap) -> dict:
    """Put the toes the map synthesizes into `p` ((T, 21, 3), source axes and units, in place),
    given the source joints' world rotations (T, J, 4); what was done, per toe, for the clip's info."""
    lookup = {n: i for i, n in enumerate(motion.joint_names)} | {n.rsplit(":", 1)[-1]: i for i, n in enumerate(motion.joint_names)}
    up = np.eye(3)[1 if skeleton_map.up == "y" else 2]
    done = {}
    for toe, how in skeleton_map.toes.items():
        s = toe[0]
        foot_name = skeleton_map.joints[f"{s}_ankle"]
        foot = lookup[foot_name]
        ankle, knee = p[:, JOINT_INDEX[f"{s}_ankle"]], p[:, JOINT_INDEX[f"{s}_knee"]]
        if how == "end_site":
            if foot not in motion.end_sites:
                raise SkeletonMappingError(f"{motion.source_path}: map {skeleton_map.name!r} takes {toe} from the End Site of "
                                           f"{foot_name!r}, which has none")
            p[:, JOINT_INDEX[toe]] = ankle + quat_rotate(world_quat[:, foot], motion.end_sites[foot])
        else:
            hips = (p[:, JOINT_INDEX["l_hip"]], p[:, JOINT_INDEX["r_hip"]])
            p[:, JOINT_INDEX[toe]] = estimated_toe(ankle, knee, hips, world_quat[:, foot], up, s)
        done[toe] = {"how": how, "foot": foot_name, "in_ground_estimate": how == "end_site",
                     "length": float(np.median(np.linalg.norm(p[:, JOINT_INDEX[toe]] - ankle, axis=-1)))}
    return done


def foot_heights(p: np.ndarray, toes: dict[str, str]) -> np.ndarray:
    """(T, k) heights of the points the feet stand on, from canonical positions (Z up): each ankle
    and its toe, or for a foot whose toe is estimated its ankle lowered by ANKLE_HEIGHT_RATIO x the shank."""
    cols = []
    for s in "lr":
        ankle = p[:, JOINT_INDEX[f"{s}_ankle"]]
        if toes.get(f"{s}_toe") == "estimated":
            cols.append(ankle[:, 2] - ANKLE_HEIGHT_RATIO * shank_length(p[:, JOINT_INDEX[f"{s}_knee"]], ankle))
        else:
            cols += [ankle[:, 2], p[:, JOINT_INDEX[f"{s}_toe"], 2]]
    return np.stack(cols, axis=1)
