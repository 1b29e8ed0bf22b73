"""The claims benchmark's statistics and seam measure (benchmarks/claims.py), without the networks."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.claims import bootstrap_ci, seam_errors, seed_bootstrap, seed_networks, summarize
from cosmo.data.dataset import load_dataset
from cosmo.models.features import root_xy


def test_bootstrap_resamples_whole_groups() -> None:
    rng = np.random.default_rng(1)
    groups = np.repeat(np.arange(40), 5)
    values = rng.normal(size=40)[groups] + 0.01 * rng.normal(size=200)  # the groups carry the variance
    lo, hi = bootstrap_ci(values, groups, 2000)
    assert lo < values.mean() < hi
    # five copies of each group's value are one observation, not five: the interval is that of 40 values
    se_groups = values.reshape(40, 5).mean(1).std() / np.sqrt(40)
    assert 0.7 * 3.92 * se_groups < hi - lo < 1.3 * 3.92 * se_groups
    assert bootstrap_ci(np.full(10, 2.5), np.arange(10), 100) == (2.5, 2.5)


def test_paired_differences_see_a_small_consistent_gain() -> None:
    rng = np.random.default_rng(2)
    base = rng.normal(50, 10, size=300)  # large spread between items, the same for both methods
    rows = summarize({"cosmo": base, "rival": base + 1.0 + 0.1 * rng.normal(size=300)}, np.arange(300), 1000)
    lo, hi = rows["rival"]["minus_cosmo"]["ci"]
    assert 0.9 < lo < 1.0 < hi < 1.1  # paired: the 1 mm gain is resolved although the means' intervals overlap
    assert rows["rival"]["ci"][0] < rows["cosmo"]["ci"][1]


@pytest.mark.slow
def test_seam_errors_measure_a_transition_that_misses_its_goal(small_dataset_path) -> None:
    ds = load_dataset(small_dataset_path)
    walk = ds.clip_positions(0).astype(np.float64)[:100]
    seams = [1, 30, 60, 90]  # s_0 | T_1 (1..29) | R_1 (30..59) | T_2 (60..89) | s_L...
    root_mm, head_deg = seam_errors(walk, seams)
    assert len(root_mm) == 2 and root_mm.max() < 60 and head_deg.max() < 10  # real motion leads on
    moved = walk.copy()
    moved[30:] += np.array([0.4, 0.0, 0.0])  # R_1 and after placed 40 cm away
    moved_mm, _ = seam_errors(moved, seams)
    own = 2 * root_xy(walk[29]) - root_xy(walk[28]) - root_xy(walk[30])  # the real motion's own residual
    expected = np.linalg.norm(own - np.array([0.4, 0.0])) * 1000
    np.testing.assert_allclose(moved_mm[0], expected, rtol=1e-9)
    assert moved_mm[0] > 340 and moved_mm[1] == root_mm[1]  # only the moved seam changes


@pytest.mark.slow
def test_training_seed_intervals_count_the_spread_between_seeds() -> None:
    """A rival 1 mm worse in every seed is resolved; one whose seeds scatter by +-3 mm is not,
    although each of its seeds alone would be told apart from COSMO by the take bootstrap."""
    rng = np.random.default_rng(3)
    base = rng.normal(50, 10, size=300)
    takes = np.arange(300) // 3
    cosmo = np.stack([base + 0.05 * rng.normal(size=300) for _ in range(3)])
    steady = np.stack([base + 1.0 + 0.05 * rng.normal(size=300) for _ in range(3)])
    scattered = np.stack([base + shift + 0.05 * rng.normal(size=300) for shift in (-2.0, 1.0, 4.0)])
    rows = seed_bootstrap({"cosmo": cosmo, "steady": steady, "scattered": scattered}, takes, 2000)
    assert rows["steady"]["minus_cosmo"]["ci"][0] > 0.5
    lo, hi = rows["scattered"]["minus_cosmo"]["ci"]
    assert lo < 0 < hi and abs(rows["scattered"]["minus_cosmo"]["mean"] - 1.0) < 0.05
    assert rows["scattered"]["seeds"] == 3 and len(rows["scattered"]["per_seed"]) == 3
    one = summarize({"cosmo": cosmo[0], "scattered": scattered[2]}, takes, 500)["scattered"]["minus_cosmo"]["ci"]
    assert one[0] > 3.0  # a single seed's interval says nothing of the other seeds


def test_seed_networks_are_found_by_folder_and_seed(tmp_path) -> None:
    for name in ("global_s2", "global_s10", "baseline3_s1", "baseline3_x", "baseline3_sx"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "model.pt").write_bytes(b"")
        (tmp_path / name / "config.json").write_text('{"epochs": 2}')
        (tmp_path / name / "loss.csv").write_text("epoch,train_loss\n1,0.5\n2,0.4\n")
    found = seed_networks(tmp_path / "models", tmp_path)
    assert [f.parent.name for f in found["cosmo"]] == ["global", "global_s2", "global_s10"]
    assert [f.parent.name for f in found["baseline3"]] == ["baseline3", "baseline3_s1"]
    assert len(found["baseline1"]) == 1
    assert all(len(v) == 1 for v in seed_networks(tmp_path / "models", None).values())

    (tmp_path / "global_s3").mkdir()  # a run still training: model.pt after each epoch, not all epochs logged
    (tmp_path / "global_s3" / "model.pt").write_bytes(b"")
    (tmp_path / "global_s3" / "config.json").write_text('{"epochs": 30}')
    (tmp_path / "global_s3" / "loss.csv").write_text("epoch,train_loss\n1,0.5\n")
    with pytest.raises(ValueError, match=r"global_s3: training not finished \(1 of 30 epochs logged\)"):
        seed_networks(tmp_path / "models", tmp_path)


@pytest.mark.slow
def test_goal_jitter_row_is_labelled_from_its_run_and_judged_in_words(tmp_path) -> None:
    import json

    from benchmarks.claims import GOAL_JITTER, goal_jitter_label, verdicts

    run = tmp_path / "jitter"
    run.mkdir()
    (run / "config.json").write_text(json.dumps({"goal_jitter_deg": 30.0, "goal_jitter_m": 0.15}))
    assert goal_jitter_label(run) == "COSMO trained with goal jitter (30 deg, 0.15 m)"
    (run / "config.json").write_text(json.dumps({"goal_jitter_deg": 0.0, "goal_jitter_m": 0.0}))
    with pytest.raises(ValueError, match="records no goal jitter"):
        goal_jitter_label(run)

    rng = np.random.default_rng(3)
    base = rng.normal(10, 3, size=60)
    comp = {k: summarize({"cosmo": base, "baseline1": base + 5, "baseline2": base + 5, "baseline3": base + 5, GOAL_JITTER: base - 2},
                         np.arange(60), 500) for k in ("heading_deg", "root_mm")}
    held = summarize({"cosmo": base, "baseline1": base + 5, "baseline2": base + 5, "baseline3": base + 5, GOAL_JITTER: base + 3},
                     np.arange(60), 500)
    r = {"labels": {m: m for m in ("cosmo", "baseline1", "baseline2", "baseline3", GOAL_JITTER)},
         "held_out": {"40": {"rows": held}}, "composition": comp}
    words = [v for v in verdicts(r) if "goal jitter" in v]
    assert len(words) == 3
    assert "closer to it than the shipped COSMO" in words[0] and "[-2, -2] mm" in words[1]
    assert "worse than the shipped COSMO" in words[2]
