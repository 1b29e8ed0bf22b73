"""Generation-quality measures (docs/DESIGN.md 'Generation metrics'), pure numpy.

- diversity_std: the COSMO paper's "averaged standard deviation of all joints": the
  std of every root-relative, heading-aligned joint coordinate over all frames of all
  generated sequences, averaged over joints and coordinates (m).
- apd: mean pairwise L2 distance between K sequences sharing s_0 and s_L, per joint
  and frame: mean_{i<j} mean_t,k ||x_i - x_j|| (m).
- l2p: LAFAN1's L2P, the L2 norm over all joint coordinates of positions normalised
  with the training mean/std, averaged over frames and gaps.
- npss: LAFAN1's power-spectrum similarity (power-weighted EMD of normalised spectra).
- seam_jerk: mean ||third difference|| of joint positions (mm/frame^3) at frames
  within 2 of each junction between composed pieces.
"""

from __future__ import annotations

import numpy as np

from cosmo.models.features import frame_at


def root_relative(seq: np.ndarray) -> np.ndarray:
    """(T, 21, 3) -> every frame in its own ground frame (root at origin, heading +x)."""
    return np.stack([frame_at(seq, t).to_local(seq[t]) for t in range(len(seq))])


def diversity_std(seqs: list[np.ndarray]) -> float:
    pooled = np.concatenate([root_relative(s) for s in seqs])
    return float(pooled.reshape(len(pooled), -1).std(axis=0).mean())


def apd(seqs: list[np.ndarray]) -> float:
    x = np.stack(seqs)
    d = [np.linalg.norm(x[i] - x[j], axis=-1).mean() for i in range(len(x)) for j in range(i + 1, len(x))]
    return float(np.mean(d)) if d else 0.0


def l2p(pred: np.ndarray, truth: np.ndarray, mean: np.ndarray, std: np.ndarray) -> float:
    """pred/truth (N, P, 63) in the same (gap) frame; mean/std (63,) of training data."""
    a = (pred - mean) / std
    b = (truth - mean) / std
    return float(np.linalg.norm(a - b, axis=-1).mean())


def npss(pred: np.ndarray, truth: np.ndarray) -> float:
    """(N, P, D) -> LAFAN1 NPSS."""
    gt = np.real(np.fft.fft(truth, axis=1)) ** 2
    pr = np.real(np.fft.fft(pred, axis=1)) ** 2
    gt_total = gt.sum(axis=1)
    pr_total = pr.sum(axis=1)
    weights = gt_total / gt_total.sum(axis=1, keepdims=True)
    gt_cdf = np.cumsum(gt / np.maximum(gt_total[:, None], 1e-12), axis=1)
    pr_cdf = np.cumsum(pr / np.maximum(pr_total[:, None], 1e-12), axis=1)
    emd = np.abs(pr_cdf - gt_cdf).sum(axis=1)
    return float(np.average(emd, weights=weights))


def jerk_mm(seq: np.ndarray) -> np.ndarray:
    """(T, 21, 3) -> (T - 3,) mean joint jerk magnitude per frame, mm/frame^3."""
    return np.linalg.norm(np.diff(seq, n=3, axis=0), axis=-1).mean(axis=1) * 1000


#: The junction frames of the default layout (cosmo.compose: s_0 | T_1 | R_1 | ... | R_3 | T_4 | s_L, 480
#: frames): where a clip that was not composed (real mocap, a free-running VAE or GAN) has its seam jerk
#: measured, so that every row's seam jerk is the same statistic at the same frames.
DEFAULT_JUNCTIONS = (1, 31, 151, 181, 301, 330, 450, 479)


def seam_jerk(seq: np.ndarray, junctions: list[int], radius: int = 2) -> float:
    """docs/DESIGN.md's seam jerk: the mean joint jerk (mm/frame^3) over the frames within `radius` of each
    junction (junctions_of); over every frame for a clip with none."""
    j = jerk_mm(seq)
    frames = sorted({f for c in junctions for f in range(c - radius - 1, c + radius) if 0 <= f < len(j)})
    return float(j[frames].mean()) if frames else float(j.mean())


def junctions_of(meta: dict, length: int) -> list[int]:
    """Frames where composed pieces meet (the composition's `seams`); for a clip that was not composed
    (no seams in its meta: real mocap, the VAE and GAN), the default layout's (DEFAULT_JUNCTIONS) within
    its length."""
    if "seams" in meta:
        return [int(c) for c in meta["seams"] if 0 < c < length]
    if "transition_frames" in meta:
        out, t = [], 1
        for k, gap in enumerate(meta["transition_frames"]):
            out.append(t)
            t += gap
            out.append(t)
            t += 120 if k < len(meta["references"]) else 0
        return [c for c in out if 0 < c < length]
    return [c for c in DEFAULT_JUNCTIONS if 0 < c < length]
