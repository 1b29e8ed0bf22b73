"""The validation takes carved from D_T (cosmo.data.split.validation_takes; imitation's splits "fit" and "val")."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from cosmo.data.dataset import load_dataset
from cosmo.data.split import validation_takes
from imitation.library import ClipFilter, ClipSelectionError, dataset_clips


@pytest.mark.slow
def test_one_whole_take_of_every_content_and_style_of_d_t_and_none_of_d_r(bandai_dataset_path: Path) -> None:
    ds = load_dataset(bandai_dataset_path)
    val = validation_takes(ds.names, ds.content, ds.style, ds.split)
    assert not (val & (ds.split == "ref")).any()
    groups = Counter(zip(ds.content[val], ds.style[val]))
    every = set(zip(ds.content[ds.split == "train"], ds.style[ds.split == "train"]))
    assert set(groups) == every and set(groups.values()) == {1}
    # by name alone: the same takes whatever order or other clips the build holds
    order = np.random.default_rng(0).permutation(ds.n_clips)
    keep = order[: ds.n_clips // 2]
    again = validation_takes(ds.names[order], ds.content[order], ds.style[order], ds.split[order])
    assert set(ds.names[order][again]) == set(ds.names[val])
    half = validation_takes(ds.names[keep], ds.content[keep], ds.style[keep], ds.split[keep])
    assert set(ds.names[keep][half]) <= set(ds.names) and half.sum() > 0


@pytest.mark.slow
def test_fit_and_val_partition_d_t(bandai_dataset_path: Path) -> None:
    names = {s: {n for n, _ in dataset_clips(bandai_dataset_path, ClipFilter(split=s))} for s in ("train", "fit", "val", "ref")}
    assert names["fit"] | names["val"] == names["train"] and not names["fit"] & names["val"]
    assert not names["val"] & names["ref"] and len(names["val"]) == 42
    runs = {n for n, _ in dataset_clips(bandai_dataset_path, ClipFilter(content=("run",), split="val"))}
    assert len(runs) == 7 and all("_run_" in n for n in runs)


def test_a_bad_split_is_named_with_the_choices(bandai_dataset_path: Path) -> None:
    with pytest.raises(ClipSelectionError, match=r"split must be 'train', 'fit', 'val', 'ref' or 'all', got 'validation'"):
        dataset_clips(bandai_dataset_path, ClipFilter(split="validation"))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="one entry a clip"):
        validation_takes(["a", "b"], ["walk"], ["normal", "normal"], ["train", "train"])
