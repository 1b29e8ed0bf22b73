"""The committed evaluation pairs (benchmarks/pairs.json): drawn as the module says, from real held-out takes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.generation.sequences import END, START
from benchmarks.lib.pairs import CONTENT, MARGIN_FRAMES, N_PAIRS, PAIRS_FILE, PROTOCOL, PairsError, draw, load_pairs
from cosmo.data.dataset import load_dataset


@pytest.fixture(scope="module")
def dataset(bandai_dataset_path: Path):
    return load_dataset(bandai_dataset_path)


@pytest.mark.slow
def test_the_committed_file_is_the_draw_of_the_real_dataset(dataset) -> None:
    """Drawing again from the dataset built from ../shared gives the committed file, pair for pair."""
    assert draw(dataset) == load_pairs()
    assert len(load_pairs()) == N_PAIRS


@pytest.mark.slow
def test_every_state_is_a_held_out_walking_frame_away_from_the_ends(dataset) -> None:
    held_out = {str(dataset.names[i]): i for i in dataset.indices("ref")}
    for pair in load_pairs():
        takes = []
        for spec in (pair.start, pair.end):
            name, frame = spec.rsplit(":", 1)
            assert name in held_out, f"{spec}: not a held-out (D_R) take"
            i = held_out[name]
            assert dataset.content[i] in CONTENT
            assert MARGIN_FRAMES <= int(frame) < len(dataset.clip_positions(i)) - MARGIN_FRAMES
            takes.append(name)
        assert takes[0] != takes[1]


@pytest.mark.slow
def test_no_pair_was_used_while_tuning(dataset) -> None:
    from benchmarks.cleanup_ablation import draw_pairs

    tuning = {(START, END), *draw_pairs(dataset, 8, seed=0)}
    assert not tuning & {(p.start, p.end) for p in load_pairs()}


def test_a_pair_file_of_another_protocol_or_shape_is_refused(tmp_path: Path) -> None:
    record = json.loads(PAIRS_FILE.read_text())
    old = tmp_path / "old.json"
    old.write_text(json.dumps({**record, "protocol": PROTOCOL - 1}))
    with pytest.raises(PairsError, match=f"old.json is of protocol {PROTOCOL - 1}"):
        load_pairs(old)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"protocol": PROTOCOL, "pairs": [{"start": "a:1"}]}))
    with pytest.raises(PairsError, match="bad.json is not a pair file.*'end'"):
        load_pairs(bad)
    with pytest.raises(PairsError, match="no pair file at .*missing.json"):
        load_pairs(tmp_path / "missing.json")


def test_a_benchmark_takes_the_first_pairs_and_refuses_a_count_the_file_lacks() -> None:
    from benchmarks.lib.pairs import first_pairs

    committed = load_pairs()
    assert first_pairs(3) == [(q.start, q.end) for q in committed[:3]]
    for n in (0, len(committed) + 1):
        with pytest.raises(PairsError, match=rf"--pairs must be 1\.\.{len(committed)} .*got {n}"):
            first_pairs(n)
