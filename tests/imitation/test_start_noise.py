"""Perturbed starts (EnvConfig.start_velocity_noise_radps; imitation.evaluate --start-velocity-noise-radps) on a real walk."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from cosmo.data.clip import Clip
from imitation.config import EnvConfig, EvalConfig
from imitation.env import TrackingEnv
from imitation.errors import ImitationConfigError
from imitation.evaluate import evaluate

TRACKER = Path(__file__).resolve().parents[2] / "models" / "tracker"


def start_state(env: TrackingEnv, seed: int) -> tuple[np.ndarray, np.ndarray]:
    obs, _ = env.reset(seed=seed, options={"start_frame": 0})
    return env.data.qvel.copy(), obs


def test_noise_moves_only_the_hinges_velocities_and_repeats_with_the_seed(walk_clip: Clip) -> None:
    exact = TrackingEnv(clip=walk_clip, config=EnvConfig(random_start=False))
    noisy = TrackingEnv(clip=walk_clip, config=EnvConfig(random_start=False, start_velocity_noise_radps=0.5))
    qvel0, obs0 = start_state(exact, seed=0)
    np.testing.assert_array_equal(qvel0, exact.reference.qvel[0])
    qvel, obs = start_state(noisy, seed=1)
    change = qvel - qvel0
    hinges = np.zeros(noisy.model.nv, dtype=bool)
    hinges[noisy.hinge_dofs] = True
    assert not change[~hinges].any()  # the root's (free joint's) velocity is the reference's
    assert 0.3 < np.std(change[hinges]) < 0.7  # 0.5 rad/s over the humanoid's hinges
    assert not np.array_equal(obs, obs0)  # the observation reads the perturbed state
    np.testing.assert_array_equal(start_state(noisy, seed=1)[0], qvel)
    assert not np.array_equal(start_state(noisy, seed=2)[0], qvel)
    np.testing.assert_array_equal(noisy.data.qpos, exact.reference.qpos[0])  # the pose is not touched


def test_evaluations_start_exactly_unless_asked() -> None:
    training = EnvConfig(start_velocity_noise_radps=0.3, push_interval_s=1.0)
    assert training.for_evaluation().start_velocity_noise_radps == 0.0
    assert training.for_evaluation(start_velocity_noise_radps=0.02).start_velocity_noise_radps == 0.02
    assert dataclasses.replace(training.for_evaluation(), start_velocity_noise_radps=0.3, push_interval_s=1.0,
                               random_start=True) == training


@pytest.mark.parametrize("bad", [-0.1, float("nan"), float("inf")])
def test_bad_noise_is_refused_by_name(bad: float) -> None:
    with pytest.raises(ImitationConfigError, match="start_velocity_noise_radps must be finite and >= 0"):
        EnvConfig(start_velocity_noise_radps=bad)
    with pytest.raises(ImitationConfigError, match="start_velocity_noise_radps must be finite and >= 0"):
        EvalConfig(start_velocity_noise_radps=bad)


@pytest.mark.slow
def test_perturbed_episodes_of_the_shipped_tracker_differ_and_exact_ones_do_not(walk_clip_path: Path) -> None:
    exact = evaluate(TRACKER, EvalConfig(clip=walk_clip_path, episodes=2))["episodes"]
    assert exact[0]["normalized_return"] == exact[1]["normalized_return"]
    noisy = evaluate(TRACKER, EvalConfig(clip=walk_clip_path, episodes=2, start_velocity_noise_radps=0.02))["episodes"]
    assert noisy[0]["normalized_return"] != noisy[1]["normalized_return"]
    assert all(e["start_frame"] == 0 for e in noisy)
    again = evaluate(TRACKER, EvalConfig(clip=walk_clip_path, episodes=2, start_velocity_noise_radps=0.02))["episodes"]
    assert [e["normalized_return"] for e in again] == [e["normalized_return"] for e in noisy]  # seeded
