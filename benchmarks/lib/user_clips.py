"""Bring your own generator: a folder of clips, one per evaluation pair and seed, scored as a row of
the physical benchmark (physical_plausibility.py --clips-dir) and of generation_quality's kinematic study.

The folder holds `pNN_sS.<ext>` for pair NN (its index in the pair file, benchmarks/pairs.json: from
its `start` state to its `end` state) and seed S, each a clip file (.npz, docs/DESIGN.md's format) or
a motion file that cosmo.data reads (.bvh, .amc: any rig its maps fit or infer, any unit and frame
rate). Each is converted once, at the edge, to the canonical 21 joints at 30 fps (a clip file of
another rate resampled linearly), its foot contacts found as the built-in methods' are
(cosmo.data.contacts); the physical benchmark writes them into its cache and puts the row through the
same stages as the built-in methods. A file named otherwise, a pair index beyond the pair file, or an
unreadable file is an error that names it; nothing is written for a folder that fails.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

import numpy as np

#: A file of the folder: pair NN, seed S, a supported suffix.
NAME = re.compile(r"^p(?P<pair>\d+)_s(?P<seed>\d+)\.(?P<ext>npz|bvh|amc)$", re.IGNORECASE)
FPS = 30.0


class UserClipsError(ValueError):
    """A --clips-dir folder that cannot be scored: its problem, named."""


def canonical_clip(path: Path, method: str):
    """The file as a canonical 30 fps clip (cosmo.data.clip.Clip) with foot contacts."""
    from cosmo.data.clip import Clip, load_clip
    from cosmo.data.contacts import foot_contacts
    from cosmo.data.loader import load_motion
    from imitation.library import time_scaled

    if path.suffix.lower() == ".npz":
        clip = load_clip(path)  # at 30 fps: frame k is the source at k / 30 s, i.e. played fps / 30 times as fast
        at_30 = clip if clip.fps == FPS else time_scaled(clip, float(clip.fps) / FPS)
        positions, info = at_30.positions.astype(np.float64), {"source_fps": float(clip.fps)}
    else:
        motion = load_motion(path)
        positions, info = motion.positions.astype(np.float64), motion.info
    if len(positions) < 2:
        raise UserClipsError(f"{path}: {len(positions)} frame(s) at 30 fps; a clip to score needs at least 2")
    return Clip(positions.astype(np.float32), FPS, "user", {"method": method, "source": path.name, "conversion": info},
                contacts=foot_contacts(positions, FPS))


def read_folder(folder: Path, method: str, n_pairs: int) -> list[tuple[int, int, Path, object]]:
    """(pair, seed, file, canonical clip) of the folder's files, in pair and seed order (module
    docstring); `n_pairs`: how many pairs the run scores (a file of a later pair is an error)."""
    if not folder.is_dir():
        raise UserClipsError(f"--clips-dir {folder}: no such folder")
    files = sorted(f for f in folder.iterdir() if f.is_file() and not f.name.startswith("."))
    bad = [f.name for f in files if not NAME.match(f.name)]
    if bad:
        raise UserClipsError(f"--clips-dir {folder}: {bad} are not named pNN_sS.npz|bvh|amc (pair NN of the pair file, seed S)")
    if not files:
        raise UserClipsError(f"--clips-dir {folder}: the folder holds no clips (pNN_sS.npz|bvh|amc)")
    parsed = [(int(NAME.match(f.name)["pair"]), int(NAME.match(f.name)["seed"]), f) for f in files]
    beyond = sorted(f.name for p, _, f in parsed if p >= n_pairs)
    if beyond:
        raise UserClipsError(f"--clips-dir {folder}: {beyond} name pairs beyond the {n_pairs} this run scores (p00..p{n_pairs - 1:02d})")
    seen: dict[tuple[int, int], str] = {}
    for p, s, f in parsed:
        if (p, s) in seen:
            raise UserClipsError(f"--clips-dir {folder}: {seen[(p, s)]} and {f.name} are both pair {p}, seed {s}")
        seen[(p, s)] = f.name
    try:
        return [(p, s, f, canonical_clip(f, method)) for p, s, f in sorted(parsed)]
    except UserClipsError:
        raise
    except Exception as exc:  # a malformed file: name it
        raise UserClipsError(f"--clips-dir {folder}: cannot read it: {exc}") from exc


def user_clips(folder: Path, method: str, n_pairs: int, cache: Path) -> list[dict]:
    """Job specs {method, pair, seed, clip} of the physical benchmark for the folder's files, converted
    into `cache`/clips (every file read before any is written: a folder that fails writes nothing)."""
    from cosmo.data.clip import save_clip

    clips = read_folder(folder, method, n_pairs)
    out = cache / "clips"
    specs = []
    for p, s, f, clip in clips:
        key = hashlib.sha256(method.encode() + f.read_bytes()).hexdigest()[:16]
        path = out / f"{method}_p{p:02d}_{s}-{key}.npz"
        if not path.is_file():
            save_clip(path, clip)
        specs.append({"method": method, "pair": p, "seed": s, "clip": str(path)})
    return specs
