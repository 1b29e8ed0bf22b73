"""The reference bank and its search (COSMO paper, section 2.1 and appendix 6).

The bank holds every window of T frames of the held-out clips D_R. For each we
keep its root translation tau (first to last frame, in the ground frame of its
first frame) and whether it is a valid reference:
  - single character: every clip of our datasets is (no interaction data);
  - flat ground: on frames with a planted foot, the lowest foot point stays
    within FLAT_GROUND_M (p95 - p5) and the pelvis ends within STEP_M of its
    starting height (no stairs, slopes or platforms).
t_min / t_max are the extreme |tau| of the valid windows (appendix step 0).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from cosmo.data.dataset import MotionDataset
from cosmo.data.errors import MotionDataError
from cosmo.models.batches import window_arrays
from cosmo.models.features import FEET, root_xy

FLAT_GROUND_M = 0.05
STEP_M = 0.15


class UnreachableError(MotionDataError):
    """The start and end cannot be joined with the requested references."""


@dataclass
class ReferenceBank:
    """Windows of the held-out clips, their translations and validity."""

    ds: MotionDataset
    index: np.ndarray
    """(N, 2) clip index and start frame of each window."""
    local: np.ndarray
    """(N, T, 21, 3) each window in the ground frame of its first frame."""
    contacts: np.ndarray
    """(N, T, 2) foot contacts."""
    translation: np.ndarray
    """(N, 2) root translation tau over the window, in its first frame."""
    valid: np.ndarray
    """(N,) bool: passes the reference rules."""

    @classmethod
    def build(cls, ds: MotionDataset, split: str = "ref", window: int = 120, stride: int = 5) -> ReferenceBank:
        try:
            local, contacts, index = window_arrays(ds, split, window, stride)
        except ValueError as exc:
            raise MotionDataError(f"the {split!r} split has no clip of at least {window} frames to search") from exc
        translation = root_xy(local[:, -1])
        return cls(ds, index, local, contacts, translation, valid_references(local, contacts))

    def of_contents(self, contents: list[str]) -> ReferenceBank:
        """The bank with only the windows of clips of these contents valid (e.g. walks for a walk):
        retrieval by length alone draws any motion that covers the distance, runs for a walk
        included. An error names an unknown content and the bank's own."""
        window_content = self.window_content
        known = sorted(set(window_content))
        unknown = sorted(set(contents) - set(known))
        if unknown or not contents:
            raise MotionDataError(f"unknown reference content(s) {unknown or contents}; the bank has {known}")
        valid = self.valid & np.isin(window_content, list(contents))
        if not valid.any():
            raise MotionDataError(f"no valid reference window of content(s) {sorted(contents)} in the bank")
        return replace(self, valid=valid)

    @property
    def window_content(self) -> np.ndarray:
        """(N,) str: the content of each window's clip."""
        return self.ds.content[self.index[:, 0]].astype(str)

    @property
    def window(self) -> int:
        return int(self.local.shape[1])

    @property
    def distance(self) -> np.ndarray:
        return np.linalg.norm(self.translation, axis=-1)

    def distance_range(self) -> tuple[float, float]:
        d = self.distance[self.valid]
        return float(d.min()), float(d.max())

    def typical_distance_m(self) -> float:
        """Median |tau| of the valid windows that move (over 1 m), else of all valid windows."""
        valid = self.distance[self.valid]
        moving = valid[valid > 1.0]
        return float(np.median(moving if moving.size else valid))

    def candidates(self, target_m: float, tolerance_m: float) -> np.ndarray:
        """Valid windows whose |tau| is within tolerance of the target."""
        return np.flatnonzero(self.valid & (np.abs(self.distance - target_m) <= tolerance_m))

    def closest(self, target_m: float) -> int:
        d = np.where(self.valid, np.abs(self.distance - target_m), np.inf)
        return int(np.argmin(d))

    def describe(self, i: int) -> dict:
        c, s = self.index[i]
        return {
            "clip": str(self.ds.names[c]),
            "start_frame": int(s),
            "content": str(self.ds.content[c]),
            "style": str(self.ds.style[c]),
            "translation_m": float(self.distance[i]),
        }


def valid_references(local: np.ndarray, contacts: np.ndarray) -> np.ndarray:
    """The appendix's rules, vectorised over windows."""
    lowest = local[:, :, FEET, 2].min(axis=-1)
    planted = contacts.any(axis=-1)
    masked = np.where(planted, lowest, np.nan)
    with np.errstate(all="ignore"):
        spread = np.nanpercentile(masked, 95, axis=1) - np.nanpercentile(masked, 5, axis=1)
    pelvis = local[:, :, 0, 2]
    flat = np.nan_to_num(spread, nan=np.inf) <= FLAT_GROUND_M
    level = np.abs(pelvis[:, -1] - pelvis[:, 0]) <= STEP_M
    return flat & level
