"""The physical benchmark's intervals: bootstrapped over the evaluation pairs, comparisons paired by pair."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.lib.intervals import bootstrap_ci
from benchmarks.plausibility.report import COLUMNS, HEADLINE, KINEMATIC, intervals, paired, unit_means


def _result(method: str, pair: int | None, seed: int, skate: float, success: float = 1.0) -> dict:
    kinematic = {k: 0.0 for k in KINEMATIC} | {"skate_mm_per_frame": skate}
    tracking = {k: 0.5 for k in ("normalized_return", "normalized_length", "g_mpjpe_mm", "joint_limit_fraction")} | {"success_rate": success}
    return {"method": method, "pair": pair, "seed": seed, "kinematic": kinematic, "tracking": tracking,
            "tracking_random_starts": {"normalized_return": 0.4, "normalized_length": 0.6}}


def test_a_pairs_seeds_are_averaged_first_and_mocap_counts_each_clip() -> None:
    results = [_result("cosmo", p, s, skate=10.0 * p + s) for p in range(3) for s in range(2)]
    results += [_result("mocap", None, k, skate=float(k)) for k in range(4)]
    assert unit_means(results, "cosmo", "skate_mm_per_frame") == {("pair", 0): 0.5, ("pair", 1): 10.5, ("pair", 2): 20.5}
    assert len(unit_means(results, "mocap", "skate_mm_per_frame")) == 4
    ci = intervals(results)
    assert set(ci) == {"cosmo", "mocap"} and set(ci["cosmo"]) == set(COLUMNS)
    lo, hi = ci["cosmo"]["skate_mm_per_frame"]
    assert 0.5 <= lo < 10.5 < hi <= 20.5  # the mean of the three pair means lies inside, the interval within their range
    assert ci["cosmo"]["normalized_return"] == [0.5, 0.5]  # no spread, no width
    assert intervals(results) == ci  # a fixed draw: the page repeats


def test_the_paired_difference_is_exact_when_a_method_trails_by_a_constant_on_every_pair() -> None:
    # pairs differ a lot from each other, but the rival skates exactly 3 mm/frame more on each: unpaired
    # intervals overlap, the paired one is a point at -3
    results = [_result("cosmo", p, s, skate=10.0 * p + s) for p in range(5) for s in range(3)]
    results += [_result("linear", p, s, skate=10.0 * p + s + 3.0, success=0.0) for p in range(5) for s in range(3)]
    results += [_result("mocap", None, 0, skate=1.0)]
    d = paired(results)
    assert set(d) == {"linear"} and set(d["linear"]) == set(HEADLINE)
    assert d["linear"]["skate_mm_per_frame"]["difference"] == pytest.approx(-3.0)
    assert d["linear"]["skate_mm_per_frame"]["ci95"] == pytest.approx([-3.0, -3.0])
    assert d["linear"]["success_rate"]["difference"] == 1.0 and d["linear"]["skate_mm_per_frame"]["pairs"] == 5
    ci = intervals(results)
    assert ci["linear"]["skate_mm_per_frame"][0] < ci["cosmo"]["skate_mm_per_frame"][1]


def test_a_bootstrap_of_nothing_is_nan_not_an_error() -> None:
    assert all(np.isnan(bootstrap_ci(np.array([np.nan]), np.random.default_rng(0))))
