"""Independent expectations for the benchmark tests: the same question answered by another code path."""

from __future__ import annotations

from pathlib import Path


def judged(dataset_path: Path, names: list[str], tracker: Path) -> dict[str, bool]:
    """Whether `tracker` performs each named dataset clip whole from frame 0, by imitation.judge (its own
    retargeting and rollout, not the benchmarks' evaluation path): an independent expectation."""
    from cosmo.data.dataset import load_dataset
    from imitation.judge import TrackerJudge

    ds = load_dataset(dataset_path)
    judge = TrackerJudge(tracker)
    out = {}
    for name in names:
        out[name] = judge.verdict(ds.to_clip(ds.clip_index(name))).passed
    return out
