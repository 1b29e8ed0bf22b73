import numpy as np
import pytest

from cosmo.compose import ComposeConfig, Path2D, refs_for_length, sample_layout, split_lengths
from cosmo.data.dataset import load_dataset
from cosmo.data.errors import MotionDataError
from cosmo.routes import letter_route, load_route
from cosmo.search import ReferenceBank, UnreachableError, valid_references


@pytest.fixture(scope="module")
def bank(small_dataset_path):
    return ReferenceBank.build(load_dataset(small_dataset_path), "ref")


@pytest.mark.slow
def test_bank_windows_translations_and_range(bank):
    assert bank.local.shape[1:] == (120, 21, 3) and len(bank.index) == len(bank.translation)
    # each window starts at its own origin, facing +x
    np.testing.assert_allclose(bank.local[:, 0, 0, :2], 0.0, atol=1e-9)
    t_min, t_max = bank.distance_range()
    assert 0 <= t_min < 1.0 < t_max < 20.0  # standing waves to runs
    assert bank.valid.mean() > 0.8


def test_flat_ground_rules_reject_steps_and_uneven_feet(bank):
    i = int(np.flatnonzero(bank.valid)[0])
    local, contacts = bank.local[i : i + 1].copy(), bank.contacts[i : i + 1]
    assert valid_references(local, contacts)[0]
    stairs = local.copy()
    stairs[..., 2] += np.linspace(0, 0.4, 120)[None, :, None]  # climbing 40 cm
    assert not valid_references(stairs, contacts)[0]
    bumpy = local.copy()
    bumpy[:, 60:, :, 2] += 0.12  # the floor rises 12 cm mid-window
    assert not valid_references(bumpy, contacts)[0]


def test_candidates_respect_the_tolerance(bank):
    target = float(np.median(bank.distance[bank.valid]))
    cand = bank.candidates(target, 0.2)
    assert cand.size and np.all(np.abs(bank.distance[cand] - target) <= 0.2) and bank.valid[cand].all()


def test_layout_covers_the_path_and_unreachable_is_an_error(bank):
    rng = np.random.default_rng(0)
    cfg = ComposeConfig(refs=3)
    gaps = split_lengths(480 - 2 - 360, 4)
    assert gaps == [30, 30, 29, 29]
    path = Path2D(np.array([[0.0, 0.0], [12.0, 0.0]]))
    chosen, targets, spans, notes = sample_layout(path, bank, gaps, 1.2, 1.2, cfg, rng)
    assert len(chosen) == 3 and spans[0][0] >= 0 and spans[-1][1] <= path.length + 1e-6
    assert all(b > a for a, b in spans) and all(spans[k][1] <= spans[k + 1][0] + 1e-9 for k in range(2))
    with pytest.raises(UnreachableError, match="cannot be covered by 3 reference"):
        sample_layout(Path2D(np.array([[0.0, 0.0], [300.0, 0.0]])), bank, gaps, 1.2, 1.2, cfg, rng)


def test_path_and_routes(tmp_path):
    p = Path2D(np.array([[0, 0], [3, 0], [3, 4]], dtype=float))
    assert p.length == 7.0
    np.testing.assert_allclose(p.at(5.0), [3, 2])
    np.testing.assert_allclose(p.direction(5.0), [0, 1])
    r = letter_route("R", 10.0)
    np.testing.assert_allclose(r[0], 0.0)
    assert Path2D(r).length > 30
    f = tmp_path / "w.json"
    f.write_text('{"waypoints": [[2, 0], [2, 2]]}')
    np.testing.assert_allclose(load_route(str(f))[0], 0.0)  # the start is prepended
    f.write_text('{"points": []}')
    with pytest.raises(MotionDataError, match="waypoints"):
        load_route(str(f))
    with pytest.raises(FileNotFoundError, match="letter"):
        load_route(str(tmp_path / "none.json"))


def test_refs_for_length_grows_with_the_route(bank):
    assert refs_for_length(10.0, bank, 30) < refs_for_length(60.0, bank, 30)


def test_lateral_offsets_pass_through_the_draws_without_overshoot():
    """The bent path's sideways offset (ComposeConfig.jitter_path 'smooth'): 0 at both ends, each
    reference's draw at its span's middle, never beyond the draws in between, and continuous."""
    from cosmo.compose import lateral_offsets

    spans, draws = [(1.0, 5.0), (6.0, 10.0), (11.0, 15.0)], [0.4, -0.3, 0.1]
    off = lateral_offsets(spans, draws, 16.0)
    assert off(0.0) == pytest.approx(0.0) and off(16.0) == pytest.approx(0.0)
    assert [float(off(3.0)), float(off(8.0)), float(off(13.0))] == pytest.approx(draws)
    s = np.linspace(0.0, 16.0, 1601)
    assert off(s).max() <= 0.4 + 1e-12 and off(s).min() >= -0.3 - 1e-12
    assert np.abs(np.diff(off(s))).max() < 0.01  # 1 cm steps: no jump anywhere along the path
    with pytest.raises(ValueError, match="strictly inside the path"):
        lateral_offsets([(6.0, 10.0), (1.0, 5.0)], [0.1, 0.2], 16.0)
    with pytest.raises(ValueError, match="jitter_path must be one of \\('offset', 'smooth'\\)"):
        ComposeConfig(jitter_path="wiggly")
