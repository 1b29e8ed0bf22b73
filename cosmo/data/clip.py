"""The clip file (.npz), the one interchange format of docs/DESIGN.md.

`save_clip` writes atomically (a temporary file in the same folder, then a
rename), so a failure never leaves a half-written clip or clobbers an old one.
`load_clip` validates every key's dtype, shape and finiteness, the joint names
and parents, and names the key that is wrong.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cosmo.data.atomic import atomic_path
from cosmo.data.errors import NPZ_READ_ERRORS, ClipFormatError
from cosmo.data.skeletons import CANONICAL_JOINTS, CANONICAL_PARENTS, N_JOINTS

REQUIRED_KEYS = ("positions", "fps", "joint_names", "parents", "method", "meta")
OPTIONAL_KEYS = ("qpos", "qvel", "contacts")


@dataclass
class Clip:
    """One motion clip on the canonical skeleton."""

    positions: np.ndarray
    """(T, 21, 3) float32 world joint positions, metres, Z up."""
    fps: float
    """Frames per second."""
    method: str
    """What made it: mocap, cosmo, vae, gan, slerp, ..."""
    meta: dict = field(default_factory=dict)
    """Provenance: source files, seeds, start/end, model version (JSON-able)."""
    qpos: np.ndarray | None = None
    """(T, nq) float64 retargeted humanoid trajectory, optional."""
    qvel: np.ndarray | None = None
    """(T, nv) float64, optional."""
    contacts: np.ndarray | None = None
    """(T, 2) bool left/right foot contact, optional."""

    @property
    def n_frames(self) -> int:
        return int(self.positions.shape[0])

    def __post_init__(self) -> None:
        validate_arrays(self._as_arrays(), "<clip>")

    def _as_arrays(self) -> dict[str, np.ndarray]:
        arrays = {
            "positions": np.asarray(self.positions, dtype=np.float32),
            "fps": np.asarray(float(self.fps)),
            "joint_names": np.array(CANONICAL_JOINTS),
            "parents": CANONICAL_PARENTS.copy(),
            "method": np.asarray(str(self.method)),
            "meta": np.asarray(json.dumps(self.meta, sort_keys=True, default=str)),
        }
        for key in OPTIONAL_KEYS:
            value = getattr(self, key)
            if value is not None:
                arrays[key] = np.asarray(value, dtype=bool if key == "contacts" else np.float64)
        return arrays


def validate_arrays(arrays: dict[str, np.ndarray], where: str) -> None:
    """Raise ClipFormatError naming the first key that breaks the format."""
    missing = [k for k in REQUIRED_KEYS if k not in arrays]
    if missing:
        raise ClipFormatError(f"{where}: missing key(s) {missing}; a clip needs {list(REQUIRED_KEYS)}")
    unknown = sorted(set(arrays) - set(REQUIRED_KEYS) - set(OPTIONAL_KEYS))
    if unknown:
        raise ClipFormatError(
            f"{where}: unknown key(s) {unknown}; valid keys are {list(REQUIRED_KEYS + OPTIONAL_KEYS)}"
        )
    _check_positions(arrays["positions"], where)
    fps = arrays["fps"]
    if fps.shape != () or not np.issubdtype(fps.dtype, np.number) or not (float(fps) > 0 and np.isfinite(fps)):
        raise ClipFormatError(f"{where}: key 'fps' must be a positive scalar, got {fps!r}")
    _check_skeleton(arrays["joint_names"], arrays["parents"], where)
    _check_strings(arrays, where)
    _check_optional(arrays, arrays["positions"].shape[0], where)


def _check_positions(pos: np.ndarray, where: str) -> None:
    if pos.ndim != 3 or pos.shape[1:] != (N_JOINTS, 3) or pos.shape[0] < 1:
        raise ClipFormatError(f"{where}: key 'positions' must have shape [T, {N_JOINTS}, 3], got {list(pos.shape)}")
    if not np.issubdtype(pos.dtype, np.floating):
        raise ClipFormatError(f"{where}: key 'positions' must be float32, got {pos.dtype}")
    if not np.all(np.isfinite(pos)):
        bad = np.argwhere(~np.isfinite(pos))[0]
        raise ClipFormatError(
            f"{where}: key 'positions' has NaN/inf (first at frame {bad[0]}, joint {CANONICAL_JOINTS[bad[1]]})"
        )


def _check_skeleton(names: np.ndarray, parents: np.ndarray, where: str) -> None:
    if names.ndim != 1:
        raise ClipFormatError(f"{where}: key 'joint_names' must be a list of {N_JOINTS} names, got shape {list(names.shape)}")
    got = [str(n) for n in names]
    if got != list(CANONICAL_JOINTS):
        wrong = [n for n in got if n not in CANONICAL_JOINTS]
        raise ClipFormatError(
            f"{where}: key 'joint_names' must be the canonical joints {list(CANONICAL_JOINTS)} in order; "
            f"got {got}" + (f" (unknown: {wrong})" if wrong else "")
        )
    if parents.shape != (N_JOINTS,) or not np.array_equal(parents.astype(np.int64), CANONICAL_PARENTS):
        raise ClipFormatError(f"{where}: key 'parents' must be {CANONICAL_PARENTS.tolist()}, got {parents.tolist()}")


def _check_strings(arrays: dict[str, np.ndarray], where: str) -> None:
    for key in ("method", "meta"):
        if arrays[key].shape != () or arrays[key].dtype.kind != "U":
            raise ClipFormatError(f"{where}: key {key!r} must be a scalar string")
    try:
        meta = json.loads(str(arrays["meta"]))
    except json.JSONDecodeError as exc:
        raise ClipFormatError(f"{where}: key 'meta' is not valid JSON: {exc}") from exc
    if not isinstance(meta, dict):
        raise ClipFormatError(f"{where}: key 'meta' must be a JSON object")


def _check_optional(arrays: dict[str, np.ndarray], n: int, where: str) -> None:
    for key in ("qpos", "qvel"):
        if key in arrays:
            a = arrays[key]
            if a.ndim != 2 or a.shape[0] != n or not np.issubdtype(a.dtype, np.floating):
                raise ClipFormatError(f"{where}: key {key!r} must be float [T={n}, n], got {a.dtype} {list(a.shape)}")
            if not np.all(np.isfinite(a)):
                raise ClipFormatError(f"{where}: key {key!r} has NaN/inf")
    if ("qpos" in arrays) != ("qvel" in arrays):
        raise ClipFormatError(f"{where}: keys 'qpos' and 'qvel' come together; got only one")
    if "contacts" in arrays:
        c = arrays["contacts"]
        if c.shape != (n, 2) or c.dtype != bool:
            raise ClipFormatError(f"{where}: key 'contacts' must be bool [T={n}, 2], got {c.dtype} {list(c.shape)}")


def save_clip(path: str | Path, clip: Clip) -> Path:
    """Write a clip atomically; returns the path written."""
    path = Path(path)
    if path.suffix != ".npz":
        raise ClipFormatError(f"{path}: a clip file must end in .npz")
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = clip._as_arrays()
    validate_arrays(arrays, str(path))
    with atomic_path(path, ".npz.tmp") as tmp, open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
    return path


def load_clip(path: str | Path) -> Clip:
    """Read and validate a clip file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"clip file not found: {path}")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except NPZ_READ_ERRORS as exc:  # a corrupted or truncated archive
        raise ClipFormatError(f"{path}: not a readable .npz clip file ({exc})") from exc
    validate_arrays(arrays, str(path))
    return Clip(
        positions=arrays["positions"].astype(np.float32),
        fps=float(arrays["fps"]),
        method=str(arrays["method"]),
        meta=json.loads(str(arrays["meta"])),
        qpos=arrays.get("qpos"),
        qvel=arrays.get("qvel"),
        contacts=arrays.get("contacts"),
    )
