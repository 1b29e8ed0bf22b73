"""Rollouts collected in the workers with the policy acting there (imitation.worker_rollouts,
imitation.worker_actor_ppo), on the real Bandai walk: the actor carried to another process is the
policy; a worker's rollout replays exactly on fresh environments; WorkerActorPPO's rollout buffer
holds the current policy's values and log-probabilities of its observations and actions, and its
VecNormalize statistics are those of every observation the environments returned."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from imitation.config import EnvConfig
from imitation.rollout_actor import RolloutActor
from imitation.tracking_vec_env import TrackingVecEnv
from imitation.train import make_env_fn
from imitation.vec_env import WorkerVecEnv
from imitation.worker_actor_ppo import WorkerActorPPO
from imitation.worker_rollouts import RolloutRequest, collect_local_rollout, normalize_obs

N_ENVS = 4


def small_ppo(env, n_steps: int = 24) -> WorkerActorPPO:
    return WorkerActorPPO("MlpPolicy", env, n_steps=n_steps, batch_size=40, n_epochs=1, seed=0, device="cpu",
                          policy_kwargs={"net_arch": {"pi": [64, 32], "vf": [64, 32]}, "log_std_init": -0.5})  # fmt: skip


def test_the_actor_from_its_state_is_the_policy(walk_clip_path) -> None:
    env = TrackingVecEnv([make_env_fn(walk_clip_path, EnvConfig(), monitor=False) for _ in range(2)])
    policy = small_ppo(env).policy
    obs = np.random.default_rng(0).standard_normal((5, env.observation_space.shape[0])).astype(np.float32)
    here, there = RolloutActor(policy), RolloutActor.from_state(RolloutActor(policy).state())
    torch.manual_seed(4)
    a, v, lp = here(obs)
    torch.manual_seed(4)
    a2, v2, lp2 = there(obs)
    np.testing.assert_array_equal(a, a2)
    torch.testing.assert_close(v, v2)
    torch.testing.assert_close(lp, lp2)
    with torch.no_grad():
        values, log_prob, _ = policy.evaluate_actions(torch.as_tensor(obs), torch.as_tensor(a))
    torch.testing.assert_close(there.values(obs), values, rtol=1e-5, atol=1e-5)
    torch.testing.assert_close(lp2, log_prob, rtol=1e-5, atol=1e-5)
    env.close()


def test_a_worker_rollout_replays_on_fresh_environments(walk_clip_path) -> None:
    """The rollout's recorded actions, stepped on environments with the same seeds, give back its
    raw observations, rewards and dones, episodes ending and resetting within it; the same seed
    gives the same rollout."""
    config = EnvConfig()
    fns = [make_env_fn(walk_clip_path, config, monitor=False) for _ in range(N_ENVS)]
    envs, replay, again = TrackingVecEnv(fns), TrackingVecEnv(fns), TrackingVecEnv(fns)
    ppo = small_ppo(envs)
    for venv in (envs, replay, again):
        venv.seed(11)
    start = envs.reset()
    replay.reset()
    again.reset()
    stats = RunningMeanStd(shape=start.shape[1:])
    stats.update(start)
    request = RolloutRequest(RolloutActor(ppo.policy).state(), 60, 123, 0.95, ppo.action_space.low, ppo.action_space.high,
                             obs_mean=stats.mean, obs_var=stats.var)  # fmt: skip
    rollout = collect_local_rollout(envs, start, request)
    np.testing.assert_array_equal(rollout.obs[0], normalize_obs(start, request))
    ends = 0
    for t in range(60):
        np.testing.assert_array_equal(rollout.obs[t], normalize_obs(start if t == 0 else rollout.next_raw_obs[t - 1], request))
        replay.step_async(np.clip(rollout.actions[t], request.action_low, request.action_high))
        obs, rew, done, infos = replay.step_wait()
        np.testing.assert_array_equal(rollout.next_raw_obs[t], obs)
        np.testing.assert_array_equal(rollout.env_rewards[t], rew.astype(np.float32))
        np.testing.assert_array_equal(rollout.dones[t], done)
        for k in np.flatnonzero(done):
            ends += 1
            np.testing.assert_array_equal(rollout.infos[t][k]["terminal_observation"], normalize_obs(infos[k]["terminal_observation"], request))
            truncated = infos[k]["TimeLimit.truncated"]
            assert (rollout.rewards[t, k] != rollout.env_rewards[t, k]) == truncated
    assert ends >= 2  # uniform random starts and a barely trained policy: episodes end early
    assert not np.array_equal(rollout.actions[0], rollout.actions[1])
    repeated = collect_local_rollout(again, start, request)
    np.testing.assert_array_equal(repeated.actions, rollout.actions)
    np.testing.assert_array_equal(repeated.next_raw_obs, rollout.next_raw_obs)
    for venv in (envs, replay, again):
        venv.close()


class RecordRaw(BaseCallback):
    """Counts the steps and episodes the callbacks see, and keeps each step's dones."""

    def __init__(self) -> None:
        super().__init__()
        self.steps = self.episodes = 0
        self.dones: list[np.ndarray] = []

    def _on_step(self) -> bool:
        self.steps += 1
        self.dones.append(np.array(self.locals["dones"]))
        self.episodes += sum("episode" in info for info in self.locals["infos"])
        return True


