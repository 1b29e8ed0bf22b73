"""`TrackingPPO`: stable-baselines3 PPO with its rollouts collected in the environment workers.

The one collection path. With the environments in worker processes (imitation.vec_env.WorkerVecEnv),
the policy acts in the workers (imitation.worker_rollouts: one message per worker and rollout,
instead of a round trip per control step); the learner then fills stable-baselines3's rollout
buffer step by step from what came back, updates VecNormalize's statistics with the same raw
observations and rewards in the same order as VecNormalize.step_wait would have, runs the
callbacks once per step with that step's infos, dones and rewards, and bootstraps the last step
with the value function as PPO does. The in-process fallback: with the environments in this
process (one env in a DummyVecEnv: there are no workers), stable-baselines3's own collect_rollouts.
What the workers cannot do (gSDE, non-Box actions, squashed output, Dict observations, rewards
normalised by VecNormalize) is an error that names it, not a silent change of path.

With `desired_kl` set, the learning rate is KL-adaptive (PPOConfig.desired_kl).
"""

from __future__ import annotations

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import obs_as_tensor, update_learning_rate
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from imitation.errors import ImitationError
from imitation.rollout_actor import RolloutActor
from imitation.vec_env import WorkerVecEnv
from imitation.worker_rollouts import LocalRollout, RolloutRequest

_FIELDS = ("obs", "next_raw_obs", "actions", "env_rewards", "rewards", "dones", "values", "log_probs")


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


def update_normalizer(norm: VecNormalize, next_raw_obs: np.ndarray, env_rewards: np.ndarray, dones: np.ndarray) -> None:
    """VecNormalize.step_wait's bookkeeping for a rollout's steps (n_steps, n_envs, ...), in order:
    the observation and return statistics, the last raw observation and reward, the running returns."""
    for t in range(len(next_raw_obs)):
        if norm.training and norm.norm_obs:
            norm.obs_rms.update(next_raw_obs[t])
        if norm.training:
            norm.returns = norm.returns * norm.gamma + env_rewards[t]
            norm.ret_rms.update(norm.returns)
        norm.returns[dones[t]] = 0
    norm.old_obs = next_raw_obs[-1]
    norm.old_reward = env_rewards[-1]


def join(parts: list[LocalRollout]) -> tuple[dict[str, np.ndarray], list[list[dict]]]:
    """The workers' rollouts as (n_steps, n_envs, ...) arrays in global env order, and per-step infos."""
    arrays = {name: np.concatenate([getattr(p, name) for p in parts], axis=1) for name in _FIELDS}
    infos = [[info for p in parts for info in p.infos[t]] for t in range(len(parts[0].infos))]
    return arrays, infos


class TrackingPPO(PPO):
    """PPO whose rollouts are collected in the environment workers (module docstring); with
    `desired_kl` set, its learning rate is KL-adaptive."""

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

    def worker_collection(self, env: VecEnv) -> tuple[WorkerVecEnv, VecNormalize | None] | None:
        """(the worker env, its VecNormalize or None); None when the environments run in this process.
        An error naming what the workers cannot do."""
        inner, norm = split_normalizer(env)
        if not isinstance(inner, WorkerVecEnv):
            return None
        why = []
        if self.use_sde or not isinstance(self.action_space, spaces.Box) or self.policy.squash_output:
            why.append("gSDE, a non-Box action space or squashed output")
        if not RolloutActor.supports(self.policy):
            why.append(f"the policy {type(self.policy).__name__} (imitation.rollout_actor.RolloutActor supports MLP Gaussian policies)")
        if norm is not None and (isinstance(norm.observation_space, spaces.Dict) or norm.norm_reward):
            why.append("Dict observations or VecNormalize normalising rewards (ppo.normalize_rewards)")
        if why:
            raise ImitationError(f"the policy cannot act in the environment workers: {'; '.join(why)}; run with --envs 1 "
                                 "(in-process collection) or change the setting")
        return inner, norm

    def _requests(self, inner: WorkerVecEnv, norm: VecNormalize | None, n_steps: int) -> list[RolloutRequest]:
        state = RolloutActor(self.policy).state()
        seeds = torch.randint(0, 2**62, (len(inner.worker_slices),)).tolist()  # PPO's seeded torch generator
        stats = {}
        if norm is not None and norm.norm_obs:
            stats = {"obs_mean": norm.obs_rms.mean.copy(), "obs_var": norm.obs_rms.var.copy(), "epsilon": norm.epsilon,
                     "clip_obs": norm.clip_obs}
        low, high = self.action_space.low, self.action_space.high
        return [RolloutRequest(state, n_steps, int(seed), self.gamma, low, high, **stats) for seed in seeds]

    def collect_rollouts(self, env: VecEnv, callback: BaseCallback, rollout_buffer: RolloutBuffer, n_rollout_steps: int) -> bool:
        found = self.worker_collection(env)
        if found is None:
            return super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps)
        inner, norm = found
        assert self._last_obs is not None, "No previous observation was provided"
        self.policy.set_training_mode(False)
        rollout_buffer.reset()
        callback.on_rollout_start()
        r, infos = join(inner.collect_rollouts(self._requests(inner, norm, n_rollout_steps)))
        if norm is not None:
            update_normalizer(norm, r["next_raw_obs"], r["env_rewards"], r["dones"])
            new_obs = norm.normalize_obs(r["next_raw_obs"][-1])
        else:
            new_obs = r["next_raw_obs"][-1]
        episode_starts = self._last_episode_starts
        self._last_obs, self._last_episode_starts = new_obs, r["dones"][-1]
        for t in range(n_rollout_steps):
            self.num_timesteps += env.num_envs
            dones, step_infos = r["dones"][t], infos[t]
            callback.update_locals({"infos": step_infos, "dones": dones, "rewards": r["rewards"][t], "actions": r["actions"][t]})
            if not callback.on_step():
                return False
            self._update_info_buffer(step_infos, dones)
            rollout_buffer.add(r["obs"][t], r["actions"][t], r["rewards"][t], episode_starts,
                               torch.as_tensor(r["values"][t]), torch.as_tensor(r["log_probs"][t]))
            episode_starts = dones
        with torch.no_grad():
            values = self.policy.predict_values(obs_as_tensor(new_obs, self.device))
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=self._last_episode_starts)
        callback.update_locals({"new_obs": new_obs, "dones": self._last_episode_starts})
        callback.on_rollout_end()
        return True
