"""Human-readable summary of a dataset (`python -m cosmo.data info`)."""

from __future__ import annotations

from collections import Counter

import numpy as np

from cosmo.data.dataset import MotionDataset
from cosmo.data.fk import bone_lengths
from cosmo.data.skeletons import CANONICAL_JOINTS, CANONICAL_PARENTS
from cosmo.data.split import SPLITS


def bone_length_stats(ds: MotionDataset) -> dict[str, dict[str, float]]:
    """Per canonical bone (named by its child joint): across-clip mean/std/min/max of
    each clip's median length (cm), and the worst within-clip std (mm)."""
    per_clip, within = [], []
    for i in range(ds.n_clips):
        bl = bone_lengths(ds.clip_positions(i).astype(np.float64), CANONICAL_PARENTS)
        per_clip.append(np.median(bl, axis=0))
        within.append(bl.std(axis=0))
    per_clip, within = np.array(per_clip), np.array(within)
    return {
        name: {
            "mean_cm": 100 * per_clip[:, k].mean(),
            "std_cm": 100 * per_clip[:, k].std(),
            "min_cm": 100 * per_clip[:, k].min(),
            "max_cm": 100 * per_clip[:, k].max(),
            "max_within_clip_std_mm": 1000 * within[:, k].max(),
        }
        for k, name in enumerate(CANONICAL_JOINTS[1:])
    }


def format_summary(ds: MotionDataset) -> str:
    lengths = ds.clip_lengths()
    lines = [
        f"clips: {ds.n_clips}   frames: {lengths.sum()}   hours: {lengths.sum() / ds.fps / 3600:.3f}   fps: {ds.fps:g}",
        f"clip length (frames): min {lengths.min()}  median {int(np.median(lengths))}  max {lengths.max()}",
    ]
    for s in SPLITS:
        idx = ds.indices(s)
        lines.append(f"split {s:<5}: {idx.size} clips, {lengths[idx].sum()} frames")
    lines.append(f"split rule: {ds.meta['split_rule']}")
    failures = ds.meta["failures"]
    lines.append(f"failed files at build: {len(failures)}")
    lines.append("")
    styles = sorted(set(ds.style))
    table = Counter(zip(ds.content, ds.style))
    width = max(len(c) for c in ds.content) + 2
    lines.append("clips per content x style:")
    lines.append(" " * width + "".join(f"{s[:10]:>11}" for s in styles) + f"{'total':>8}")
    for c in sorted(set(ds.content)):
        row = [table[(c, s)] for s in styles]
        lines.append(f"{c:<{width}}" + "".join(f"{n:>11}" for n in row) + f"{sum(row):>8}")
    lines.append("")
    lines.append("bone lengths (bone named by child joint): mean +- std [min, max] cm; worst within-clip std mm")
    for name, st in bone_length_stats(ds).items():
        lines.append(
            f"  {name:<11} {st['mean_cm']:6.1f} +- {st['std_cm']:4.1f} [{st['min_cm']:5.1f}, {st['max_cm']:5.1f}]"
            f"   {st['max_within_clip_std_mm']:.3f}"
        )
    return "\n".join(lines)
