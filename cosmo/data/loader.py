"""One entry point from a motion file of any supported format to canonical motion."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cosmo.data.asf_amc import read_asf_amc
from cosmo.data.automap import infer_map
from cosmo.data.bvh import read_bvh
from cosmo.data.convert import TARGET_FPS, CanonicalMotion, canonicalize
from cosmo.data.errors import MotionDataError, SkeletonMappingError
from cosmo.data.motion import SourceMotion
from cosmo.data.skeletons import CANONICAL_JOINTS, SkeletonMap, detect_map

SUFFIXES = (".bvh", ".amc")


def read_source(path: str | Path) -> SourceMotion:
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".bvh":
        return read_bvh(path)
    if suffix == ".amc":
        return read_asf_amc(path)
    raise MotionDataError(f"{path}: unsupported motion file type {suffix!r}; supported: {list(SUFFIXES)}")


def load_motion(
    path: str | Path,
    skeleton_map: SkeletonMap | None = None,
    unit_m: float | None = None,
    fps: float = TARGET_FPS,
) -> CanonicalMotion:
    """Read, map and convert a motion file to canonical world motion at `fps`."""
    source = read_source(path)
    mapping = skeleton_map if skeleton_map is not None else find_map(source)
    motion = canonicalize(source, mapping, unit_m=unit_m, target_fps=fps)
    check_converted(motion.positions, path)
    if mapping.name == INFERRED:
        motion.info["inferred_map"] = map_record(mapping)
    return motion


INFERRED = "inferred"
#: No joint of human motion is this far from the origin (m); beyond it a value overflowed or is garbage.
MAX_ABS_POSITION_M = 1.0e4


def check_converted(positions: np.ndarray, path: str | Path) -> None:
    """MotionDataError naming the first bad frame and joint where converted positions are not
    finite or are beyond MAX_ABS_POSITION_M (finite channel values such as 1e308 can overflow in
    the unit scaling, the forward kinematics or the resampling)."""
    bad = ~np.isfinite(positions) | (np.abs(np.nan_to_num(positions, nan=0.0)) > MAX_ABS_POSITION_M)
    if bad.any():
        frame, joint, _ = np.argwhere(bad)[0]
        raise MotionDataError(
            f"{path}: joint {CANONICAL_JOINTS[joint]!r} at frame {frame} is {positions[frame, joint].tolist()} m after conversion "
            f"(not finite or beyond {MAX_ABS_POSITION_M:g} m): the file holds a channel value too large to be motion"
        )


def find_map(source: SourceMotion) -> SkeletonMap:
    """The first built-in map that fits the skeleton, else one inferred from its names and
    topology (cosmo.data.automap); a short error naming what is missing when neither works."""
    try:
        return detect_map(source.joint_names, source.source_path)
    except SkeletonMappingError:
        pass
    try:
        return infer_map(source, INFERRED)
    except SkeletonMappingError as exc:
        root = source.joint_names[int(np.flatnonzero(np.asarray(source.parents) < 0)[0])]
        raise SkeletonMappingError(
            f"{source.source_path}: skeleton of {len(source.joint_names)} joints (root {root!r}) fits no built-in map "
            f"and cannot be mapped from its names: {exc}. Write a map to edit with "
            f"`python -m cosmo.data map {source.source_path} --out map.json`, then pass --map map.json"
        ) from None


def map_record(mapping: SkeletonMap) -> dict:
    """A map as the user-map file format (load_map reads it back): midpoints as [a, b] pairs, toes
    made from the foot as {"synthesized": way}."""
    joints = {c: list(mapping.midpoints[c]) if c in mapping.midpoints else {"synthesized": mapping.toes[c]} if c in mapping.toes
              else mapping.joints[c] for c in mapping.joints}
    record: dict = {"name": mapping.name, "up": mapping.up, "joints": joints}
    if mapping.unit_m is not None:
        record["unit"] = mapping.unit_m
    return record
