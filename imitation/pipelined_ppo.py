"""`PipelinedPPO`: stable-baselines3 PPO whose rollout collection is double-buffered.

SB3's collection takes turns: the learner runs the policy on every environment's observation,
sends the actions, and waits while the environment processes step; they then wait while it runs
the policy. On a machine with as many cores as environment processes, that leaves the cores idle
for the learner's share of every step (on this 2-core machine about 40 % of the collection).
With the environments in two groups (imitation.vec_env.WorkerVecEnv(groups=2)), the learner runs
the policy on group B's new observations while the workers step group A, and the other way round
(Sample Factory's double-buffered sampling). The algorithm is PPO's: every action comes from the
current policy applied to its environment's latest observation, the rollout buffer, the timeout
bootstrapping and the callbacks see the same full-width arrays as SB3's `collect_rollouts`
(tested equal to it), and VecNormalize's statistics are updated group by group: after a step
they equal one update with the whole batch, but the first group is normalised before the second
group's batch is in (statistics half a step older for half the environments, which after the
first few steps is a difference in the fifth digit). The order in which the policy's random
numbers are drawn differs too. Each action still comes from the current policy. The rollout
actor is imitation.rollout_actor.RolloutActor (the same forward pass, less overhead).

With one group (the default) the same loop is synchronous, as SB3's, with the rollout actor.
Anything else (one environment, another VecEnv, gSDE, non-Box actions) falls back to SB3's
`collect_rollouts`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import obs_as_tensor, update_learning_rate
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from imitation.rollout_actor import RolloutActor
from imitation.vec_env import WorkerVecEnv


def normalize_part(norm: VecNormalize, ids: np.ndarray, obs: np.ndarray, rewards: np.ndarray, dones: np.ndarray,
                   infos: list[dict]) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """VecNormalize.step_wait for the environments `ids` alone: statistics updated with their
    batch, their observations, rewards and terminal observations normalised. Returns (obs, rewards)."""
    norm.old_obs[ids] = obs
    norm.old_reward[ids] = rewards
    if norm.training and norm.norm_obs:
        norm.obs_rms.update(obs)
    obs = norm.normalize_obs(obs)
    if norm.training:
        norm.returns[ids] = norm.returns[ids] * norm.gamma + rewards
        norm.ret_rms.update(norm.returns[ids])
    rewards = norm.normalize_reward(rewards)
    for k, done in enumerate(dones):
        if done and "terminal_observation" in infos[k]:
            infos[k]["terminal_observation"] = norm.normalize_obs(infos[k]["terminal_observation"])
    norm.returns[ids[dones]] = 0
    return obs, rewards


def receive(inner: WorkerVecEnv, norm: VecNormalize | None, group: int, ids: np.ndarray) -> tuple:
    """Group `group`'s step results (its environments `ids`), normalised when there is a VecNormalize."""
    obs, rewards, dones, infos = inner.step_group_wait(group)
    if norm is not None:
        obs, rewards = normalize_part(norm, ids, obs, rewards, dones, infos)
    return obs, rewards, dones, infos


def split_normalizer(env: VecEnv) -> tuple[VecEnv, VecNormalize | None]:
    """(the env under a VecNormalize, the VecNormalize) or (env, None) when it has none."""
    return (env.venv, env) if isinstance(env, VecNormalize) else (env, None)


KL_LR_FACTOR_RANGE = (1e-3, 1.0)
"""Bounds of the KL-adaptive factor on the scheduled learning rate (PPOConfig.desired_kl)."""


def adapt_lr_factor(factor: float, kl: float, desired_kl: float) -> float:
    """The next KL-adaptive learning-rate factor after an update that moved the policy by `kl`:
    / 1.5 above 2 x desired_kl, x 1.5 below half of it, else unchanged; within KL_LR_FACTOR_RANGE."""
    if kl > 2.0 * desired_kl:
        factor /= 1.5
    elif kl < 0.5 * desired_kl:
        factor *= 1.5
    return float(min(max(factor, KL_LR_FACTOR_RANGE[0]), KL_LR_FACTOR_RANGE[1]))


