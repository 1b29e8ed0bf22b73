"""Retargeting fidelity: does the humanoid hold the source's pose? (pure numpy)

Measured against the source clip's own joint positions, never against the IK's targets (the
targets are the retargeter's own intermediate output, and the IK residual against them only
says the solver converged). Per frame, for the humanoid's canonical body origins (forward
kinematics of qpos) and the source joints:

  * segment direction error (deg): the angle between the unit vectors parent -> child of the
    same segment (thigh = hip -> knee, shank = knee -> ankle, upper arm = shoulder -> elbow,
    forearm = elbow -> wrist, the three spine segments pelvis -> spine -> chest -> neck, the
    neck (neck -> head) and the foot (ankle -> toe));
  * bend error (deg): |interior angle of the humanoid - interior angle of the source| at the
    knees and elbows (the angle between the joint's two bones: 180 = straight).

Directions and bends do not depend on bone lengths or on the source's scale, so they compare
skeletons of different proportions directly. Reported as means over frames (and both sides),
per segment group, with the worst single-frame value.
"""

from __future__ import annotations

import numpy as np

from cosmo.data.skeletons import JOINT_INDEX

#: Segment groups: name -> (parent joint, child joint) pairs (both sides where there are two).
SEGMENTS: dict[str, tuple[tuple[str, str], ...]] = {
    "thigh": (("l_hip", "l_knee"), ("r_hip", "r_knee")),
    "shank": (("l_knee", "l_ankle"), ("r_knee", "r_ankle")),
    "foot": (("l_ankle", "l_toe"), ("r_ankle", "r_toe")),
    "upper_arm": (("l_shoulder", "l_elbow"), ("r_shoulder", "r_elbow")),
    "forearm": (("l_elbow", "l_wrist"), ("r_elbow", "r_wrist")),
    "spine": (("pelvis", "spine"), ("spine", "chest"), ("chest", "neck")),
    "neck": (("neck", "head"),),
}
#: Interior angles: name -> (proximal, joint, distal) triples, left and right.
BENDS: dict[str, tuple[tuple[str, str, str], ...]] = {
    "knee": (("l_hip", "l_knee", "l_ankle"), ("r_hip", "r_knee", "r_ankle")),
    "elbow": (("l_shoulder", "l_elbow", "l_wrist"), ("r_shoulder", "r_elbow", "r_wrist")),
}
#: The segment groups whose mean direction error the retargeting acceptance bounds (issue 11).
JUDGED_SEGMENTS = ("thigh", "shank", "upper_arm", "forearm", "spine")


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def _angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle (deg) between vectors a and b (..., 3), robust near 0 and 180 (atan2 form)."""
    a, b = _unit(a), _unit(b)
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1)))


def segment_direction_error_deg(source_w: np.ndarray, humanoid_w: np.ndarray, pairs) -> np.ndarray:
    """(T, len(pairs)) angle between each segment's direction on the humanoid and on the source."""
    p = [JOINT_INDEX[a] for a, _ in pairs]
    c = [JOINT_INDEX[b] for _, b in pairs]
    return _angle_deg(humanoid_w[:, c] - humanoid_w[:, p], source_w[:, c] - source_w[:, p])


def interior_angle_deg(pos_w: np.ndarray, triples) -> np.ndarray:
    """(T, len(triples)) angle (deg) at the middle joint between its two bones (180 = straight)."""
    a = [JOINT_INDEX[x] for x, _, _ in triples]
    j = [JOINT_INDEX[x] for _, x, _ in triples]
    b = [JOINT_INDEX[x] for _, _, x in triples]
    return _angle_deg(pos_w[:, a] - pos_w[:, j], pos_w[:, b] - pos_w[:, j])


def fidelity(source_w: np.ndarray, humanoid_w: np.ndarray) -> dict:
    """Direction and bend errors of humanoid body origins (T, 21, 3) against source joints (T, 21, 3).

    Returns {"direction_deg": {segment: mean}, "direction_max_deg": {segment: max},
    "bend_deg": {knee, elbow: mean |humanoid - source|}, "bend_max_deg": {...},
    "source_bend_deg" / "humanoid_bend_deg": {knee, elbow: mean interior angle},
    "judged_direction_deg": the worst mean over JUDGED_SEGMENTS}.
    """
    source_w = np.asarray(source_w, dtype=np.float64)
    humanoid_w = np.asarray(humanoid_w, dtype=np.float64)
    if source_w.shape != humanoid_w.shape or source_w.ndim != 3 or source_w.shape[1:] != (len(JOINT_INDEX), 3):
        raise ValueError(f"fidelity needs two (T, 21, 3) arrays of the same shape, got {source_w.shape} and {humanoid_w.shape}")
    out: dict = {"direction_deg": {}, "direction_max_deg": {}, "bend_deg": {}, "bend_max_deg": {},
                 "source_bend_deg": {}, "humanoid_bend_deg": {}}
    for name, pairs in SEGMENTS.items():
        err = segment_direction_error_deg(source_w, humanoid_w, pairs)
        out["direction_deg"][name] = float(err.mean())
        out["direction_max_deg"][name] = float(err.max())
    for name, triples in BENDS.items():
        src = interior_angle_deg(source_w, triples)
        hum = interior_angle_deg(humanoid_w, triples)
        out["bend_deg"][name] = float(np.abs(hum - src).mean())
        out["bend_max_deg"][name] = float(np.abs(hum - src).max())
        out["source_bend_deg"][name] = float(src.mean())
        out["humanoid_bend_deg"][name] = float(hum.mean())
    out["judged_direction_deg"] = max(out["direction_deg"][s] for s in JUDGED_SEGMENTS)
    return out


def stance_slide_mm(pos_w: np.ndarray, contacts: np.ndarray) -> float:
    """Mean horizontal displacement (mm/frame) of a foot's ankle and toe over the frame pairs in
    which that foot is in contact in both frames (`contacts` (T, 2): left, right); 0 if none."""
    pos_w = np.asarray(pos_w, dtype=np.float64)
    contacts = np.asarray(contacts, dtype=bool)
    steps = []
    for side, prefix in enumerate(("l", "r")):
        both = contacts[:-1, side] & contacts[1:, side]
        for joint in (f"{prefix}_ankle", f"{prefix}_toe"):
            xy = pos_w[:, JOINT_INDEX[joint], :2]
            steps.append(np.linalg.norm(np.diff(xy, axis=0), axis=-1)[both])
    steps = np.concatenate(steps) if steps else np.zeros(0)
    return float(1e3 * steps.mean()) if steps.size else 0.0
