"""Bring your own generator: a folder of clips scored as a row of the physical benchmark (user_clips)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from benchmarks.lib.user_clips import UserClipsError, canonical_clip, user_clips
from cosmo.data.clip import Clip, load_clip, save_clip
from cosmo.data.dataset import load_dataset

TAKE = "dataset-2_walk_active_001"


def _real(bandai_dataset_path: Path) -> np.ndarray:
    ds = load_dataset(bandai_dataset_path)
    return ds.clip_positions(ds.clip_index(TAKE)).astype(np.float64)


def test_clip_files_and_bvh_of_any_rate_become_canonical_30_fps_rows(bandai_dataset_path: Path, bandai_dir: Path, tmp_path: Path) -> None:
    real = _real(bandai_dataset_path)
    folder = tmp_path / "mine"
    # a clip file at 60 fps (the 30 fps take with every in-between frame added) and the take's own BVH
    doubled = np.empty((2 * len(real) - 1, 21, 3))
    doubled[0::2], doubled[1::2] = real, 0.5 * (real[:-1] + real[1:])
    save_clip(folder / "p00_s0.npz", Clip(doubled.astype(np.float32), 60.0, "mine", {}))
    shutil.copy(bandai_dir / f"{TAKE}.bvh", folder / "p01_s1.bvh")
    specs = user_clips(folder, "mine", n_pairs=10, cache=tmp_path / "cache")
    assert [(s["method"], s["pair"], s["seed"]) for s in specs] == [("mine", 0, 0), ("mine", 1, 1)]
    from_npz, from_bvh = (load_clip(s["clip"]) for s in specs)
    assert from_npz.fps == from_bvh.fps == 30.0 and from_npz.contacts is not None
    np.testing.assert_allclose(from_npz.positions, real, atol=1e-5)  # back to the take's own frames
    np.testing.assert_allclose(from_bvh.positions, real, atol=1e-4)  # converted as the dataset converts it
    assert user_clips(folder, "mine", 10, tmp_path / "cache") == specs  # cached: the same files


def test_a_clip_file_at_120_fps_keeps_its_duration_at_30(tmp_path: Path) -> None:
    pos = np.random.default_rng(0).normal(size=(121, 21, 3)).astype(np.float32)
    save_clip(tmp_path / "p00_s0.npz", Clip(pos, 120.0, "mine", {}))
    clip = canonical_clip(tmp_path / "p00_s0.npz", "mine")
    assert clip.positions.shape == (31, 21, 3) and clip.fps == 30.0
    np.testing.assert_allclose(clip.positions, pos[::4], atol=1e-6)


@pytest.mark.parametrize(("names", "message"), [
    (["walk.npz"], r"\['walk.npz'\] are not named pNN_sS"),
    (["p10_s0.bvh"], r"\['p10_s0.bvh'\] name pairs beyond the 10"),
    (["p00_s0.bvh", "p00_s0.npz"], "are both pair 0, seed 0"),
    (["p00_s0.bvh"], r"p00_s0.bvh"),  # a malformed BVH: named, nothing written
    ([], "holds no clips"),
])
def test_a_folder_that_cannot_be_scored_is_refused_by_name_and_nothing_is_written(names: list[str], message: str, tmp_path: Path) -> None:
    folder = tmp_path / "mine"
    folder.mkdir()
    for n in names:
        (folder / n).write_text("HIERARCHY\nROOT hips\n{\n")  # cut short
    with pytest.raises(UserClipsError, match=message):
        user_clips(folder, "mine", 10, tmp_path / "cache")
    assert not (tmp_path / "cache").exists()
    with pytest.raises(UserClipsError, match="no such folder"):
        user_clips(tmp_path / "absent", "mine", 10, tmp_path / "cache")
