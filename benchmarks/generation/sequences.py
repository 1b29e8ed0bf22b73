"""The (s_0, s_L) pair every generation-quality study generates between."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cosmo.generate import GenerateConfig
from cosmo.generate import generate as generate_clip

START = "dataset-2_walk_normal_004:30"
END = "dataset-2_walk_active_004:60"


def generate(data: Path, models: Path, method: str, seed: int, variant: str | None = None) -> dict:
    """One sequence between START and END (cosmo.generate.generate; the method's default variant unless given)."""
    c = generate_clip(GenerateConfig(start=START, end=END, data=data, models=models, method=method, seed=seed, variant=variant))
    return {"positions": c.positions.astype(np.float64), "meta": c.meta}
