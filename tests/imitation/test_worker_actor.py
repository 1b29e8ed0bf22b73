"""Rollouts collected in the workers with the policy acting there (imitation.worker_rollouts,
imitation.ppo), on the real Bandai walk: the actor carried to another process is the policy and
computes its forward pass; a worker's rollout replays exactly on fresh environments; TrackingPPO
collects what stable-baselines3's collection collects; its rollout buffer
holds the current policy's values and log-probabilities of its observations and actions, and its
VecNormalize statistics are those of every observation the environments returned."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from imitation.config import EnvConfig
from imitation.errors import ImitationError
from imitation.ppo import TrackingPPO
from imitation.rollout_actor import RolloutActor
from imitation.tracking_vec_env import TrackingVecEnv
from imitation.train import make_env_fn
from imitation.vec_env import WorkerVecEnv
from imitation.worker_rollouts import RolloutRequest, collect_local_rollout, normalize_obs

N_ENVS = 4


def small_ppo(env, n_steps: int = 24, cls: type[PPO] = TrackingPPO) -> PPO:
    return cls("MlpPolicy", env, n_steps=n_steps, batch_size=40, n_epochs=1, seed=0, device="cpu",
               policy_kwargs={"net_arch": {"pi": [64, 32], "vf": [64, 32]}, "log_std_init": -0.5})


@pytest.mark.slow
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


@pytest.mark.slow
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
                             obs_mean=stats.mean, obs_var=stats.var)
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


@pytest.mark.slow
def test_worker_actor_ppo_fills_the_buffer_with_the_current_policy(walk_clip_path) -> None:
    fns = [make_env_fn(walk_clip_path, EnvConfig(), monitor=False) for _ in range(N_ENVS)]
    venv = VecNormalize(WorkerVecEnv(fns, workers=2), norm_reward=False)
    try:
        ppo = small_ppo(venv, n_steps=40)
        assert isinstance(ppo.worker_collection(venv), tuple)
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


@pytest.mark.slow
def test_a_model_that_cannot_act_in_the_workers_is_an_error_that_says_why(walk_clip_path) -> None:
    """Rewards normalised by VecNormalize: an error naming it (no silent change of path). One env in
    this process has no workers: stable-baselines3's own collection, no error."""
    single = DummyVecEnv([make_env_fn(walk_clip_path, EnvConfig(), monitor=False)])
    ppo = small_ppo(single, n_steps=8)
    assert ppo.worker_collection(single) is None
    ppo.learn(16)
    assert ppo.num_timesteps == 16
    single.close()
    fns = [make_env_fn(walk_clip_path, EnvConfig(), monitor=False) for _ in range(2)]
    venv = VecNormalize(WorkerVecEnv(fns, workers=2), norm_reward=True)
    try:
        ppo = small_ppo(venv, n_steps=8)
        with pytest.raises(ImitationError, match="cannot act in the environment workers: .*normalising rewards"):
            ppo.learn(3 * 8 * 2)
    finally:
        venv.close()


def test_the_actor_computes_the_policys_forward(walk_clip_path) -> None:
    venv = DummyVecEnv([make_env_fn(walk_clip_path, EnvConfig())])
    policy = small_ppo(venv, cls=PPO).policy
    venv.close()
    assert RolloutActor.supports(policy)
    obs = np.random.default_rng(0).standard_normal((16, *venv.observation_space.shape)).astype(np.float32)
    actions, values, log_probs = RolloutActor(policy)(obs)
    with torch.no_grad():
        want_values, want_log_probs, _ = policy.evaluate_actions(torch.as_tensor(obs), torch.as_tensor(actions))
        mean = policy.get_distribution(torch.as_tensor(obs)).distribution.mean.numpy()
    np.testing.assert_allclose(values.numpy(), want_values.numpy(), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(log_probs.numpy(), want_log_probs.numpy(), rtol=1e-5, atol=1e-5)
    noise = (actions - mean) / policy.log_std.exp().detach().numpy()  # the samples' standard-normal noise
    assert abs(noise.mean()) < 0.1 and abs(noise.std() - 1.0) < 0.1
    import gymnasium as gym

    assert not RolloutActor.supports(PPO("MlpPolicy", gym.make("CartPole-v1"), device="cpu").policy)


@pytest.mark.slow
def test_worker_collection_equals_stable_baselines3(walk_clip_path) -> None:
    """With the same weights and a (nearly) deterministic policy, TrackingPPO over two workers collects
    the rollout that stable-baselines3's collect_rollouts collects over a DummyVecEnv of the same envs:
    observations, actions, rewards, episode starts and values."""
    runs = {}
    for cls, make in ((PPO, DummyVecEnv), (TrackingPPO, lambda fns: WorkerVecEnv(fns, workers=2))):
        venv = VecNormalize(make([make_env_fn(walk_clip_path, EnvConfig(), monitor=False) for _ in range(N_ENVS)]),
                            norm_obs=False, norm_reward=False)
        venv.seed(5)
        model = small_ppo(venv, n_steps=40, cls=cls)
        with torch.no_grad():
            model.policy.log_std.fill_(-12.0)  # actions = the mean to 1e-5
        model._setup_learn(total_timesteps=40 * N_ENVS, callback=None)
        assert model.collect_rollouts(venv, model._init_callback(None), model.rollout_buffer, 40)
        buf = model.rollout_buffer
        runs[cls.__name__] = {"obs": buf.observations.copy(), "rewards": buf.rewards.copy(), "starts": buf.episode_starts.copy(),
                              "values": buf.values.copy(), "actions": buf.actions.copy()}
        venv.close()
    a, b = runs["PPO"], runs["TrackingPPO"]
    assert a["starts"][1:].any()  # an episode ended and restarted within the rollout
    np.testing.assert_array_equal(a["starts"], b["starts"])
    for key in ("obs", "actions", "rewards", "values"):
        np.testing.assert_allclose(a[key], b[key], rtol=1e-3, atol=1e-3, err_msg=key)  # the 1e-5 noise, through 40 steps of physics
