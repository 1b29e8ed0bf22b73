"""The motion dataset file: every clip of a build, canonical 21 joints, 30 fps.

Stored as one .npz (written atomically) with keys:
  positions   float32 [N, 21, 3]  all clips' frames, concatenated
  contacts    bool    [N, 2]      left/right foot contact per frame
  clip_starts int64   [C + 1]     clip c spans frames clip_starts[c]:clip_starts[c+1]
  names, content, style, split  str [C]
  fps         float scalar
  meta        str (JSON): build command, split rule, per-clip conversion info, failures
"""

from __future__ import annotations

import difflib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosmo.data.atomic import atomic_path
from cosmo.data.clip import Clip
from cosmo.data.errors import NPZ_READ_ERRORS, DatasetError
from cosmo.data.skeletons import N_JOINTS
from cosmo.data.split import SPLITS

DATASET_KEYS = ("positions", "contacts", "clip_starts", "names", "content", "style", "split", "fps", "meta")
WINDOW_LENGTH = 120


@dataclass
class MotionDataset:
    """All clips of a build, with their labels and split."""

    positions: np.ndarray
    contacts: np.ndarray
    clip_starts: np.ndarray
    names: np.ndarray
    content: np.ndarray
    style: np.ndarray
    split: np.ndarray
    fps: float
    meta: dict

    # -- clips ---------------------------------------------------------------
    @property
    def n_clips(self) -> int:
        return len(self.names)

    def clip_lengths(self) -> np.ndarray:
        return np.diff(self.clip_starts)

    def clip_index(self, name: str) -> int:
        hits = np.flatnonzero(self.names == name)
        if hits.size == 0:
            close = difflib.get_close_matches(name, [str(n) for n in self.names], n=5)
            raise DatasetError(
                f"no clip named {name!r} in the dataset ({self.n_clips} clips)"
                + (f"; close names: {close}" if close else f"; e.g. {list(self.names[:5])}")
            )
        return int(hits[0])

    def clip_positions(self, i: int) -> np.ndarray:
        return self.positions[self.clip_starts[i] : self.clip_starts[i + 1]]

    def clip_contacts(self, i: int) -> np.ndarray:
        return self.contacts[self.clip_starts[i] : self.clip_starts[i + 1]]

    def indices(self, split: str | None = None) -> np.ndarray:
        """Clip indices of one split ('train' = D_T, 'ref' = D_R) or all."""
        if split is None:
            return np.arange(self.n_clips)
        if split not in SPLITS:
            raise DatasetError(f"unknown split {split!r}; valid: {list(SPLITS)}")
        return np.flatnonzero(self.split == split)

    def to_clip(self, i: int, dataset_path: str = "") -> Clip:
        """Clip i in the docs/DESIGN.md clip format (method 'mocap')."""
        info = self.meta["clips"][i] if "clips" in self.meta else {}
        meta = {
            "dataset": dataset_path,
            "clip": str(self.names[i]),
            "content": str(self.content[i]),
            "style": str(self.style[i]),
            "split": str(self.split[i]),
            "conversion": info,
        }
        return Clip(self.clip_positions(i).copy(), self.fps, "mocap", meta, contacts=self.clip_contacts(i).copy())

    def subset(self, indices: np.ndarray, meta: dict | None = None) -> MotionDataset:
        """A dataset of the clips `indices` only (in that order), labels and splits kept; `meta`
        replaces the build's meta (the per-clip conversion info of the kept clips is kept)."""
        indices = np.asarray(indices, dtype=np.int64)
        if indices.size == 0:
            raise DatasetError("a subset needs at least one clip")
        lengths = self.clip_lengths()[indices]
        rows = np.concatenate([np.arange(self.clip_starts[i], self.clip_starts[i + 1]) for i in indices])
        kept_meta = dict(meta if meta is not None else self.meta)
        if "clips" in self.meta:
            kept_meta["clips"] = [self.meta["clips"][int(i)] for i in indices]
        return MotionDataset(
            positions=self.positions[rows],
            contacts=self.contacts[rows],
            clip_starts=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
            names=self.names[indices],
            content=self.content[indices],
            style=self.style[indices],
            split=self.split[indices],
            fps=self.fps,
            meta=kept_meta,
        )

    # -- windows -------------------------------------------------------------
    def window_index(self, split: str | None = None, length: int = WINDOW_LENGTH, stride: int = 30) -> np.ndarray:
        """(M, 2) int64 rows (clip index, start frame) of every window of `length`
        frames at `stride`, within single clips of the split."""
        if length < 1 or stride < 1:
            raise DatasetError(f"window length and stride must be >= 1, got {length}, {stride}")
        rows = []
        lengths = self.clip_lengths()
        for c in self.indices(split):
            starts = np.arange(0, lengths[c] - length + 1, stride)
            rows.append(np.stack([np.full(starts.size, c), starts], axis=1))
        return np.concatenate(rows).astype(np.int64) if rows else np.zeros((0, 2), np.int64)

    def window_rows(self, index: np.ndarray, length: int = WINDOW_LENGTH) -> np.ndarray:
        """(M, length) frame indices (into positions / contacts) of the windows in `index`."""
        index = np.asarray(index, dtype=np.int64).reshape(-1, 2)
        lengths = self.clip_lengths()
        if np.any(index[:, 1] + length > lengths[index[:, 0]]) or np.any(index[:, 1] < 0):
            raise DatasetError("a window runs past the end of its clip")
        frames = self.clip_starts[index[:, 0]] + index[:, 1]
        return frames[:, None] + np.arange(length)[None]

    def windows(self, index: np.ndarray, length: int = WINDOW_LENGTH) -> np.ndarray:
        """(M, length, 21, 3) float32 positions of the windows in `index` (computed on the fly)."""
        return self.positions[self.window_rows(index, length)]

    # -- file ----------------------------------------------------------------
    def save(self, path: str | Path, compressed: bool = False) -> Path:
        """Write the dataset file atomically (`compressed`: deflate, for files shipped in the repo)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {
            "positions": self.positions.astype(np.float32),
            "contacts": self.contacts.astype(bool),
            "clip_starts": self.clip_starts.astype(np.int64),
            "names": self.names.astype(str),
            "content": self.content.astype(str),
            "style": self.style.astype(str),
            "split": self.split.astype(str),
            "fps": np.asarray(float(self.fps)),
            "meta": np.asarray(json.dumps(self.meta, default=str)),
        }
        with atomic_path(path, ".npz.tmp") as tmp, open(tmp, "wb") as fh:
            (np.savez_compressed if compressed else np.savez)(fh, **arrays)
        return path


def load_dataset(path: str | Path) -> MotionDataset:
    """Read and check a dataset file; errors name the key that is wrong."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"dataset file not found: {path} (build one with `python -m cosmo.data build`)")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except NPZ_READ_ERRORS as exc:  # a corrupted or truncated archive
        raise DatasetError(f"{path}: not a readable dataset file ({exc})") from exc
    missing = [k for k in DATASET_KEYS if k not in arrays]
    if missing:
        raise DatasetError(f"{path}: missing key(s) {missing}; a dataset has {list(DATASET_KEYS)}")
    pos, starts = arrays["positions"], arrays["clip_starts"]
    if pos.ndim != 3 or pos.shape[1:] != (N_JOINTS, 3):
        raise DatasetError(f"{path}: key 'positions' must be [N, {N_JOINTS}, 3], got {list(pos.shape)}")
    n_clips = len(arrays["names"])
    if starts.shape != (n_clips + 1,) or starts[0] != 0 or starts[-1] != len(pos) or np.any(np.diff(starts) < 1):
        raise DatasetError(f"{path}: key 'clip_starts' does not partition the {len(pos)} frames into {n_clips} clips")
    for key in ("content", "style", "split"):
        if arrays[key].shape != (n_clips,):
            raise DatasetError(f"{path}: key {key!r} must have one entry per clip ({n_clips})")
    if arrays["contacts"].shape != (len(pos), 2):
        raise DatasetError(f"{path}: key 'contacts' must be [N, 2]")
    if not np.all(np.isfinite(pos)):
        raise DatasetError(f"{path}: key 'positions' has NaN/inf")
    return MotionDataset(
        positions=pos.astype(np.float32),
        contacts=arrays["contacts"].astype(bool),
        clip_starts=starts.astype(np.int64),
        names=arrays["names"].astype(str),
        content=arrays["content"].astype(str),
        style=arrays["style"].astype(str),
        split=arrays["split"].astype(str),
        fps=float(arrays["fps"]),
        meta=json.loads(str(arrays["meta"])),
    )
