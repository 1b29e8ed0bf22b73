"""A style judge independent of COSMO's networks: which style a window of motion looks like.

Features of each 2 s window (60 frames at 30 fps, every 15 frames), all in the window's own ground
frame so that where and which way the character walks does not count: the mean and std over the
window of every joint's root-relative, heading-aligned position (posture and how much it moves),
each joint's mean speed relative to the root, and the root's height and ground speed. A
multinomial logistic regression on standardised features (scikit-learn) is fitted on real motion
and tells a style's probability for a window; a clip's style is its windows' mean probability.
Fitted on D_T and checked on D_R (takes it never saw), its accuracy says how far to trust it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from benchmarks.lib.generation_metrics import root_relative
from cosmo.data.skeletons import CANONICAL_PARENTS

WINDOW = 60
STRIDE = 15


def window_features(positions: np.ndarray, fps: float = 30.0, window: int = WINDOW, stride: int = STRIDE) -> np.ndarray:
    """(N, 2*63 + 21 + 2) features of the windows of one (T, 21, 3) sequence (Z up, metres); empty
    for a sequence shorter than one window."""
    positions = np.asarray(positions, dtype=np.float64)
    if positions.ndim != 3 or positions.shape[1:] != (21, 3):
        raise ValueError(f"window_features needs (T, 21, 3) positions, got {positions.shape}")
    n = (len(positions) - window) // stride + 1
    if n < 1:
        return np.zeros((0, 2 * 63 + 21 + 2))
    size_m = float(np.linalg.norm(positions[:, 1:] - positions[:, CANONICAL_PARENTS[1:]], axis=-1).mean(0).sum())
    rel = root_relative(positions) / size_m  # (T, 21, 3): each frame in its own ground frame, in body sizes
    speed = np.linalg.norm(np.diff(rel, axis=0), axis=-1) * fps  # (T-1, 21) body sizes/s relative to the root
    ground_speed = np.linalg.norm(np.diff(positions[:, 0, :2], axis=0), axis=-1) * fps / size_m
    rows = []
    for k in range(n):
        a, b = k * stride, k * stride + window
        w = rel[a:b].reshape(window, -1)
        rows.append(np.concatenate([w.mean(0), w.std(0), speed[a : b - 1].mean(0), [positions[a:b, 0, 2].mean() / size_m, ground_speed[a : b - 1].mean()]]))
    return np.stack(rows)


@dataclass
class StyleJudge:
    """A fitted judge (fit): `styles` in the order of its probabilities."""

    styles: tuple[str, ...]
    model: object

    @classmethod
    def fit(cls, clips: list[np.ndarray], styles: list[str], fps: float = 30.0) -> StyleJudge:
        """Fitted on the windows of real `clips` labelled by their `styles` (at least two styles)."""
        from sklearn.linear_model import LogisticRegression
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler

        if len(clips) != len(styles):
            raise ValueError(f"{len(clips)} clips but {len(styles)} style labels")
        feats = [window_features(c, fps) for c in clips]
        x = np.concatenate([f for f in feats if len(f)])
        y = np.concatenate([[s] * len(f) for f, s in zip(feats, styles) if len(f)])
        if len(set(y)) < 2:
            raise ValueError(f"a style judge needs clips of at least two styles, got {sorted(set(y))}")
        model = make_pipeline(StandardScaler(), LogisticRegression(max_iter=2000, C=0.1))
        model.fit(x, y)
        return cls(tuple(model.classes_), model)

    def probabilities(self, positions: np.ndarray, fps: float = 30.0) -> np.ndarray:
        """(len(styles),) mean style probability over the windows of one sequence."""
        f = window_features(positions, fps)
        if not len(f):
            raise ValueError(f"a sequence of {len(positions)} frames is shorter than the judge's {WINDOW}-frame window")
        return self.model.predict_proba(f).mean(0)

    def judge(self, positions: np.ndarray, fps: float = 30.0) -> str:
        """The most probable style of one sequence."""
        return self.styles[int(np.argmax(self.probabilities(positions, fps)))]

    def accuracy(self, clips: list[np.ndarray], styles: list[str]) -> dict:
        """Per style and overall: the share of `clips` judged as their labelled style."""
        hits: dict[str, list[bool]] = {}
        for c, s in zip(clips, styles):
            hits.setdefault(s, []).append(self.judge(c) == s)
        return {"overall": float(np.mean([h for v in hits.values() for h in v])), "per_style": {s: float(np.mean(v)) for s, v in sorted(hits.items())}}
