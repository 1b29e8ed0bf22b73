"""The canonical 21-joint skeleton of docs/DESIGN.md and the maps onto it.

A `SkeletonMap` names, for every canonical joint, the source joint whose
world position it takes, plus the source's length unit and up axis.
Built-in maps cover the Bandai Namco, CMU (31-joint BVH, its 131_xx variant
and native ASF/AMC), LAFAN1 and Mixamo namings; anything else is served by a
user map file (JSON or TOML):

    {"name": "my_rig", "unit": "cm", "up": "y",
     "joints": {"pelvis": "Hips", "spine": "Spine", ... all 21 ...}}

`unit` is a name from `UNITS` or metres per unit as a number; omit it to have
the loader infer it from the body height (reported in the clip's meta). A joint
the rig lacks may be a pair ["a", "b"] (halfway between), and a toe the rig
lacks {"synthesized": "end_site"} or {"synthesized": "estimated"}: made from
the ankle's joint (cosmo.data.toes).
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cosmo.data.errors import SkeletonMappingError

CANONICAL_JOINTS: tuple[str, ...] = (
    "pelvis", "spine", "chest", "neck", "head",
    "l_clavicle", "l_shoulder", "l_elbow", "l_wrist",
    "r_clavicle", "r_shoulder", "r_elbow", "r_wrist",
    "l_hip", "l_knee", "l_ankle", "l_toe",
    "r_hip", "r_knee", "r_ankle", "r_toe",
)
CANONICAL_PARENTS = np.array(
    [-1, 0, 1, 2, 3, 2, 5, 6, 7, 2, 9, 10, 11, 0, 13, 14, 15, 0, 17, 18, 19], dtype=np.int64
)
JOINT_INDEX = {name: i for i, name in enumerate(CANONICAL_JOINTS)}
FOOT_JOINTS = {"left": (JOINT_INDEX["l_ankle"], JOINT_INDEX["l_toe"]),
               "right": (JOINT_INDEX["r_ankle"], JOINT_INDEX["r_toe"])}
N_JOINTS = len(CANONICAL_JOINTS)

#: Metres per unit for the length units a map may name.
UNITS: dict[str, float] = {
    "m": 1.0,
    "dm": 0.1,
    "cm": 0.01,
    "mm": 0.001,
    "inch": 0.0254,
    "cmu": 0.0254 / 0.45,  # CMU's ASF length unit (0.45 inch^-1): 0.056444 m
}
UP_AXES = ("y", "z")
#: How a toe the source lacks is made (cosmo.data.toes): from the foot's End Site, or estimated.
TOE_WAYS = ("end_site", "estimated")


@dataclass(frozen=True)
class SkeletonMap:
    """How one source skeleton maps onto the canonical joints."""

    name: str
    """Map name, recorded in every clip's meta."""
    joints: dict[str, str]
    """Canonical joint name -> source joint name (all 21)."""
    unit_m: float | None
    """Metres per source length unit; None = infer from body height."""
    up: str = "y"
    """Source up axis, one of UP_AXES."""
    midpoints: dict[str, tuple[str, str]] = field(default_factory=dict)
    """Canonical joints the source lacks (a rig without clavicles, with one spine joint, without
    a neck), placed halfway between two source joints; their `joints` entry is then ignored."""
    toes: dict[str, str] = field(default_factory=dict)
    """Toes the source lacks (feet without a toe joint): canonical toe -> one of TOE_WAYS
    (cosmo.data.toes); their `joints` entry names the foot, and the toe is made from it."""

    def source_indices(self, source_joints: tuple[str, ...], path: str = "") -> np.ndarray:
        """Indices of the source joints in canonical order; error names any unmatched joint."""
        lookup = {n: i for i, n in enumerate(source_joints)}
        lookup.update({_strip_namespace(n): i for i, n in enumerate(source_joints)})
        missing = [(c, s) for c, s in self.joints.items() if s not in lookup]
        if missing:
            what = ", ".join(f"{c} (wants {s!r})" for c, s in missing)
            raise SkeletonMappingError(
                f"{path}: map {self.name!r} leaves canonical joint(s) unmatched: {what}. "
                f"Source joints on offer: {list(source_joints)}"
            )
        return np.array([lookup[self.joints[c]] for c in CANONICAL_JOINTS], dtype=np.int64)

    def canonical_positions(self, world: np.ndarray, source_joints: tuple[str, ...], path: str = "") -> np.ndarray:
        """(T, 21, 3) canonical joint positions from the source joints' world positions (T, J, 3)."""
        out = world[:, self.source_indices(source_joints, path)]
        if self.midpoints:
            lookup = {n: i for i, n in enumerate(source_joints)} | {_strip_namespace(n): i for i, n in enumerate(source_joints)}
            for c, (a, b) in self.midpoints.items():
                if a not in lookup or b not in lookup:
                    raise SkeletonMappingError(f"{path}: map {self.name!r} puts {c} between {a!r} and {b!r}, which the source lacks")
                out[:, CANONICAL_JOINTS.index(c)] = 0.5 * (world[:, lookup[a]] + world[:, lookup[b]])
        return out


