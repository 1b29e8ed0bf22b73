"""Study 3: non-linearity: the right ankle's height over a COSMO transition with the second clip rotated."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from cosmo.data.dataset import MotionDataset
from cosmo.data.skeletons import JOINT_INDEX
from cosmo.models.batches import window_arrays
from cosmo.models.features import frame_at
from cosmo.models.loaded import TransitionNet
from cosmo.models.transition import CONTEXT


def nonlinearity_study(ds: MotionDataset, net: TransitionNet, path: Path, gap: int = 40) -> dict:
    """The right ankle's height (cm) over `net`'s transition from one D_R window to another turned by
    0-180 degrees, per angle; plotted into `path`."""
    win, _, _ = window_arrays(ds, "ref", 120, stride=60)
    a, b = win[0], win[min(5, len(win) - 1)]
    before = a[-CONTEXT:]
    anchor = frame_at(a, len(a) - 1)
    r_foot = JOINT_INDEX["r_ankle"]
    fig = Figure(figsize=(7, 3.5))
    ax = fig.subplots()
    out = {}
    for deg in (0, 45, 90, 135, 180):
        # place b after a as the next piece: start where a ends (plus its speed), turned by deg
        frame = anchor.then(type(anchor)(np.array([0.0, 0.0]), np.radians(deg)))
        after = frame.to_world(frame_at(b, 0).to_local(b[:CONTEXT]))
        fill = net.fill(before, after, gap)
        seq = np.concatenate([before, fill, after])
        h = seq[:, r_foot, 2] * 100
        out[str(deg)] = h.round(2).tolist()
        ax.plot(np.arange(len(seq)) - CONTEXT, h, label=f"{deg} deg")
    ax.axvline(0, color="k", lw=0.8)
    ax.axvline(gap - 1, color="k", lw=0.8)
    ax.set_xlabel("frame of the transition (black: its first and last)")
    ax.set_ylabel("right ankle height (cm)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    return out
