"""Shared fixtures: the real motion capture in ../shared/mocap (or $COSMO_MOCAP)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def mocap_root() -> Path:
    root = Path(os.environ.get("COSMO_MOCAP", REPO.parent / "shared" / "mocap"))
    if not (root / "bandai_namco_2").is_dir() or not (root / "cmu").is_dir():
        raise RuntimeError(
            f"real mocap not found at {root} (expected bandai_namco_2/ and cmu/); "
            "set COSMO_MOCAP to the folder that holds them"
        )
    return root


@pytest.fixture(scope="session")
def mocap() -> Path:
    return mocap_root()


@pytest.fixture(scope="session")
def bandai_dir(mocap: Path) -> Path:
    return mocap / "bandai_namco_2"


@pytest.fixture(scope="session")
def cmu_dir(mocap: Path) -> Path:
    return mocap / "cmu"
