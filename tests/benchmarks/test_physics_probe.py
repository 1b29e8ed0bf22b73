"""The physics probe (experiments/physics_probe.py): the shipped tracker started at every piece."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.cleanup_ablation import as_clip
from cosmo.data.dataset import load_dataset
from experiments.physics_probe import probe, probe_starts


def test_probe_starts_are_the_pieces_and_the_references_middles() -> None:
    seams = [1, 31, 151, 181, 301, 330, 450, 479]  # s_0 | T_1 | R_1 | T_2 | R_2 | T_3 | R_3 | T_4 | s_L
    assert probe_starts(seams, 480) == [1, 31, 91, 151, 181, 241, 301, 330, 390, 450]
    assert probe_starts(None, 200) == [0, 60, 120] and probe_starts(None, 50) == [0]
    assert probe_starts([1, 5], 6) == [1]


def test_real_walks_survive_and_pieces_that_jump_do_not(small_dataset_path, models_dir) -> None:
    ds = load_dataset(small_dataset_path)
    i = next(i for i in ds.indices("ref") if ds.content[i] == "walk" and len(ds.clip_positions(i)) >= 180)
    walk = ds.clip_positions(i).astype(np.float64)[:180]
    jumping = walk.copy()
    seams = list(range(30, 180, 30))
    for k, seam in enumerate(seams):  # every 30-frame piece placed 60 cm to the side of the last
        jumping[seam:] += np.array([0.0, 0.6 if k % 2 == 0 else -0.6, 0.0])
    result = probe([("walk", as_clip(walk, "mocap"), None), ("jumping", as_clip(jumping, "cosmo"), seams)], models_dir / "tracker")
    real, bad = result["per_clip"]["walk"], result["per_clip"]["jumping"]
    assert real["survival"] == 1.0 and real["starts"] == 2  # frames 0 and 60 (a whole 2 s after each)
    assert bad["survival"] <= 0.25 and bad["tracked_frames"] < 45
    assert bad["root_force_ratio"] > 2 * real["root_force_ratio"]


def test_probe_starts_are_told_apart_by_the_piece_they_open() -> None:
    from experiments.phase_retrieval import start_kind

    seams = [1, 31, 151, 181, 301, 330, 450, 479]  # s_0 | T_1 | R_1 | T_2 | R_2 | T_3 | R_3 | T_4 | s_L
    assert [start_kind(s, seams) for s in (1, 151, 301, 450)] == ["transition start"] * 4
    assert [start_kind(s, seams) for s in (31, 181, 330)] == ["reference start"] * 3
    assert start_kind(91, seams) == "mid-reference"


def test_the_probe_table_has_a_row_per_variant_and_a_cell_per_kind() -> None:
    from experiments.phase_retrieval import KINDS, probe_arguments, probe_table

    row = {"performed": {k: {"rate": r, "starts": n} for k, r, n in zip(KINDS, (0.25, 0.5, 1.0), (4, 2, 1))},
           "performed_all": 3 / 7, "root_force_ratio": 0.2}
    lines = probe_table({"a": row, "b": row}, "foot lock")
    assert lines[0].startswith("| foot lock | transition starts |") and len(lines) == 4
    assert lines[2] == "| a | 25% (of 4) | 50% (of 2) | 100% (of 1) | 43% | 0.200 |"
    args = probe_arguments("d").parse_args(["--pairs", "2"])
    assert args.pairs == 2 and args.seeds == 3 and args.pair_seed == 1


@pytest.mark.slow
def test_a_probe_study_writes_one_row_per_variant_from_the_same_pairs(bandai_dataset_path, models_dir, tmp_path) -> None:
    import json

    from experiments.phase_retrieval import markdown, probe_arguments, probe_study

    args = probe_arguments("d").parse_args(["--data", str(bandai_dataset_path), "--pairs", "1", "--seeds", "1", "--out", str(tmp_path)])
    variants = [("walks", {"content": "walk"}), ("any", {})]
    assert probe_study("study", args, variants, markdown) == 0
    record = json.loads((tmp_path / "study.json").read_text())
    assert list(record["rows"]) == ["walks", "any"] and record["rows"]["walks"]["content"] == "walk"
    for row in record["rows"].values():
        assert sum(v["starts"] for v in row["performed"].values()) == 10  # every seam and reference middle of 480 frames
        assert 0.0 < row["root_force_ratio"] < 2.0
    assert "| walks |" in (tmp_path / "study.md").read_text()
