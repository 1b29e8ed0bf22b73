"""TrackingVecEnv (a worker's environments stepped as one batch) against stepping them one at a
time: DummyVecEnv of Monitor-wrapped TrackingEnvs, on two real clips of different lengths."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from cosmo.data.clip import Clip
from imitation.config import EnvConfig
from imitation.env import TrackingEnv, step_tracking_envs
from imitation.errors import ImitationError
from imitation.library import save_library
from imitation.tracking_vec_env import TrackingVecEnv
from imitation.train import make_env_fn
from imitation.vec_env import WorkerVecEnv

N_ENVS = 4


@pytest.fixture(scope="module")
def two_clips_path(walk_clip, tmp_path_factory):
    """The walk and its first 80 frames: episodes of different lengths in one batch."""
    short = Clip(walk_clip.positions[:80], walk_clip.fps, walk_clip.method, walk_clip.meta, contacts=walk_clip.contacts[:80],
                 qpos=walk_clip.qpos[:80], qvel=walk_clip.qvel[:80])
    return save_library(tmp_path_factory.mktemp("two") / "two.npz", [("walk", walk_clip), ("walk_start", short)])


def actions_that_end_episodes(n_steps: int) -> np.ndarray:
    rng = np.random.default_rng(5)
    return (0.8 * rng.standard_normal((n_steps, N_ENVS, 48))).clip(-1, 1).astype(np.float32)


def assert_same_step(got, want) -> int:
    """One vector step of two vec envs agrees; returns how many episodes ended in it."""
    (obs, rew, done, infos), (obs_w, rew_w, done_w, infos_w) = got, want
    np.testing.assert_allclose(obs, obs_w, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(rew, rew_w, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(done, done_w)
    for info, info_w in zip(infos, infos_w):
        assert info.keys() == info_w.keys()
        for key in ("frame", "clip", "TimeLimit.truncated"):
            assert info[key] == info_w[key]
        assert info["reward_total"] == pytest.approx(info_w["reward_total"], rel=1e-12, abs=1e-15)
        if "episode" in info_w:
            assert info["episode"]["l"] == info_w["episode"]["l"]
            assert info["episode"]["r"] == pytest.approx(info_w["episode"]["r"], abs=2e-6)
            assert info["tracking"]["termination"] == info_w["tracking"]["termination"]
            assert info["tracking"]["normalized_return"] == pytest.approx(info_w["tracking"]["normalized_return"], rel=1e-9)
            np.testing.assert_allclose(info["terminal_observation"], info_w["terminal_observation"], rtol=1e-6, atol=1e-6)
    return int(done.sum())


@pytest.mark.slow
def test_batch_steps_equal_one_env_at_a_time(two_clips_path) -> None:
    """Same seeds and actions: the same observations, rewards, dones, infos, Monitor episodes and
    auto-resets (random starts on two clips, many early terminations)."""
    config = EnvConfig()
    one_by_one = DummyVecEnv([make_env_fn(two_clips_path, config) for _ in range(N_ENVS)])
    batched = TrackingVecEnv([make_env_fn(two_clips_path, config, monitor=False) for _ in range(N_ENVS)])
    for venv in (one_by_one, batched):
        venv.seed(3)
    np.testing.assert_array_equal(batched.reset(), one_by_one.reset())
    ends = sum(assert_same_step(batched.step(a), one_by_one.step(a)) for a in actions_that_end_episodes(120))
    assert ends >= 8
    clips = {e.clip_names[e.clip_index] for e in batched.tracking_envs}
    assert batched.get_attr("clip_index") == one_by_one.get_attr("clip_index") and clips <= {"walk", "walk_start"}


@pytest.mark.slow
def test_batched_workers_equal_one_env_at_a_time(two_clips_path) -> None:
    """Through WorkerVecEnv (2 processes, each stepping its envs as one batch), the same steps as a
    DummyVecEnv of Monitor-wrapped envs in this process."""
    config = EnvConfig()
    want = DummyVecEnv([make_env_fn(two_clips_path, config) for _ in range(N_ENVS)])
    got = WorkerVecEnv([make_env_fn(two_clips_path, config, monitor=False) for _ in range(N_ENVS)], workers=2)
    try:
        want.seed(8)
        got.seed(8)
        np.testing.assert_array_equal(got.reset(), want.reset())
        ends = sum(assert_same_step(got.step(a), want.step(a)) for a in actions_that_end_episodes(60))
        assert ends >= 4
    finally:
        want.close()
        got.close()


def test_wrapped_envs_and_bad_actions_are_refused(walk_clip_path) -> None:
    with pytest.raises(ImitationError, match=r"bare TrackingEnvs.*\['Monitor'.*monitor=False"):
        TrackingVecEnv([make_env_fn(walk_clip_path, EnvConfig()) for _ in range(2)])
    envs = [TrackingEnv(clip_path=walk_clip_path) for _ in range(2)]
    with pytest.raises(ImitationError, match="call reset"):
        step_tracking_envs(envs, np.zeros((2, 48)))
    for env in envs:
        env.reset(seed=0)
    with pytest.raises(ImitationError, match=r"actions must have shape \(2, 48\).*got \(2, 47\)"):
        step_tracking_envs(envs, np.zeros((2, 47)))
    with pytest.raises(ImitationError, match=r"actions must have shape \(2, 48\).*got \(48,\)"):
        step_tracking_envs(envs, np.zeros(48))


@pytest.mark.slow
def test_workers_given_wrapped_envs_raise_the_reason_in_the_learner(two_clips_path) -> None:
    with pytest.raises(ImitationError, match="TrackingVecEnv steps bare TrackingEnvs"):
        WorkerVecEnv([make_env_fn(two_clips_path, EnvConfig()) for _ in range(2)], workers=2)
