"""A skeleton map inferred from joint names and the skeleton's topology, for rigs no built-in map
covers (Mixamo with or without namespace, Unreal mannequin, iClone / Character Creator, Rokoko,
Xsens MVN, Biovision / CMU variants, SMPL names; twist, finger, face and extra spine bones).

Names only find the ends of the chains, which every convention names alike: the hands ("hand",
"wrist"), the feet ("foot", "ankle"), the toes ("toe", "ball"), the head, each with its side
("Left", "L", "_l", "l_", ...). The topology does the rest:

  * pelvis = the joint where the legs and the spine meet (lowest common ancestor of both feet
    and the head); chest = where the two arms meet (of both hands);
  * an arm is the path from the hand up to the chest: its first joints are the elbow and the
    shoulder, the one next to the chest the clavicle; a leg the path from the foot up to the
    pelvis: knee, then hip;
  * spine = the joint just above the pelvis on the way to the chest, neck = the joint just above
    the chest on the way to the head;
  * joints that only ride along (twist, roll, helper, corrective bones, and joints sitting on
    their parent) are skipped on these paths, unless nothing else is there (Character Creator's
    neck is NeckTwist01).

A rig with fewer joints than the canonical skeleton (no clavicle, one spine joint, no neck) gets
the missing joint as the midpoint of its neighbours (SkeletonMap.midpoints); a foot with no joint
below it (DAZ / Poser-style rigs) gets its toe from its End Site, or estimated from the shank
(SkeletonMap.toes, cosmo.data.toes). The up axis is the
one the head stands above the feet along in the first frame; the unit is left to the loader
(inferred from the body height, recorded in the clip's conversion info).
"""

from __future__ import annotations

import re

import numpy as np

from cosmo.data.errors import SkeletonMappingError
from cosmo.data.fk import forward_kinematics
from cosmo.data.motion import SourceMotion
from cosmo.data.skeletons import CANONICAL_JOINTS, SkeletonMap
from cosmo.data.toes import end_site_is_toe

#: Tokens of joints that only ride along a chain (twist and helper bones, IK targets, end markers).
_RIDERS = {"twist", "roll", "helper", "share", "adjust", "corrective", "bend", "scale", "dummy", "nub", "end",
           "site", "ik", "pole", "target", "ctrl", "aux", "upvec", "prop", "weapon"}
_FINGERS = {"thumb", "index", "middle", "ring", "pinky", "little", "finger", "fingers", "digit", "carpal", "metacarpal"}
_FACE = {"eye", "eyes", "jaw", "brow", "lip", "lips", "teeth", "tongue", "cheek", "nose", "ear", "lid", "face", "mouth"}
_PREFIXES = re.compile(r"^(cc_base_|mixamorig\d*_?|bip\d*_?|def_|mch_|org_|b_|j_|jnt_)", re.I)


def tokens(name: str) -> list[str]:
    """Lower-case word pieces of a joint name, namespace and rig prefixes removed:
    'mixamorig:LeftUpLeg' -> ['left', 'up', 'leg']; 'CC_Base_L_Thigh' -> ['l', 'thigh']."""
    bare = re.split(r"[:|]", name)[-1]
    bare = _PREFIXES.sub("", bare)
    spaced = re.sub(r"(?<=[a-z0-9])(?=[A-Z])|(?<=[A-Z])(?=[A-Z][a-z])", " ", bare)
    spaced = re.sub(r"(?<=[A-Za-z])(?=\d)|(?<=\d)(?=[A-Za-z])", " ", spaced)
    return [t for t in re.split(r"[^A-Za-z0-9]+", spaced.lower()) if t]


def side(name: str) -> str | None:
    """'l', 'r' or None, from tokens like left / l / lf / lft and right / r / rt / rgt."""
    toks = tokens(name)
    left = {"left", "l", "lf", "lft"} & set(toks)
    right = {"right", "r", "rt", "rgt"} & set(toks)
    if left and not right:
        return "l"
    if right and not left:
        return "r"
    return None


def _has(name: str, *words: str) -> bool:
    toks = tokens(name)
    joined = "".join(toks)
    return any(w in toks or (len(w) > 3 and w in joined) for w in words)


def _ancestors(parents: np.ndarray, j: int) -> list[int]:
    out = []
    while j >= 0:
        out.append(j)
        j = int(parents[j])
    return out


def _lca(parents: np.ndarray, joints: list[int]) -> int:
    common = set(_ancestors(parents, joints[0]))
    for j in joints[1:]:
        common &= set(_ancestors(parents, j))
    return max(common, key=lambda k: len(_ancestors(parents, k)))  # the deepest common ancestor


def _path_between(parents: np.ndarray, low: int, high: int) -> list[int]:
    """Joints strictly between `low` and its ancestor `high`, from low upwards."""
    path = []
    j = int(parents[low])
    while j >= 0 and j != high:
        path.append(j)
        j = int(parents[j])
    if j != high:
        raise ValueError("not an ancestor")
    return path


