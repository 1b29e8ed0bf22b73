"""TrackingEnv continues an episode from a saved simulated state (imitation.perform's closed loop relies on it)."""

from __future__ import annotations

import numpy as np
import pytest

from cosmo.data.clip import Clip
from imitation.config import EnvConfig
from imitation.env import TrackingEnv
from imitation.errors import ImitationError


def rollout(env: TrackingEnv, actions: np.ndarray) -> list[np.ndarray]:
    out = []
    for a in actions:
        env.step(a)
        out.append(env.data.qpos.copy())
    return out


def test_a_reset_from_a_saved_state_continues_the_episode_to_the_bit(walk_clip: Clip) -> None:
    config = EnvConfig(random_start=False)
    actions = np.random.default_rng(0).uniform(-0.3, 0.3, (40, 48)).astype(np.float32)
    whole = TrackingEnv(clip=walk_clip, config=config)
    whole.reset(options={"start_frame": 0})
    straight = rollout(whole, actions)

    split = TrackingEnv(clip=walk_clip, config=config)
    split.reset(options={"start_frame": 0})
    first = rollout(split, actions[:15])
    saved = split.physics_state()
    rollout(split, actions[15:25])  # wander off, then come back to the saved state
    obs, info = split.reset(options={"start_frame": 15, "physics_state": saved})
    assert info["frame"] == 15
    rest = rollout(split, actions[15:])
    np.testing.assert_array_equal(np.array(first + rest), np.array(straight))
    # the observation is the one an uninterrupted episode has at that frame
    again = TrackingEnv(clip=walk_clip, config=config)
    again.reset(options={"start_frame": 0})
    rollout(again, actions[:14])
    expected, *_ = again.step(actions[14])
    np.testing.assert_array_equal(obs, expected)


def test_a_state_of_the_wrong_size_is_refused_by_name(walk_clip: Clip) -> None:
    env = TrackingEnv(clip=walk_clip, config=EnvConfig(random_start=False))
    env.reset()
    bad = env.physics_state()[:-1]
    with pytest.raises(ImitationError, match=r"physics_state.*finite numbers"):
        env.reset(options={"start_frame": 3, "physics_state": bad})
    nan = env.physics_state()
    nan[5] = np.nan
    with pytest.raises(ImitationError, match=r"physics_state"):
        env.reset(options={"start_frame": 3, "physics_state": nan})