def test_worker_actor_ppo_fills_the_buffer_with_the_current_policy(walk_clip_path) -> None:
    fns = [make_env_fn(walk_clip_path, EnvConfig(), monitor=False) for _ in range(N_ENVS)]
    venv = VecNormalize(WorkerVecEnv(fns, workers=2, local_vec_env=TrackingVecEnv), norm_reward=False)
    try:
        ppo = small_ppo(venv, n_steps=40)
        assert isinstance(ppo._worker_actor(venv), tuple)
        seen = RecordRaw()
        ppo._setup_learn(40 * N_ENVS, seen)
        seen.init_callback(ppo)
        count_before = venv.obs_rms.count
        assert ppo.collect_rollouts(venv, seen, ppo.rollout_buffer, 40)
        buf = ppo.rollout_buffer
        assert buf.full and seen.steps == 40 and ppo.num_timesteps == 40 * N_ENVS
        assert seen.episodes >= 1 and len(ppo.ep_info_buffer) == seen.episodes
        obs = torch.as_tensor(buf.observations.reshape(40 * N_ENVS, -1))
        actions = torch.as_tensor(buf.actions.reshape(40 * N_ENVS, -1))
        with torch.no_grad():
            values, log_prob, _ = ppo.policy.evaluate_actions(obs, actions)
        np.testing.assert_allclose(buf.values.reshape(-1), values.numpy().reshape(-1), rtol=1e-4, atol=1e-4)
        np.testing.assert_allclose(buf.log_probs.reshape(-1), log_prob.numpy(), rtol=1e-4, atol=1e-3)
        assert venv.obs_rms.count == pytest.approx(count_before + 40 * N_ENVS)
        np.testing.assert_array_equal(buf.episode_starts[1:].astype(bool), np.array(seen.dones[:-1]))
        assert np.array(seen.dones).any()
        # the policy's next rollout starts where this one ended, normalised with the updated statistics
        np.testing.assert_allclose(ppo._last_obs, venv.normalize_obs(venv.old_obs), rtol=1e-6, atol=1e-6)
        ppo.learn(2 * 40 * N_ENVS, reset_num_timesteps=False)  # an update and another rollout run
        assert ppo.num_timesteps == 3 * 40 * N_ENVS
    finally:
        venv.close()


def test_a_model_that_cannot_act_in_the_workers_says_why_once(walk_clip_path) -> None:
    """Rewards normalised by VecNormalize: the learner collects, with one warning naming the reason.
    One env in this process has no workers to act in: no reason, no warning."""
    single = DummyVecEnv([make_env_fn(walk_clip_path, EnvConfig(), monitor=False)])
    assert small_ppo(single, n_steps=8)._worker_actor(single) is None
    single.close()
    fns = [make_env_fn(walk_clip_path, EnvConfig(), monitor=False) for _ in range(2)]
    venv = VecNormalize(WorkerVecEnv(fns, workers=2, local_vec_env=TrackingVecEnv), norm_reward=True)
    try:
        ppo = small_ppo(venv, n_steps=8)
        assert "normalises rewards" in ppo._worker_actor(venv)
        with pytest.warns(RuntimeWarning, match="act_in_workers: the learner acts instead.*normalises rewards") as caught:
            ppo.learn(3 * 8 * 2)
        assert sum("act_in_workers" in str(w.message) for w in caught) == 1
        assert ppo.num_timesteps == 3 * 8 * 2
    finally:
        venv.close()
