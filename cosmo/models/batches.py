"""Training and evaluation arrays cut from a MotionDataset.

Windows are expressed in the ground frame of their first frame (origin at the
pelvis' ground projection, x along the heading), so the networks never see
absolute world placement. Optional left-right mirroring doubles the data.
"""

from __future__ import annotations

import numpy as np

from cosmo.data.dataset import MotionDataset
from cosmo.data.skeletons import CANONICAL_JOINTS
from cosmo.models.features import aux_features, frame_at

MIRROR = np.array(
    [CANONICAL_JOINTS.index(n.replace("l_", "#").replace("r_", "l_").replace("#", "r_")) for n in CANONICAL_JOINTS]
)


def to_window_frame(windows: np.ndarray) -> np.ndarray:
    """(N, T, 21, 3) world -> each window in the ground frame of its first frame."""
    out = np.empty_like(windows, dtype=np.float64)
    for i, w in enumerate(windows):
        out[i] = frame_at(w.astype(np.float64)).to_local(w.astype(np.float64))
    return out


def mirror(local: np.ndarray, contacts: np.ndarray | None = None):
    """Left-right mirror in the window frame: y -> -y and swap l_/r_ joints (and feet)."""
    m = local[..., MIRROR, :].copy()
    m[..., 1] *= -1.0
    if contacts is None:
        return m
    return m, contacts[..., ::-1].copy()


def window_arrays(
    ds: MotionDataset, split: str | None, length: int, stride: int, with_mirror: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(positions (N, T, 21, 3) in window frames, contacts (N, T, 2), index (N, 2))."""
    index = ds.window_index(split, length=length, stride=stride)
    if len(index) == 0:
        raise ValueError(f"no window of {length} frames in split {split!r}")
    rows = ds.window_rows(index, length)
    local = to_window_frame(ds.positions[rows])
    contacts = ds.contacts[rows]
    if with_mirror:
        m, mc = mirror(local, contacts)
        local, contacts, index = np.concatenate([local, m]), np.concatenate([contacts, mc]), np.concatenate([index, index])
    return local, contacts, index


def local_inputs(local: np.ndarray, contacts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(x (N, T, 63), aux (N, T, 8)) for the local composition network."""
    return local.reshape(*local.shape[:-2], 63), aux_features(local, contacts)
