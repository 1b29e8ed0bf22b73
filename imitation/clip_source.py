"""The clip a tracking environment follows: a clip file, retargeted on the fly when it has no qpos."""

from __future__ import annotations

import hashlib
import zipfile
from pathlib import Path

import numpy as np

from cosmo.data.clip import Clip, load_clip
from cosmo.data.contacts import foot_contacts
from cosmo.data.loader import load_motion
from sim.retarget import RetargetConfig, retarget_clip


def file_sha256(path: str | Path) -> str:
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def ensure_retargeted(clip: Clip, retarget_config: RetargetConfig | None = None) -> Clip:
    """The clip itself when it carries qpos/qvel, else its retargeting onto the humanoid
    (sim.retarget.retarget_clip, default RetargetConfig unless one is given)."""
    if clip.qpos is not None and clip.qvel is not None:
        return clip
    return retarget_clip(clip, retarget_config if retarget_config is not None else RetargetConfig()).clip


def load_tracking_clip(path: str | Path, retarget_config: RetargetConfig | None = None) -> Clip:
    """Read and validate a clip file (cosmo.data.clip.load_clip) and retarget it if needed."""
    return ensure_retargeted(load_clip(path), retarget_config)


def load_tracking_clips(path: str | Path, retarget_config: RetargetConfig | None = None) -> list[tuple[str, Clip]]:
    """(name, retargeted clip) of a clip file, or of every clip in a clip-library file
    (imitation.library)."""
    from imitation.library import load_library

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"clip file not found: {path}")
    if is_clip_library(path):
        return load_library(path)
    return [(path.stem, load_tracking_clip(path, retarget_config))]


def is_clip_library(path: str | Path) -> bool:
    """Whether a file is a clip-library file (imitation.library) rather than one clip file (a file
    that is no npz archive is not: load_clip names the problem)."""
    from imitation.library import LIBRARY_KEYS

    try:
        with np.load(path, allow_pickle=False) as z:
            return all(k in z.files for k in LIBRARY_KEYS)
    except (OSError, ValueError, zipfile.BadZipFile):
        return False


def clip_from_motion_file(path: str | Path) -> Clip:
    """A real motion file (BVH / ASF+AMC) as the clip an exporter writes: canonical positions at
    30 fps, foot contacts, no qpos (cosmo.data.loader.load_motion, cosmo.data.contacts)."""
    path = Path(path)
    motion = load_motion(path)
    return Clip(
        positions=motion.positions,
        fps=motion.fps,
        method="mocap",
        meta={"source": path.name, "convert": motion.info},
        contacts=foot_contacts(motion.positions, motion.fps),
    )
