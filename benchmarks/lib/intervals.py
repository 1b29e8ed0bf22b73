"""95 % intervals of a mean, bootstrapped: the one resampling every benchmark's headline tables use."""

from __future__ import annotations

import numpy as np

BOOTSTRAP = 2000
"""Resamples per interval."""
BOOTSTRAP_SEED = 0
"""Seed of the resampling, so that a page's intervals are reproducible."""


def bootstrap_ci(values: np.ndarray, rng: np.random.Generator) -> list[float]:
    """95 % percentile interval of the mean of `values` (resampled with replacement, BOOTSTRAP times;
    non-finite values left out; [nan, nan] when none is left)."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if len(values) == 0:
        return [float("nan"), float("nan")]
    means = values[rng.integers(0, len(values), size=(BOOTSTRAP, len(values)))].mean(axis=1)
    return [float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))]
