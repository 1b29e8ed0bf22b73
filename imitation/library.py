"""Many clips for one tracking policy: gathering, retargeting once, and the library file.

Sources (`gather_clips`):
  * a motion dataset file (cosmo.data.dataset, e.g. data/bandai2.npz), filtered by content,
    style and split (train = D_T, ref = D_R, all);
  * a folder of clip files (every *.npz in it, sorted by name);
  * one clip file, or a list of any of these.
Clips without qpos are retargeted onto the humanoid (sim.retarget, in a process pool) once, and
the library is written as one file, so that every environment process of a run loads the same
retargeted clips in a second instead of retargeting them again:

  library.npz   names str [N], fps float64 [N], methods str [N], starts int64 [N + 1],
                positions float32 [F, 21, 3], qpos float64 [F, nq], qvel float64 [F, nv]
"""

from __future__ import annotations

import hashlib
import json
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from cosmo.data.atomic import atomic_path
from cosmo.data.clip import Clip, load_clip
from cosmo.data.dataset import DATASET_KEYS, load_dataset
from cosmo.data.errors import NPZ_READ_ERRORS
from cosmo.data.split import TRAIN, validation_takes
from imitation.clip_source import ensure_retargeted
from imitation.config import Split, require_choice
from imitation.errors import ImitationError
from sim.retarget.config import RetargetConfig
from sim.retarget.pipeline import RETARGET_VERSION

LIBRARY_KEYS = ("names", "fps", "methods", "starts", "positions", "qpos", "qvel")


class ClipSelectionError(ImitationError):
    """A clip filter that selects nothing or names an unknown label."""


@dataclass(frozen=True)
class ClipFilter:
    """Which clips of a motion dataset to take (empty tuples: no restriction)."""

    content: tuple[str, ...] = ()
    """Content labels to keep (walk, walk-turn-left, ...)."""
    style: tuple[str, ...] = ()
    """Style labels to keep (normal, elderly, ...)."""
    split: Split = "train"
    """"train" (D_T), "fit" (D_T without its validation takes), "val" (the validation takes), "ref"
    (D_R, the held-out bank) or "all" (imitation.config.TrainConfig.split)."""


def is_dataset_file(path: Path) -> bool:
    """Whether an .npz holds a motion dataset (rather than one clip); False for an unreadable file,
    which load_clip then reports as a ClipFormatError naming it."""
    try:
        with np.load(path, allow_pickle=False) as z:
            return all(k in z.files for k in DATASET_KEYS)
    except NPZ_READ_ERRORS:
        return False


def dataset_clips(path: Path, selection: ClipFilter) -> list[tuple[str, Clip]]:
    """(name, clip) of the dataset's clips that pass `selection`; unknown labels and an empty
    result are errors that list what the dataset holds."""
    ds = load_dataset(path)
    for field, values in (("content", selection.content), ("style", selection.style)):
        known = sorted(set(getattr(ds, field).tolist()))
        unknown = [v for v in values if v not in known]
        if unknown:
            raise ClipSelectionError(f"{path}: unknown {field} {unknown}; the dataset has {known}")
    try:
        require_choice(selection.split, Split, "split")
    except ImitationError as exc:
        raise ClipSelectionError(str(exc)) from None
    keep = np.ones(ds.n_clips, dtype=bool)
    if selection.content:
        keep &= np.isin(ds.content, selection.content)
    if selection.style:
        keep &= np.isin(ds.style, selection.style)
    if selection.split in ("fit", "val"):
        validation = validation_takes(ds.names, ds.content, ds.style, ds.split)
        keep &= (ds.split == TRAIN) & (validation if selection.split == "val" else ~validation)
    elif selection.split != "all":
        keep &= ds.split == selection.split
    if not keep.any():
        raise ClipSelectionError(
            f"{path}: no clip has content {list(selection.content) or 'any'}, style {list(selection.style) or 'any'} "
            f"and split {selection.split!r}"
        )
    return [(str(ds.names[i]), ds.to_clip(int(i), str(path))) for i in np.flatnonzero(keep)]


def gather_clips(sources: list[Path], selection: ClipFilter = ClipFilter()) -> list[tuple[str, Clip]]:
    """(name, clip) from dataset files (filtered), folders of clip files and clip files, in order."""
    out: list[tuple[str, Clip]] = []
    for source in sources:
        source = Path(source)
        if source.is_dir():
            files = sorted(source.glob("*.npz"))
            if not files:
                raise ClipSelectionError(f"{source}: the folder holds no clip files (*.npz)")
            out += [(f.stem, load_clip(f)) for f in files]
        elif not source.is_file():
            raise FileNotFoundError(f"clip source not found: {source}")
        elif is_dataset_file(source):
            out += dataset_clips(source, selection)
        else:
            out.append((source.stem, load_clip(source)))
    names = [n for n, _ in out]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ClipSelectionError(f"clip names must be unique across the sources; repeated: {duplicates}")
    return out