def _strip_namespace(name: str) -> str:
    return name.rsplit(":", 1)[-1]


def _sided(center: dict[str, str], left: dict[str, str], right: dict[str, str]) -> dict[str, str]:
    joints = dict(center)
    joints.update({f"l_{k}": v for k, v in left.items()})
    joints.update({f"r_{k}": v for k, v in right.items()})
    return {c: joints[c] for c in CANONICAL_JOINTS}


def _limbs(prefix_l: str, prefix_r: str, names: dict[str, str], suffix: bool = False) -> tuple[dict, dict]:
    if suffix:
        return ({k: f"{v}{prefix_l}" for k, v in names.items()}, {k: f"{v}{prefix_r}" for k, v in names.items()})
    return ({k: f"{prefix_l}{v}" for k, v in names.items()}, {k: f"{prefix_r}{v}" for k, v in names.items()})


def _builtin_maps() -> dict[str, SkeletonMap]:
    # the canonical names themselves, in centimetres, Y up: what cosmo.data.bvh_export writes
    maps = {"canonical": SkeletonMap("canonical", {n: n for n in CANONICAL_JOINTS}, UNITS["cm"], "y")}
    l, r = _limbs("_L", "_R", {"clavicle": "Shoulder", "shoulder": "UpperArm", "elbow": "LowerArm",
                              "wrist": "Hand", "hip": "UpperLeg", "knee": "LowerLeg", "ankle": "Foot",
                              "toe": "Toes"}, suffix=True)
    maps["bandai_namco"] = SkeletonMap(
        "bandai_namco", _sided({"pelvis": "Hips", "spine": "Spine", "chest": "Chest", "neck": "Neck", "head": "Head"}, l, r),
        UNITS["cm"], "y")
    l, r = _limbs("Left", "Right", {"clavicle": "Collar", "shoulder": "Shoulder", "elbow": "Elbow",
                                   "wrist": "Wrist", "hip": "Hip", "knee": "Knee", "ankle": "Ankle", "toe": "Toe"})
    maps["cmu_131"] = SkeletonMap(
        "cmu_131", _sided({"pelvis": "Hips", "spine": "Chest", "chest": "Chest2", "neck": "Neck", "head": "Head"}, l, r),
        UNITS["cmu"], "y")
    arm_leg = {"clavicle": "Shoulder", "shoulder": "Arm", "elbow": "ForeArm", "wrist": "Hand",
               "hip": "UpLeg", "knee": "Leg", "ankle": "Foot"}
    l, r = _limbs("Left", "Right", {**arm_leg, "toe": "Toe"})
    maps["lafan1"] = SkeletonMap(
        "lafan1", _sided({"pelvis": "Hips", "spine": "Spine", "chest": "Spine2", "neck": "Neck", "head": "Head"}, l, r),
        UNITS["cm"], "y")
    l, r = _limbs("Left", "Right", {**arm_leg, "toe": "ToeBase"})
    maps["mixamo"] = SkeletonMap(
        "mixamo", _sided({"pelvis": "Hips", "spine": "Spine", "chest": "Spine2", "neck": "Neck", "head": "Head"}, l, r),
        UNITS["cm"], "y")
    # The CMU BVH conversion puts `Neck` at `Spine1` (OFFSET 0 0 0: it drops the ASF thorax
    # length), which would make a zero-length chest-neck bone; `Neck1` is the first joint
    # above the chest with a length, the neck base (cmu_131 names it `Neck`).
    maps["cmu_bvh"] = SkeletonMap(
        "cmu_bvh", _sided({"pelvis": "Hips", "spine": "Spine", "chest": "Spine1", "neck": "Neck1", "head": "Head"}, l, r),
        UNITS["cmu"], "y")
    l, r = _limbs("l", "r", {"clavicle": "clavicle", "shoulder": "humerus", "elbow": "radius", "wrist": "wrist",
                             "hip": "femur", "knee": "tibia", "ankle": "foot", "toe": "toes"})
    maps["cmu_asf"] = SkeletonMap(
        "cmu_asf", _sided({"pelvis": "root", "spine": "upperback", "chest": "thorax", "neck": "lowerneck", "head": "head"}, l, r),
        None, "y")
    return maps


#: Built-in maps, tried in this order when detecting a skeleton (most specific first).
BUILTIN_MAPS: dict[str, SkeletonMap] = _builtin_maps()