class PipelinedPPO(PPO):
    """PPO whose collection over a (VecNormalize of a) WorkerVecEnv uses the rollout actor and, with
    >= 2 groups, is double-buffered; with `desired_kl` set, its learning rate is KL-adaptive."""

    desired_kl: float | None = None
    """PPOConfig.desired_kl (None: the learning-rate schedule alone)."""
    kl_lr_factor: float = 1.0
    """The KL-adaptive factor on the scheduled learning rate (saved with the model, so a resumed run keeps it)."""

    def _update_learning_rate(self, optimizers) -> None:
        """stable-baselines3's: the schedule's rate now, here times kl_lr_factor."""
        lr = self.lr_schedule(self._current_progress_remaining) * self.kl_lr_factor
        self.logger.record("train/learning_rate", lr)
        self.logger.record("train/kl_lr_factor", self.kl_lr_factor)
        for optimizer in optimizers if isinstance(optimizers, list) else [optimizers]:
            update_learning_rate(optimizer, lr)

    def rollout_kl(self) -> float:
        """The mean approximate KL divergence (E[(r - 1) - log r], r the probability ratio) of the
        current policy from the one that collected the rollout buffer, over all of its samples."""
        buffer = self.rollout_buffer
        obs = torch.as_tensor(buffer.observations.reshape(-1, *self.observation_space.shape), device=self.device)
        actions = torch.as_tensor(buffer.actions.reshape(-1, *self.action_space.shape), device=self.device)
        old = torch.as_tensor(buffer.log_probs.reshape(-1), device=self.device)
        with torch.no_grad():
            _, log_prob, _ = self.policy.evaluate_actions(obs, actions)
            log_ratio = log_prob - old
            return float(torch.mean(torch.exp(log_ratio) - 1.0 - log_ratio))

    def train(self) -> None:
        super().train()
        if self.desired_kl is not None:
            kl = self.rollout_kl()
            self.logger.record("train/update_kl", kl)
            self.kl_lr_factor = adapt_lr_factor(self.kl_lr_factor, kl, self.desired_kl)

    def _pipeline(self, env: VecEnv) -> tuple[WorkerVecEnv, VecNormalize | None] | None:
        """(the worker env, its VecNormalize or None) when this class's collection applies."""
        inner, norm = split_normalizer(env)
        if not isinstance(inner, WorkerVecEnv):
            return None
        if self.use_sde or not isinstance(self.action_space, spaces.Box) or self.policy.squash_output:
            return None
        if norm is not None and isinstance(norm.observation_space, spaces.Dict):
            return None
        return inner, norm

    def _actor(self) -> Callable[[np.ndarray], tuple[np.ndarray, torch.Tensor, torch.Tensor]]:
        """The policy's stochastic forward pass on observations: RolloutActor where it applies."""
        if RolloutActor.supports(self.policy):
            return RolloutActor(self.policy)

        def act(obs: np.ndarray) -> tuple[np.ndarray, torch.Tensor, torch.Tensor]:
            with torch.no_grad():
                actions, values, log_probs = self.policy(obs_as_tensor(obs, self.device))
            return actions.cpu().numpy(), values, log_probs

        return act

    def collect_rollouts(self, env: VecEnv, callback: BaseCallback, rollout_buffer: RolloutBuffer, n_rollout_steps: int) -> bool:
        pipeline = self._pipeline(env)
        if pipeline is None:
            return super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps)
        inner, norm = pipeline
        assert self._last_obs is not None, "No previous observation was provided"
        if norm is not None and np.shape(norm.old_reward) != (env.num_envs,):  # VecNormalize starts it empty
            norm.old_reward = np.zeros(env.num_envs, dtype=np.float32)
        self.policy.set_training_mode(False)
        rollout_buffer.reset()
        callback.on_rollout_start()
        low, high = self.action_space.low, self.action_space.high
        groups = inner.group_ids
        n_envs = env.num_envs

        actor = self._actor()

        def send(g: int, obs: np.ndarray) -> tuple[np.ndarray, torch.Tensor, torch.Tensor]:
            acted = actor(obs)
            inner.step_group_async(g, np.clip(acted[0], low, high))
            return acted

        pending = [send(g, self._last_obs[ids]) for g, ids in enumerate(groups)]
        new_obs = dones = None
        for n_steps in range(n_rollout_steps):
            last = n_steps + 1 == n_rollout_steps
            actions = np.empty((n_envs, *self.action_space.shape), dtype=np.float32)
            values = torch.empty((n_envs, 1))
            log_probs = torch.empty(n_envs)
            new_obs = np.empty_like(self._last_obs)
            rewards = np.empty(n_envs, dtype=np.float32)
            dones = np.empty(n_envs, dtype=bool)
            infos: list[dict] = [{} for _ in range(n_envs)]
            for g, ids in enumerate(groups):
                actions[ids], values[ids], log_probs[ids] = pending[g]
                obs_g, rew_g, done_g, info_g = receive(inner, norm, g, ids)
                new_obs[ids], rewards[ids], dones[ids] = obs_g, rew_g, done_g
                for k, i in enumerate(ids):
                    infos[i] = info_g[k]
                if not last:  # the workers step group g again while the policy acts on the next group
                    pending[g] = send(g, obs_g)
            self.num_timesteps += n_envs
            callback.update_locals(locals())
            if not callback.on_step():
                self._drain(inner, norm, groups, new_obs, dones, last)
                return False
            self._update_info_buffer(infos, dones)
            for idx, done in enumerate(dones):  # timeouts bootstrapped with the value function (SB3 #633)
                if done and infos[idx].get("terminal_observation") is not None and infos[idx].get("TimeLimit.truncated", False):
                    terminal_obs = self.policy.obs_to_tensor(infos[idx]["terminal_observation"])[0]
                    with torch.no_grad():
                        terminal_value = self.policy.predict_values(terminal_obs)[0]
                    rewards[idx] += self.gamma * terminal_value
            rollout_buffer.add(self._last_obs, actions, rewards, self._last_episode_starts, values, log_probs)
            self._last_obs = new_obs
            self._last_episode_starts = dones
        with torch.no_grad():
            values = self.policy.predict_values(obs_as_tensor(new_obs, self.device))
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

    def _drain(self, inner: WorkerVecEnv, norm: VecNormalize | None, groups: list[np.ndarray], new_obs: np.ndarray,
               dones: np.ndarray, last: bool) -> None:  # fmt: skip
        """A callback stopped the training mid-rollout: take the steps still in flight (their
        transitions are dropped) so that the environments and self._last_obs agree again."""
        self._last_obs, self._last_episode_starts = new_obs, dones
        if last:
            return
        obs, starts = new_obs.copy(), dones.copy()
        for g, ids in enumerate(groups):
            obs_g, _, done_g, _ = receive(inner, norm, g, ids)
            obs[ids], starts[ids] = obs_g, done_g
        self._last_obs, self._last_episode_starts = obs, starts
