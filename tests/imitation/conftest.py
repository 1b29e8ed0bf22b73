"""Fixtures of the imitation tests: real Bandai clips, retargeted once per session."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from cosmo.data.clip import Clip, save_clip
from imitation.clip_source import clip_from_motion_file
from sim.retarget import RetargetConfig, retarget_clip

WALK = "dataset-2_walk_normal_001"


@pytest.fixture(autouse=True, scope="session")
def _one_torch_thread() -> None:
    torch.set_num_threads(1)


@pytest.fixture(scope="session")
def walk_raw_clip(bandai_dir: Path) -> Clip:
    return clip_from_motion_file(bandai_dir / f"{WALK}.bvh")


@pytest.fixture(scope="session")
def walk_clip(walk_raw_clip: Clip) -> Clip:
    """The walk, retargeted onto the humanoid (qpos/qvel)."""
    return retarget_clip(walk_raw_clip, RetargetConfig()).clip


@pytest.fixture(scope="session")
def walk_clip_path(walk_clip: Clip, tmp_path_factory) -> Path:
    return save_clip(tmp_path_factory.mktemp("clips") / "walk_qpos.npz", walk_clip)


@pytest.fixture(scope="session")
def walk_raw_clip_path(walk_raw_clip: Clip, tmp_path_factory) -> Path:
    return save_clip(tmp_path_factory.mktemp("clips") / "walk_raw.npz", walk_raw_clip)
