"""Double-buffered collection: WorkerVecEnv groups, the fused RolloutActor and PipelinedPPO,
each checked against stable-baselines3's own synchronous path on the real Bandai walk."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from imitation.config import EnvConfig
from imitation.pipelined_ppo import PipelinedPPO
from imitation.rollout_actor import RolloutActor
from imitation.train import make_env_fn
from imitation.vec_env import WorkerVecEnv

N_ENVS = 4


@pytest.fixture()
def fns(walk_clip_path):
    return [make_env_fn(walk_clip_path, EnvConfig()) for _ in range(N_ENVS)]


def test_group_steps_equal_full_steps(fns) -> None:
    """Stepping the two groups in turn gives every environment what a full step gives it."""
    rng = np.random.default_rng(1)
    actions = (0.6 * rng.standard_normal((40, N_ENVS, 48))).clip(-1, 1).astype(np.float32)
    full, grouped = DummyVecEnv(fns), WorkerVecEnv(fns, workers=2, groups=2)
    try:
        assert sorted(np.concatenate(grouped.group_ids).tolist()) == list(range(N_ENVS))
        assert all(len(ids) == 2 for ids in grouped.group_ids)
        full.seed(3)
        grouped.seed(3)
        np.testing.assert_array_equal(full.reset(), grouped.reset())
        ends = 0
        for a in actions:
            obs, rew, done, infos = full.step(a)
            for g, ids in enumerate(grouped.group_ids):
                grouped.step_group_async(g, a[ids])
            for g, ids in enumerate(grouped.group_ids):
                obs_g, rew_g, done_g, infos_g = grouped.step_group_wait(g)
                np.testing.assert_array_equal(obs_g, obs[ids])
                np.testing.assert_array_equal(rew_g, rew[ids])
                np.testing.assert_array_equal(done_g, done[ids])
                for k, i in enumerate(ids):
                    assert infos_g[k]["frame"] == infos[i]["frame"]
                    if "terminal_observation" in infos[i]:
                        np.testing.assert_array_equal(infos_g[k]["terminal_observation"], infos[i]["terminal_observation"])
                        ends += 1
        assert ends > 0  # episodes ended and reset inside the groups
    finally:
        full.close()
        grouped.close()


def test_groups_are_waited_for_in_order_and_block_other_calls(fns) -> None:
    venv = WorkerVecEnv(fns, workers=2, groups=2)
    try:
        venv.reset()
        zeros = np.zeros((2, 48), dtype=np.float32)
        venv.step_group_async(0, zeros)
        with pytest.raises(RuntimeError, match="already in flight"):
            venv.step_group_async(0, zeros)
        venv.step_group_async(1, zeros)
        with pytest.raises(RuntimeError, match=r"oldest first: \[0, 1\]"):
            venv.step_group_wait(1)
        with pytest.raises(RuntimeError, match="in flight"):
            venv.step_async(np.zeros((N_ENVS, 48), dtype=np.float32))
        with pytest.raises(RuntimeError, match="in flight"):
            venv.get_attr("clip_index")
        with pytest.raises(ValueError, match="has 2 environments, got 3"):
            venv.step_group_wait(0)
            venv.step_group_async(0, np.zeros((3, 48), dtype=np.float32))
    finally:
        venv.close()  # takes the group still in flight
    with pytest.raises(ValueError, match=r"groups must be in \[1, 2\]"):
        WorkerVecEnv(fns, workers=2, groups=3)
    with pytest.raises(ValueError, match="adding up to 4"):
        WorkerVecEnv(fns, workers=2, shares=[1, 2])


def _tracking_ppo(cls: type[PPO], venv, seed: int = 0) -> PPO:
    return cls("MlpPolicy", venv, n_steps=40, batch_size=40, n_epochs=1, seed=seed, device="cpu",
               policy_kwargs={"net_arch": {"pi": [64, 32], "vf": [64, 32]}})  # fmt: skip


def test_rollout_actor_computes_the_policys_forward(fns) -> None:
    venv = DummyVecEnv(fns[:1])
    model = _tracking_ppo(PPO, venv)
    venv.close()
    policy = model.policy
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
    discrete = PPO("MlpPolicy", gym.make("CartPole-v1"), device="cpu")
    assert not RolloutActor.supports(discrete.policy)


def _collect(model: PPO, venv) -> dict[str, np.ndarray]:
    model._setup_learn(total_timesteps=model.n_steps * venv.num_envs, callback=None)
    callback = model._init_callback(None)
    assert model.collect_rollouts(venv, callback, model.rollout_buffer, model.n_steps)
    buf = model.rollout_buffer
    return {"obs": buf.observations.copy(), "rewards": buf.rewards.copy(), "starts": buf.episode_starts.copy(),
            "values": buf.values.copy(), "actions": buf.actions.copy(), "log_probs": buf.log_probs.copy()}  # fmt: skip


def test_pipelined_collection_equals_stable_baselines3(fns) -> None:
    """With the same weights and a (nearly) deterministic policy, PipelinedPPO over two groups
    collects the rollout that SB3's collect_rollouts collects over a DummyVecEnv: observations,
    actions, rewards, episode starts and values (the normalisation is tested on its own below)."""
    runs = {}
    for name, cls, make in (("sb3", PPO, lambda: DummyVecEnv(fns)), ("pipelined", PipelinedPPO, lambda: WorkerVecEnv(fns, 2, groups=2))):
        venv = VecNormalize(make(), norm_obs=False, norm_reward=False)
        venv.seed(5)
        model = _tracking_ppo(cls, venv)
        with torch.no_grad():
            model.policy.log_std.fill_(-12.0)  # actions = the mean to 1e-5
        runs[name] = _collect(model, venv)
        buf = model.rollout_buffer  # the stored log-probabilities are those of the actions taken
        with torch.no_grad():
            _, lp, _ = model.policy.evaluate_actions(torch.as_tensor(buf.observations.reshape(-1, buf.obs_shape[0])),
                                                     torch.as_tensor(buf.actions.reshape(-1, buf.action_dim)))  # fmt: skip
        np.testing.assert_allclose(lp.numpy(), buf.log_probs.reshape(-1), rtol=1e-4, atol=1e-2)
        venv.close()
    a, b = runs["sb3"], runs["pipelined"]
    assert a["starts"][1:].any()  # an episode ended and restarted within the rollout
    np.testing.assert_array_equal(a["starts"], b["starts"])
    for key in ("obs", "actions", "rewards", "values"):
        np.testing.assert_allclose(a[key], b[key], rtol=1e-3, atol=1e-3, err_msg=key)  # the 1e-5 noise, through 40 steps of physics


def test_group_by_group_normalisation_adds_up_to_vecnormalize(fns) -> None:
    """normalize_part over the groups in turn leaves VecNormalize's statistics (observations,
    returns) as one full step would, and normalises the last group as a full step does."""
    from imitation.pipelined_ppo import normalize_part

    rng = np.random.default_rng(2)
    full, parts = (VecNormalize(DummyVecEnv(fns), gamma=0.9) for _ in range(2))
    groups = [np.array([0, 2]), np.array([1, 3])]
    for norm in (full, parts):
        norm.seed(0)
        norm.reset()
        norm.old_reward = np.zeros(N_ENVS, dtype=np.float32)
    for _ in range(5):
        obs = rng.standard_normal((N_ENVS, *full.observation_space.shape)).astype(np.float32)
        rewards = rng.random(N_ENVS).astype(np.float32)
        dones = rng.random(N_ENVS) < 0.3
        infos = [{"terminal_observation": o} if d else {} for o, d in zip(obs, dones)]
        full.venv.step_wait = lambda: (obs, rewards, dones, [dict(i) for i in infos])  # noqa: B023
        want_obs, want_rewards, _, want_infos = full.step_wait()
        for ids in groups:
            got_obs, got_rewards = normalize_part(parts, ids, obs[ids], rewards[ids], dones[ids], [dict(infos[i]) for i in ids])
        np.testing.assert_allclose(got_obs, want_obs[groups[-1]], rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(got_rewards, want_rewards[groups[-1]], rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(parts.obs_rms.mean, full.obs_rms.mean, rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(parts.obs_rms.var, full.obs_rms.var, rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(parts.ret_rms.var, full.ret_rms.var, rtol=1e-6)
        np.testing.assert_allclose(parts.returns, full.returns, rtol=1e-6)
    full.close()
    parts.close()


class _StopAt(BaseCallback):
    def __init__(self, at: int) -> None:
        super().__init__()
        self.at = at

    def _on_step(self) -> bool:
        return self.n_calls < self.at


def test_a_stopped_pipelined_rollout_leaves_the_envs_usable(fns) -> None:
    venv = VecNormalize(WorkerVecEnv(fns, 2, groups=2))
    model = _tracking_ppo(PipelinedPPO, venv)
    try:
        model.learn(total_timesteps=10_000, callback=_StopAt(3))
        assert model.num_timesteps == 3 * N_ENVS
        assert venv.venv.get_attr("clip_index") == [0] * N_ENVS  # no reply left in the pipes
        model.learn(total_timesteps=model.n_steps * N_ENVS, reset_num_timesteps=False)
        assert model.num_timesteps == 3 * N_ENVS + model.n_steps * N_ENVS
    finally:
        venv.close()
