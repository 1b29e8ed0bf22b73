"""The in-memory form every source reader returns: a joint tree with local
rotations and translations per frame, still in the source's units and axes.
`cosmo.data.convert` turns it into canonical world motion."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class SourceMotion:
    """A source skeleton's animation, as read from a file (no conversion yet)."""

    joint_names: tuple[str, ...]
    """Source joint names, topologically ordered (parents first)."""
    parents: np.ndarray
    """(J,) int parent index per joint, -1 for the root."""
    local_quat_wxyz: np.ndarray
    """(T, J, 4) local joint rotations, wxyz."""
    local_pos: np.ndarray
    """(T, J, 3) local joint translations in the parent frame, source length units."""
    frame_time_s: float
    """Seconds between frames in the source."""
    source_path: str
    """File the motion was read from (for messages and provenance)."""
    unit_m: float | None = None
    """Metres per source length unit when the file says so (ASF `:units`), else None."""
    end_sites: dict[int, np.ndarray] = field(default_factory=dict)
    """Joint index -> End Site offset (3,) in that joint's frame, source units."""

    @property
    def n_frames(self) -> int:
        return int(self.local_quat_wxyz.shape[0])

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time_s
