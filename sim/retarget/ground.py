"""Ground correction after IK: contact feet on z = 0, flight phases left in the air.

Per frame t, `low[t, side]` is the lowest point of that side's foot geoms (ankle and toe boxes).
On contact frames (the clip's contact labels) the wanted vertical root offset is
    offset[t] = -min(low[t, side] for the sides in contact)
(the lowest contact foot touches the ground). Between contact frames the offset is linearly
interpolated, held at the ends, never recomputed from the feet, so a run's or jump's flight
phase keeps its height above the ground. The offset is smoothed (Gaussian, a frame or two),
bounded to +-max_offset_m (it repairs the foot-geometry mismatch between the source skeleton
and the humanoid, not a clip's real float or sink) and finally raised where needed so that no
foot geom ends below z = 0 on any frame (within the same bound).
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d


def ground_offset(low_z: np.ndarray, contacts: np.ndarray, max_offset_m: float, sigma_frames: float) -> np.ndarray:
    """(T,) vertical root offset (m) from foot lowest points `low_z` (T, 2) and contacts (T, 2)."""
    n = low_z.shape[0]
    contact_any = contacts.any(axis=1)
    if not contact_any.any():
        offset = np.zeros(n)
    else:
        masked = np.where(contacts, low_z, np.inf).min(axis=1)
        frames = np.flatnonzero(contact_any)
        offset = np.interp(np.arange(n), frames, -masked[frames])
    if sigma_frames > 0 and n > 1:
        offset = gaussian_filter1d(offset, sigma_frames, mode="nearest")
    offset = np.clip(offset, -max_offset_m, max_offset_m)
    no_sink = np.minimum(-low_z.min(axis=1), max_offset_m)  # raise a foot that would end below ground
    return np.maximum(offset, no_sink)