MIRROR_SUFFIX = "_mirror"


def mirrored(clip: Clip) -> Clip:
    """The clip's left-right mirror image: reflected through the world's x-z plane (y -> -y) with
    the l_ and r_ joints and the feet's contacts swapped; a real motion of the other handedness.
    No qpos: it is retargeted like any new clip."""
    from cosmo.models.batches import mirror

    positions, contacts = (mirror(clip.positions), None) if clip.contacts is None else mirror(clip.positions, clip.contacts)
    return Clip(positions=positions.astype(np.float32), fps=clip.fps, method=clip.method,
                meta={**clip.meta, "mirrored": not clip.meta.get("mirrored", False)}, contacts=contacts)


def with_mirrors(clips: list[tuple[str, Clip]]) -> list[tuple[str, Clip]]:
    """The clips, then each one's mirror image named NAME_mirror."""
    return [*clips, *((f"{n}{MIRROR_SUFFIX}", mirrored(c)) for n, c in clips)]


SPEED_SUFFIX = "_x"


def time_scaled(clip: Clip, speed: float) -> Clip:
    """The clip played `speed` times as fast at its own frame rate: frame k of the result is the
    source at frame k * speed (joint positions linearly interpolated between the two frames around
    it, contacts taken from the nearer one), so a 1.2x walk covers the same path in 1/1.2 the time
    with a 1.2x cadence. No qpos: it is retargeted like any new clip."""
    if not (np.isfinite(speed) and speed > 0):
        raise ImitationError(f"a clip's speed factor must be a finite number > 0, got {speed!r}")
    n = clip.n_frames
    n_out = int(np.floor((n - 1) / speed + 1e-9)) + 1
    if n_out < 2:
        raise ImitationError(f"a {n}-frame clip played {speed:g}x as fast leaves {n_out} frame(s); it needs at least 2")
    t_src = np.arange(n_out) * speed
    i0 = np.minimum(np.floor(t_src + 1e-9).astype(np.int64), n - 1)
    i1 = np.minimum(i0 + 1, n - 1)
    a = np.clip(t_src - i0, 0.0, 1.0)[:, None, None]
    positions = ((1.0 - a) * clip.positions[i0] + a * clip.positions[i1]).astype(np.float32)
    contacts = None if clip.contacts is None else clip.contacts[np.minimum(np.rint(t_src).astype(np.int64), n - 1)]
    return Clip(positions=positions, fps=clip.fps, method=clip.method,
                meta={**clip.meta, "speed_factor": float(speed) * float(clip.meta.get("speed_factor", 1.0))}, contacts=contacts)


def speed_name(name: str, speed: float) -> str:
    """NAME_x1.2: the name of clip NAME played `speed` times as fast."""
    return f"{name}{SPEED_SUFFIX}{speed:g}"


def with_speeds(clips: list[tuple[str, Clip]], speeds: tuple[float, ...]) -> list[tuple[str, Clip]]:
    """The clips, then, for each factor of `speeds` in turn, every clip played that many times as
    fast (time_scaled), named NAME_x<factor>. No factors: the clips as they are."""
    if len(set(speeds)) != len(speeds) or 1.0 in speeds:
        raise ImitationError(f"speed factors must differ from each other and from 1 (the clips themselves), got {list(speeds)}")
    return [*clips, *((speed_name(n, s), time_scaled(c, s)) for s in speeds for n, c in clips)]


def with_content_speeds(clips: list[tuple[str, Clip]], content_speeds: dict[str, tuple[float, ...]]) -> list[tuple[str, Clip]]:
    """The clips, then, for each content label of `content_speeds` in turn and each of its factors,
    every clip of that content (its meta's "content", as dataset clips carry) at its own speed (not
    a copy with_speeds made) played that many times as fast, named NAME_x<factor>: extra speeds for one kind of motion only (faster runs, say). A
    label no clip carries, or a factor that names a copy already there, is an error."""
    have = sorted({str(c.meta.get("content")) for _, c in clips if c.meta.get("content") is not None})
    unknown = [k for k in content_speeds if k not in have]
    if unknown:
        raise ImitationError(f"content speeds name content {unknown} that no clip has; the clips' contents are {have}")
    names = {n for n, _ in clips}
    out = list(clips)
    for content, speeds in content_speeds.items():
        for s in speeds:
            for n, c in clips:
                if c.meta.get("content") != content or float(c.meta.get("speed_factor", 1.0)) != 1.0:
                    continue
                name = speed_name(n, s)
                if name in names or not (np.isfinite(s) and s > 0) or s == 1.0:
                    raise ImitationError(f"content speed {content}={s:g} makes {name!r}, which is a clip already there "
                                         "or not a speed factor (finite, > 0, other than 1)")
                names.add(name)
                out.append((name, time_scaled(c, s)))
    return out


