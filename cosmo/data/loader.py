"""One entry point from a motion file of any supported format to canonical motion."""

from __future__ import annotations

from pathlib import Path

from cosmo.data.asf_amc import read_asf_amc
from cosmo.data.bvh import read_bvh
from cosmo.data.convert import TARGET_FPS, CanonicalMotion, canonicalize
from cosmo.data.errors import MotionDataError
from cosmo.data.motion import SourceMotion
from cosmo.data.skeletons import SkeletonMap, detect_map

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
    mapping = skeleton_map if skeleton_map is not None else detect_map(source.joint_names, str(path))
    return canonicalize(source, mapping, unit_m=unit_m, target_fps=fps)
