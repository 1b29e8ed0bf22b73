"""Gait-phase features and phase-matched retrieval (cosmo.gait_phase, ComposeConfig.phase_match), on real walks."""

from __future__ import annotations

import numpy as np
import pytest

from cosmo.compose import ComposeConfig, Path2D, sample_layout, split_lengths
from cosmo.data.dataset import load_dataset
from cosmo.gait_phase import continuation, gait_features, phase_cost
from cosmo.models.features import Frame2D
from cosmo.search import ReferenceBank


@pytest.fixture(scope="module")
def ds(small_dataset_path):
    return load_dataset(small_dataset_path)


@pytest.fixture(scope="module")
def bank(ds):
    return ReferenceBank.build(ds, "ref")


def _walk(ds) -> np.ndarray:
    i = next(i for i in ds.indices("ref") if ds.content[i] == "walk" and ds.clip_lengths()[i] >= 150)
    return ds.clip_positions(i).astype(np.float64)


def test_features_do_not_depend_on_where_the_body_stands_or_faces(ds) -> None:
    pair = _walk(ds)[40:42]
    moved = Frame2D(np.array([3.0, -7.0]), 2.1).to_world(pair)
    np.testing.assert_allclose(gait_features(moved, 30.0), gait_features(pair, 30.0), atol=1e-9)
    assert phase_cost(moved[None], pair, 30.0)[0] < 1e-9


def test_a_walk_is_nearer_its_own_phase_a_stride_later_than_half_a_stride_later(ds) -> None:
    walk = _walk(ds)
    # the stride from the left toe's planted frames: the frames a foot lands again
    costs = phase_cost(np.stack([walk[t : t + 2] for t in range(40, 100)]), walk[40:42], 30.0)
    half = int(np.argmax(costs[:25]))  # the other foot forward: the farthest phase within a step or so
    stride = half + int(np.argmin(costs[half:half + 30]))  # back to the same phase
    assert costs[stride] < 0.5 * costs[half]
    assert 20 <= stride <= 45  # a walking stride is about 1 s at 30 fps


def test_continuation_is_none_past_the_recording() -> None:
    frames = np.zeros((10, 21, 3))
    assert continuation(frames, 8).shape == (2, 21, 3)
    assert continuation(frames, 9) is None and continuation(None, 0) is None


@pytest.mark.slow
def test_phase_match_draws_among_the_best_matching_windows(ds, bank) -> None:
    walk = _walk(ds)
    gaps = split_lengths(480 - 2 - 360, 4)
    path = Path2D(np.array([[0.0, 0.0], [12.0, 0.0]]))
    beyond = walk[41:]
    expected = continuation(beyond, gaps[0])
    picked_costs = []
    for seed in range(4):
        chosen, _, _, notes = sample_layout(path, bank, gaps, 1.2, 1.2, ComposeConfig(refs=3, phase_match=2),
                                            np.random.default_rng(seed), start_beyond_w=beyond)
        assert "gait phase matched at its start" in notes[0]
        first = chosen[0]
        picked_costs.append(phase_cost(bank.local[first : first + 1, :2], expected, 30.0)[0])
    # the same draw without the phase: its candidates' costs are spread, the phase-matched picks are the lowest
    chosen, targets, _, _ = sample_layout(path, bank, gaps, 1.2, 1.2, ComposeConfig(refs=3), np.random.default_rng(0))
    cand = bank.candidates(float(targets[0]), ComposeConfig().tolerance_m)
    all_costs = phase_cost(bank.local[cand, :2], expected, 30.0)
    assert max(picked_costs) <= np.quantile(all_costs, 0.25)


def test_without_a_recording_past_the_gap_the_draw_says_so(bank) -> None:
    gaps = split_lengths(480 - 2 - 360, 4)
    path = Path2D(np.array([[0.0, 0.0], [12.0, 0.0]]))
    _, _, _, notes = sample_layout(path, bank, gaps, 1.2, 1.2, ComposeConfig(refs=3, phase_match=2), np.random.default_rng(0),
                                   start_beyond_w=np.zeros((5, 21, 3)))
    assert "no recording goes on past the gap" in notes[0]


def test_phase_match_must_be_positive() -> None:
    with pytest.raises(ValueError, match="phase_match must be >= 1"):
        ComposeConfig(phase_match=0)
