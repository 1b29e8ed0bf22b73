"""Study 2: transition error on held-out D_R gaps: COSMO, Baseline1-3 and the classical fills."""

from __future__ import annotations

import numpy as np

from benchmarks.lib.generation_metrics import l2p, npss
from cosmo.data.dataset import MotionDataset
from cosmo.models.batches import window_arrays
from cosmo.models.transition import CONTEXT


def transition_study(ds: MotionDataset, nets: dict[str, object], stride: int, gap: int = 40) -> dict:
    """Each of `nets` (name -> a filler with fill_many) fills the gaps of `gap` frames of D_R windows
    `stride` frames apart: mean joint error (mm), L2P (normalised by D_T's statistics) and NPSS."""
    win, _, _ = window_arrays(ds, "ref", 2 * CONTEXT + gap, stride=stride)
    truth = win[:, CONTEXT : CONTEXT + gap]
    tr, _, _ = window_arrays(ds, "train", 2 * CONTEXT + gap, stride=20)
    mean, std = tr.reshape(-1, 63).mean(0), tr.reshape(-1, 63).std(0) + 1e-6
    rows = {}
    for name, net in nets.items():
        pred = net.fill_many(win[:, :CONTEXT], win[:, CONTEXT + gap :], gap)
        rows[name] = {
            "mean_joint_error_mm": float(np.linalg.norm(pred - truth, axis=-1).mean() * 1000),
            "l2p": l2p(pred.reshape(len(win), gap, 63), truth.reshape(len(win), gap, 63), mean, std),
            "npss": npss(pred.reshape(len(win), gap, 63), truth.reshape(len(win), gap, 63)),
        }
    return {"gaps": int(len(win)), "P": gap, "rows": rows}
