"""COSMO's kinematic clips of training takes, a library to train a performer on (imitation.generated_library)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from cosmo.data.clip import load_clip
from cosmo.data.dataset import load_dataset
from cosmo.data.split import TRAIN, validation_takes
from imitation.errors import ImitationConfigError, ImitationError
from imitation.generated_library import MANIFEST, MARGIN_FRAMES, WALKING, GeneratedLibraryConfig, draw_pairs, main, make


def test_pairs_come_from_the_walking_takes_of_their_split_and_repeat_with_the_seed(bandai_dataset_path: Path) -> None:
    ds = load_dataset(bandai_dataset_path)
    val = validation_takes(ds.names, ds.content, ds.style, ds.split)
    lengths = dict(zip(ds.names.tolist(), ds.clip_lengths().tolist()))
    drawn = {}
    for split in ("fit", "val"):
        pairs = draw_pairs(bandai_dataset_path, split, 40, seed=3)
        assert pairs == draw_pairs(bandai_dataset_path, split, 40, seed=3) != draw_pairs(bandai_dataset_path, split, 40, seed=4)
        takes = set()
        for start, end in pairs:
            (a, fa), (b, fb) = (s.rsplit(":", 1) for s in (start, end))
            assert a != b
            for take, frame in ((a, int(fa)), (b, int(fb))):
                i = ds.clip_index(take)
                assert ds.split[i] == TRAIN and ds.content[i] in WALKING and bool(val[i]) == (split == "val")
                assert MARGIN_FRAMES <= frame < lengths[take] - MARGIN_FRAMES
                takes.add(take)
        drawn[split] = takes
    assert drawn["fit"] and drawn["val"] and not drawn["fit"] & drawn["val"]  # the validation takes stay out of training


def test_a_library_is_made_once_kept_on_a_rerun_and_refused_under_another_config(bandai_dataset_path: Path, tmp_path: Path) -> None:
    out = tmp_path / "gen"
    config = GeneratedLibraryConfig(data=bandai_dataset_path, out=out, split="val", pairs=1, seeds=2)
    files = make(config)
    assert [f.name for f in files] == ["0000_seed0.npz", "0000_seed1.npz"]
    clips = [load_clip(f) for f in files]
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["files"] == [f.name for f in files] and manifest["pairs"] == [list(p) for p in draw_pairs(bandai_dataset_path, "val", 1, 0)]
    for seed, clip in enumerate(clips):
        assert clip.positions.shape == (480, 21, 3) and np.isfinite(clip.positions).all()
        assert clip.meta["seed"] == seed and clip.meta["start"] == manifest["pairs"][0][0] and clip.method == "cosmo"
    assert not np.allclose(clips[0].positions, clips[1].positions)  # two seeds, two draws
    stamp = [f.stat().st_mtime_ns for f in files]
    assert make(config) == files and [f.stat().st_mtime_ns for f in files] == stamp  # kept, not made again
    with pytest.raises(ImitationError, match="another config"):
        make(GeneratedLibraryConfig(data=bandai_dataset_path, out=out, split="val", pairs=1, seeds=2, frames=500))


def test_bad_settings_are_refused_by_name(tmp_path: Path) -> None:
    with pytest.raises(ImitationConfigError, match=r"split must be one of \['fit', 'val'\]"):
        GeneratedLibraryConfig(data=tmp_path / "d.npz", out=tmp_path, split="ref")
    with pytest.raises(ImitationConfigError, match="pairs and seeds"):
        GeneratedLibraryConfig(data=tmp_path / "d.npz", out=tmp_path, pairs=0)
    assert main(["--data", str(tmp_path / "missing.npz"), "--out", str(tmp_path / "o")]) != 0
    assert not (tmp_path / "o").exists()