def infer_map(motion: SourceMotion, name: str | None = None) -> SkeletonMap:
    """A SkeletonMap for `motion`'s skeleton (module docstring); SkeletonMappingError, short,
    naming what could not be found, when the rig does not have a recognisable body."""
    names = motion.joint_names
    parents = np.asarray(motion.parents)
    world, _ = forward_kinematics(parents, motion.local_quat_wxyz[:1], motion.local_pos[:1])
    rest = world[0]
    scale = float(np.ptp(rest, axis=0).max()) or 1.0
    seated = [bool(p >= 0 and np.linalg.norm(rest[j] - rest[p]) < 1e-4 * scale) for j, p in enumerate(parents)]
    ignorable = [bool(set(tokens(n)) & (_RIDERS | _FINGERS | _FACE)) for n in names]
    depth = [len(_ancestors(parents, j)) for j in range(len(names))]
    problems = []

    def find(what: str, want_side: str | None, words: tuple[str, ...], exclude: tuple[str, ...] = ()) -> int | None:
        hits = [j for j, n in enumerate(names)
                if not ignorable[j] and _has(n, *words) and not (exclude and _has(n, *exclude)) and side(n) == want_side]
        if not hits:
            problems.append(what)
            return None
        return min(hits, key=lambda j: depth[j])

    hand = {s: find(f"{s}_wrist (a joint named hand or wrist, side {s})", s, ("hand", "wrist")) for s in "lr"}
    foot = {s: find(f"{s}_ankle (a joint named foot or ankle, side {s})", s, ("foot", "ankle"), ("toe", "ball", "heel")) for s in "lr"}
    head = find("head (a joint named head)", None, ("head",), ("top", "end"))
    if problems:
        raise SkeletonMappingError(f"could not find {'; '.join(problems)}")
    assert head is not None and all(v is not None for v in (*hand.values(), *foot.values()))
    pelvis = _lca(parents, [foot["l"], foot["r"], head])
    chest = _lca(parents, [hand["l"], hand["r"]])
    if chest == pelvis or pelvis not in _ancestors(parents, chest) or chest not in _ancestors(parents, head):
        raise SkeletonMappingError(f"the arms ({names[hand['l']]!r}, {names[hand['r']]!r}) do not meet on the spine between the pelvis and the head")

    def chain(low: int, high: int, need: int = 1) -> list[int]:
        """The joints between, riders skipped unless fewer than `need` remain (Character Creator
        names its neck NeckTwist01)."""
        path = [j for j in _path_between(parents, low, high) if not seated[j]]
        main = [j for j in path if not ignorable[j]]
        return main if len(main) >= need else path

    joints: dict[str, str] = {"pelvis": names[pelvis], "chest": names[chest], "head": names[head]}
    midpoints: dict[str, tuple[str, str]] = {}
    synthesized: dict[str, str] = {}
    for part, low, high in (("spine", chest, pelvis), ("neck", head, chest)):
        path = chain(low, high)
        if path:
            joints[part] = names[path[-1]]
        else:
            midpoints[part] = (names[high], names[low])
    skip = [ignorable[j] or seated[j] for j in range(len(names))]
    for s in "lr":
        _limbs(motion, rest, chain, skip, s, (hand[s], foot[s], chest, pelvis), (joints, midpoints, synthesized))
    for c, (a, _b) in midpoints.items():
        joints[c] = a  # a placeholder: SkeletonMap.positions puts the joint between a and b
    up_vec = rest[head] - 0.5 * (rest[foot["l"]] + rest[foot["r"]])
    up = "y" if abs(up_vec[1]) >= abs(up_vec[2]) else "z"
    return SkeletonMap(name or "inferred", {c: joints[c] for c in CANONICAL_JOINTS}, None, up, midpoints, synthesized)


def _limbs(motion: SourceMotion, rest: np.ndarray, chain, skip: list[bool], s: str, ends: tuple[int, int, int, int],
           out: tuple[dict, dict, dict]) -> None:
    """Side `s`'s arm and leg into `out` = (joints, midpoints, synthesized toes), from its ends
    (hand, foot, chest, pelvis); `chain(low, high, need)` gives the joints between two."""
    names = motion.joint_names
    hand, foot, chest, pelvis = ends
    joints, midpoints, synthesized = out
    arm = chain(hand, chest, need=2)
    if len(arm) < 2:
        raise SkeletonMappingError(f"the {'left' if s == 'l' else 'right'} arm {names[hand]!r} has no elbow and shoulder joints above it")
    joints[f"{s}_wrist"], joints[f"{s}_elbow"], joints[f"{s}_shoulder"] = names[hand], names[arm[0]], names[arm[1]]
    if len(arm) >= 3:
        joints[f"{s}_clavicle"] = names[arm[-1]]
    else:
        midpoints[f"{s}_clavicle"] = (names[chest], names[arm[1]])
    leg = chain(foot, pelvis, need=2)
    if len(leg) < 2:
        raise SkeletonMappingError(f"the {'left' if s == 'l' else 'right'} leg {names[foot]!r} has no knee and hip joints above it")
    joints[f"{s}_ankle"], joints[f"{s}_knee"], joints[f"{s}_hip"] = names[foot], names[leg[0]], names[leg[1]]
    joints[f"{s}_toe"], way = _toe(motion, rest, skip, foot, leg[0])
    if way is not None:
        synthesized[f"{s}_toe"] = way


def _toe(motion: SourceMotion, rest: np.ndarray, skip: list[bool], foot: int, knee: int) -> tuple[str, str | None]:
    """The toe joint below `foot` (the shallowest one named toe or ball, else the shallowest joint
    below it) and None; for a foot with no joint below it, the foot and the way its toe is made
    (cosmo.data.toes: from its End Site when that is long enough to be a toe, else estimated)."""
    names, parents = motion.joint_names, np.asarray(motion.parents)
    below = [j for j in range(len(names)) if foot in _ancestors(parents, j)[1:] and not skip[j]]
    toes = [j for j in below if _has(names[j], "toe", "toes", "ball", "toebase")] or below
    if toes:
        return names[min(toes, key=lambda j: len(_ancestors(parents, j)))], None
    shank = float(np.linalg.norm(rest[knee] - rest[foot]))
    return names[foot], ("end_site" if end_site_is_toe(motion.end_sites.get(foot), shank) else "estimated")
