"""Fixtures of the benchmark tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from cosmo.data.clip import Clip
from imitation.library import ClipFilter, gather_clips, retarget_all


@pytest.fixture(scope="session")
def ref_walk(bandai_dataset_path: Path) -> Clip:
    """The first held-out (D_R) Bandai walk, retargeted by the default recipe."""
    (_, clip), = retarget_all(gather_clips([bandai_dataset_path], ClipFilter(content=("walk",), split="ref"))[:1])
    return clip