def detect_map(source_joints: tuple[str, ...], path: str = "") -> SkeletonMap:
    """The first built-in map that matches every canonical joint, else a clear error."""
    names = set(source_joints) | {_strip_namespace(n) for n in source_joints}
    best, best_missing = None, None
    for m in BUILTIN_MAPS.values():
        missing = [c for c, s in m.joints.items() if s not in names]
        if not missing:
            return m
        if best_missing is None or len(missing) < len(best_missing):
            best, best_missing = m, missing
    assert best is not None and best_missing is not None
    what = ", ".join(f"{c} (wants {best.joints[c]!r})" for c in best_missing)
    raise SkeletonMappingError(
        f"{path}: no built-in skeleton map fits (built-in: {list(BUILTIN_MAPS)}); the closest, "
        f"{best.name!r}, leaves unmatched: {what}. Source joints on offer: {list(source_joints)}. "
        f"Pass a user map file (--map FILE.json|.toml) naming a source joint for every canonical joint."
    )


def parse_unit(value: str | float | int | None, where: str) -> float | None:
    """A unit name from UNITS, a positive number of metres per unit, or None (infer)."""
    if value is None or value == "auto":
        return None
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if value > 0 and np.isfinite(value):
            return float(value)
        raise SkeletonMappingError(f"{where}: unit must be positive metres per unit, got {value}")
    if isinstance(value, str):
        if value in UNITS:
            return UNITS[value]
        try:
            return parse_unit(float(value), where)
        except ValueError:
            pass
    raise SkeletonMappingError(
        f"{where}: unknown unit {value!r}; give one of {list(UNITS)}, 'auto', or metres per unit as a number"
    )


def load_map(path: str | Path) -> SkeletonMap:
    """Read a user map (JSON or TOML); every problem names the key that is wrong."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"skeleton map file not found: {path}")
    try:
        if path.suffix.lower() == ".toml":
            raw = tomllib.loads(path.read_text())
        elif path.suffix.lower() == ".json":
            raw = json.loads(path.read_text())
        else:
            raise SkeletonMappingError(f"{path}: skeleton map must be .json or .toml")
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as exc:
        raise SkeletonMappingError(f"{path}: cannot parse skeleton map: {exc}") from exc
    allowed = {"name", "unit", "up", "joints"}
    unknown = set(raw) - allowed
    if unknown:
        raise SkeletonMappingError(f"{path}: unknown key(s) {sorted(unknown)}; valid keys are {sorted(allowed)}")
    joints = raw.get("joints")  # required: checked right below
    if not isinstance(joints, dict):
        raise SkeletonMappingError(f"{path}: 'joints' must be a table of canonical name -> source joint name")
    bad = sorted(set(joints) - set(CANONICAL_JOINTS))
    if bad:
        raise SkeletonMappingError(f"{path}: unknown canonical joint(s) {bad}; canonical joints are {list(CANONICAL_JOINTS)}")
    absent = [c for c in CANONICAL_JOINTS if c not in joints]
    if absent:
        raise SkeletonMappingError(f"{path}: 'joints' lacks canonical joint(s) {absent}")
    up = raw["up"] if "up" in raw else "y"
    if up not in UP_AXES:
        raise SkeletonMappingError(f"{path}: 'up' must be one of {list(UP_AXES)}, got {up!r}")
    unit = parse_unit(raw["unit"] if "unit" in raw else None, str(path))
    name = raw["name"] if "name" in raw else path.stem
    names, midpoints, toes = _map_joints(joints, str(path))
    return SkeletonMap(str(name), names, unit, up, midpoints, toes)


def _map_joints(joints: dict, path: str) -> tuple[dict[str, str], dict[str, tuple[str, str]], dict[str, str]]:
    """A user map's `joints` table: a source joint name, a pair [a, b] (halfway between), or for a
    toe {"synthesized": way} (made from the foot, cosmo.data.toes) per canonical joint."""
    midpoints, toes = {}, {}
    for c in CANONICAL_JOINTS:
        value = joints[c]
        if isinstance(value, list):
            if len(value) != 2 or not all(isinstance(v, str) for v in value):
                raise SkeletonMappingError(f"{path}: joint {c!r} must be a source joint name or a pair [a, b] (halfway between), got {value!r}")
            midpoints[c] = (value[0], value[1])
        elif isinstance(value, dict) and c in ("l_toe", "r_toe"):
            if set(value) != {"synthesized"} or value["synthesized"] not in TOE_WAYS:
                raise SkeletonMappingError(f"{path}: joint {c!r} as a table must be {{\"synthesized\": way}} with way one of "
                                           f"{list(TOE_WAYS)}, got {value!r}")
            toes[c] = str(value["synthesized"])
        elif not isinstance(value, str):
            raise SkeletonMappingError(f"{path}: joint {c!r} must be a source joint name or a pair [a, b], got {value!r}")
    for c in toes:
        if not isinstance(joints[f"{c[0]}_ankle"], str):
            raise SkeletonMappingError(f"{path}: joint {c!r} is made from the foot, so '{c[0]}_ankle' must name a source joint")
    names = {c: (joints[c][0] if c in midpoints else joints[f"{c[0]}_ankle"] if c in toes else str(joints[c])) for c in CANONICAL_JOINTS}
    return names, midpoints, toes
