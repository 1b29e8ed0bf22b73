"""Tracking metrics of an episode (pure)."""

from __future__ import annotations

import numpy as np
import pytest

from imitation.metrics import accel_error_mm_per_frame2, g_mpjpe_mm, tracking_metrics
from imitation.reward import TERM_NAMES


def rewards(values: np.ndarray) -> dict[str, np.ndarray]:
    return {k: values for k in TERM_NAMES}


def test_perfect_full_episode() -> None:
    ref = np.random.default_rng(0).normal(size=(11, 21, 3))
    m = tracking_metrics(rewards(np.full(10, 0.8)), ref, ref, start_frame=0, n_possible_steps=10, termination="clip_end")
    assert m.normalized_return == pytest.approx(0.8)
    assert m.normalized_length == 1.0
    assert m.success and m.g_mpjpe_mm == 0.0 and m.accel_error_mm_per_frame2 == 0.0


def test_early_termination_scales_return_and_fails() -> None:
    ref = np.zeros((6, 21, 3))
    sim = ref.copy()
    sim[1:] += np.array([0.1, 0.0, 0.0])  # 100 mm off in every stepped frame
    m = tracking_metrics(rewards(np.full(5, 0.5)), sim, ref, start_frame=3, n_possible_steps=10, termination="ground_contact")
    assert m.normalized_return == pytest.approx(0.25)  # mean 0.5 x half the clip
    assert m.normalized_length == pytest.approx(0.5)
    assert not m.success
    assert m.g_mpjpe_mm == pytest.approx(100.0)
    assert m.n_steps == 5 and m.start_frame == 3


def test_success_needs_the_distance_to_stay_below_half_a_metre() -> None:
    ref = np.zeros((4, 21, 3))
    sim = ref.copy()
    sim[2] += 0.6
    m = tracking_metrics(rewards(np.ones(3)), sim, ref, start_frame=0, n_possible_steps=3, termination="clip_end")
    assert not m.success and m.max_mean_body_distance_m > 0.5


def test_acceleration_error_ignores_constant_velocity_offsets() -> None:
    t = np.arange(8, dtype=float)[:, None, None]
    ref = np.zeros((8, 21, 3))
    drift = ref + 0.01 * t  # constant velocity: no acceleration difference
    assert accel_error_mm_per_frame2(drift, ref) == pytest.approx(0.0, abs=1e-9)
    jerk = ref.copy()
    jerk[4] += np.array([0.001, 0.0, 0.0])  # 1 mm bump: second differences 1, -2, 1 mm
    assert accel_error_mm_per_frame2(jerk, ref) == pytest.approx((1 + 2 + 1) / 6)
    assert np.isnan(accel_error_mm_per_frame2(ref[:2], ref[:2])) and np.isnan(g_mpjpe_mm(ref[:0], ref[:0]))


def test_inconsistent_inputs_are_refused() -> None:
    ref = np.zeros((4, 21, 3))
    with pytest.raises(ValueError, match="must cover the same steps"):
        tracking_metrics(rewards(np.ones(2)), ref, ref, 0, 3, "clip_end")
    with pytest.raises(ValueError, match="at least one possible step, got 0"):
        tracking_metrics(rewards(np.ones(3)), ref, ref, 0, 0, "clip_end")