def retarget_all(
    clips: list[tuple[str, Clip]], workers: int = 1, retarget_config: RetargetConfig | None = None
) -> list[tuple[str, Clip]]:
    """Every clip with qpos/qvel (those without are retargeted, `workers` processes, with
    `retarget_config`, default RetargetConfig())."""
    todo = [i for i, (_, c) in enumerate(clips) if c.qpos is None or c.qvel is None]
    out = list(clips)
    if not todo:
        return out
    one = partial(ensure_retargeted, retarget_config=retarget_config)
    if workers > 1 and len(todo) > 1:
        with ProcessPoolExecutor(workers) as pool:
            done = list(pool.map(one, [clips[i][1] for i in todo], chunksize=4))
    else:
        done = [one(clips[i][1]) for i in todo]
    for i, clip in zip(todo, done):
        out[i] = (clips[i][0], clip)
    return out


def retarget_recipe(retarget_config: RetargetConfig | None = None) -> str:
    """A digest of the retargeting (sim.retarget's version and `retarget_config`, default
    RetargetConfig()): two libraries with the same one retargeted equal positions alike."""
    config = (retarget_config or RetargetConfig()).to_dict()
    return hashlib.sha256(json.dumps([RETARGET_VERSION, config], sort_keys=True, default=str).encode()).hexdigest()[:16]


def reuse_retargeted(clips: list[tuple[str, Clip]], library: Path) -> tuple[list[tuple[str, Clip]], int]:
    """The clips, each without qpos given the qpos/qvel of `library`'s clip of the same name when
    that one's positions are exactly these (a library retargeted by the same retarget_recipe: the
    caller checks that); and how many were. The rest are left to retarget_all."""
    known = {n: c for n, c in load_library(library)}
    out, reused = [], 0
    for name, clip in clips:
        old = known.get(name)
        if clip.qpos is None and old is not None and old.positions.shape == clip.positions.shape and np.array_equal(old.positions, clip.positions):
            clip = Clip(positions=clip.positions, fps=clip.fps, method=clip.method, meta=clip.meta, qpos=old.qpos, qvel=old.qvel,
                        contacts=clip.contacts)
            reused += 1
        out.append((name, clip))
    return out, reused


def save_library(path: Path, clips: list[tuple[str, Clip]]) -> Path:
    """Write retargeted clips as one library file (module docstring), atomically."""
    if not clips:
        raise ImitationError("a clip library needs at least one clip")
    missing = [n for n, c in clips if c.qpos is None or c.qvel is None]
    if missing:
        raise ImitationError(f"library clips must be retargeted (qpos/qvel); these are not: {missing[:5]}")
    lengths = np.array([c.n_frames for _, c in clips])
    arrays = {
        "names": np.array([n for n, _ in clips]),
        "fps": np.array([c.fps for _, c in clips], dtype=np.float64),
        "methods": np.array([c.method for _, c in clips]),
        "starts": np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        "positions": np.concatenate([np.asarray(c.positions, np.float32) for _, c in clips]),
        "qpos": np.concatenate([np.asarray(c.qpos, np.float64) for _, c in clips]),
        "qvel": np.concatenate([np.asarray(c.qvel, np.float64) for _, c in clips]),
    }
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
    return path


def load_library(path: Path) -> list[tuple[str, Clip]]:
    """(name, clip) of a library file; an error names a missing or inconsistent key."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"clip library not found: {path}")
    with np.load(path, allow_pickle=False) as z:
        missing = [k for k in LIBRARY_KEYS if k not in z.files]
        if missing:
            raise ImitationError(f"{path}: not a clip library, missing key(s) {missing} (has {sorted(z.files)})")
        a = {k: z[k] for k in LIBRARY_KEYS}
    starts = a["starts"]
    n = len(a["names"])
    if starts.shape != (n + 1,) or starts[0] != 0 or np.any(np.diff(starts) < 1) or starts[-1] != len(a["qpos"]):
        raise ImitationError(f"{path}: 'starts' does not split the {len(a['qpos'])} frames into {n} clips")
    if not (len(a["positions"]) == len(a["qpos"]) == len(a["qvel"])):
        raise ImitationError(f"{path}: 'positions', 'qpos' and 'qvel' have different frame counts")
    out = []
    for i in range(n):
        s, e = int(starts[i]), int(starts[i + 1])
        clip = Clip(a["positions"][s:e], float(a["fps"][i]), str(a["methods"][i]), {"library": str(path)},
                    qpos=a["qpos"][s:e], qvel=a["qvel"][s:e])
        out.append((str(a["names"][i]), clip))
    return out
