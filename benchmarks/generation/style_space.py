"""Study 4: the style space: t-SNE of style features of D_T against D_R, and how well D_T covers D_R."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from matplotlib.figure import Figure

from cosmo.data.dataset import MotionDataset
from cosmo.models.batches import window_arrays
from cosmo.models.loaded import LocalModel


def style_space_study(ds: MotionDataset, local: LocalModel, points: int, path: Path) -> dict:
    """t-SNE of the style features of `points` D_T and D_R windows each (plotted into `path`), and the
    mean nearest-D_T distance of a D_R feature against that within D_T."""
    from sklearn.manifold import TSNE

    rng = np.random.default_rng(0)
    feats, labels = [], []
    for split in ("train", "ref"):
        w, c, _ = window_arrays(ds, split, 120, stride=10)
        pick = rng.choice(len(w), size=min(points, len(w)), replace=False)
        coeffs = local.style_coefficients(w[pick], c[pick])
        with torch.no_grad():
            feats.append(local.net.style_feature(coeffs).numpy())
        labels += [split] * len(pick)
    x = np.concatenate(feats)
    emb = TSNE(n_components=2, perplexity=30, init="pca", random_state=0).fit_transform(x)
    labels = np.array(labels)
    fig = Figure(figsize=(5, 5))
    ax = fig.subplots()
    for split, color, name in (("train", "tab:purple", "D_T (training)"), ("ref", "tab:green", "D_R (held-out bank)")):
        m = labels == split
        ax.scatter(emb[m, 0], emb[m, 1], s=4, c=color, label=name, alpha=0.6)
    ax.legend()
    ax.set_title("t-SNE of style features")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    # how well D_T covers D_R: mean distance from each D_R point to its nearest D_T point,
    # relative to the same within D_T
    from scipy.spatial import cKDTree

    tr, rf = x[labels == "train"], x[labels == "ref"]
    d_rt = cKDTree(tr).query(rf)[0].mean()
    d_tt = cKDTree(tr).query(tr, k=2)[0][:, 1].mean()
    return {"points": {"train": int(len(tr)), "ref": int(len(rf))}, "ref_to_train_nn": float(d_rt), "train_to_train_nn": float(d_tt)}
