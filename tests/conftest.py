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


#: A small real dataset for model tests: two takes of each style for four contents.
SMALL_CONTENTS = ("walk", "run", "walk-turn-left", "wave-both-hands")


@pytest.fixture(scope="session")
def small_dataset_path(bandai_dir: Path, tmp_path_factory) -> Path:
    from cosmo.data.build import BuildOptions, build_dataset

    files = [
        f
        for content in SMALL_CONTENTS
        for f in sorted(bandai_dir.glob(f"dataset-2_{content}_*_00[1-4].bvh"))
    ]
    ds = build_dataset(files, BuildOptions(progress=False, workers=2))
    return ds.save(tmp_path_factory.mktemp("data") / "small.npz")


@pytest.fixture(scope="session")
def bandai_dataset_path(bandai_dir: Path, tmp_path_factory) -> Path:
    """The whole Bandai folder (the generator's bank is its D_R)."""
    from cosmo.data.build import BuildOptions, build_dataset

    ds = build_dataset([bandai_dir], BuildOptions(progress=False, workers=2))
    return ds.save(tmp_path_factory.mktemp("data") / "bandai2.npz")


@pytest.fixture(scope="session")
def models_dir() -> Path:
    """The shipped default weights."""
    return REPO / "models"


#: A tiny recipe (imitation.recipe): 512 samples from scratch, 512 mirrored, on the small dataset's normal walks.
TINY_RECIPE = ["--content", "walk", "--style", "normal", "--base-timesteps", "512", "--mirror-timesteps", "512",
               "--envs", "4", "--eval-every", "512"]


@pytest.fixture(scope="session")
def tiny_recipe(small_dataset_path: Path, tmp_path_factory) -> tuple[Path, list[str]]:
    """(recipe folder, the options that trained it), trained once per session; tests that use it
    may continue it with the same options but must leave it finished."""
    from imitation.recipe import main

    out = tmp_path_factory.mktemp("recipe") / "recipe"
    argv = ["--data", str(small_dataset_path), "--out", str(out), *TINY_RECIPE]
    assert main(argv) == 0
    return out, argv
