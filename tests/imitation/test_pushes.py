"""Random kicks to the root (EnvConfig.push_interval_s): robustness training on a real walk."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cosmo.data.clip import Clip
from imitation.config import EnvConfig
from imitation.env import TrackingEnv
from imitation.errors import ImitationConfigError

KICKS = EnvConfig(random_start=False, push_interval_s=0.5, push_velocity_mps=0.4)


def push_frames(env: TrackingEnv, seed: int, steps: int = 120) -> list[int]:
    env.reset(seed=seed)
    frames = []
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        if info["pushed"]:
            frames.append(info["frame"] - 1)  # the kick came before the step's physics, at the frame it began
        if terminated or truncated:
            break
    return frames


@pytest.mark.slow
def test_kicks_come_at_the_configured_intervals_and_repeat_with_the_seed(walk_clip: Clip) -> None:
    env = TrackingEnv(clip=walk_clip, config=KICKS)
    frames = push_frames(env, seed=3)
    assert len(frames) >= 2, frames
    gaps = np.diff([0, *frames])  # from the episode's start, then kick to kick; 0.25-0.75 s at 30 fps
    assert gaps.min() >= 7 and gaps.max() <= 23, gaps
    assert push_frames(env, seed=3) == frames and push_frames(env, seed=4) != frames


def test_a_kick_changes_only_the_roots_horizontal_velocity_within_the_bound(walk_clip: Clip) -> None:
    env = TrackingEnv(clip=walk_clip, config=KICKS)
    env.reset(seed=0)
    env.frame = env._next_push_frame
    before = env.data.qvel.copy()
    assert env._maybe_push()
    change = env.data.qvel - before
    assert 0 < np.linalg.norm(change[:2]) <= KICKS.push_velocity_mps and not change[2:].any()
    assert not env._maybe_push()  # the next one is drawn later


@pytest.mark.slow
def test_no_kicks_by_default_nor_in_evaluation(walk_clip: Clip) -> None:
    assert push_frames(TrackingEnv(clip=walk_clip, config=EnvConfig(random_start=False)), seed=0, steps=60) == []
    evaluation = KICKS.for_evaluation(random_start=True)
    assert evaluation.push_interval_s is None and evaluation.random_start
    assert dataclasses.replace(evaluation, push_interval_s=1.0, random_start=False) == dataclasses.replace(KICKS, push_interval_s=1.0)


def test_bad_kick_settings_are_refused() -> None:
    with pytest.raises(ImitationConfigError, match="push_interval_s must be > 0"):
        EnvConfig(push_interval_s=0.0)
    with pytest.raises(ImitationConfigError, match="push_velocity_mps must be >= 0"):
        EnvConfig(push_velocity_mps=-1.0)
