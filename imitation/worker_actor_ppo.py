"""`WorkerActorPPO`: PPO whose rollouts are collected in the environment workers.

The policy acts in the workers (imitation.worker_rollouts: one message per worker and rollout,
instead of a round trip per control step); the learner then fills stable-baselines3's rollout
buffer step by step from what came back, updates VecNormalize's statistics with the same raw
observations and rewards in the same order as VecNormalize.step_wait would have, runs the
callbacks once per step with that step's infos, dones and rewards, and bootstraps the last step
with the value function as PPO does. Environments in this process (one env, no
WorkerVecEnv) are collected by PipelinedPPO's collection; anything else it does not cover (a policy
that imitation.rollout_actor.RolloutActor does not support, VecNormalize normalising rewards) falls
back to it too, with a warning (once per model) that names the reason, so that a run asked to act
in the workers does not silently collect otherwise.
"""

from __future__ import annotations

import warnings

import numpy as np
import torch
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from imitation.pipelined_ppo import PipelinedPPO, split_normalizer
from imitation.rollout_actor import RolloutActor
from imitation.vec_env import WorkerVecEnv
from imitation.worker_rollouts import LocalRollout, RolloutRequest

_FIELDS = ("obs", "next_raw_obs", "actions", "env_rewards", "rewards", "dones", "values", "log_probs")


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


class WorkerActorPPO(PipelinedPPO):
    """PPO with the policy acting in the environment workers during collection (module docstring)."""

    _fallback_warned: bool = False
    """Whether this model has warned that the learner acts instead of the workers (once per model)."""

    def _worker_actor(self, env: VecEnv) -> tuple[WorkerVecEnv, VecNormalize | None] | str | None:
        """(the worker env, its VecNormalize or None); None when the environments run in this process
        (one env: there are no workers); else why the policy cannot act in the workers."""
        if not isinstance(split_normalizer(env)[0], WorkerVecEnv):
            return None
        pipeline = self._pipeline(env)
        if pipeline is None:
            return "the policy or the spaces are not what the pipelined collection covers (gSDE, a non-Box action space, squashed output, Dict observations)"
        if not RolloutActor.supports(self.policy):
            return f"imitation.rollout_actor.RolloutActor does not support the policy {type(self.policy).__name__}"
        norm = pipeline[1]
        if norm is not None and norm.norm_reward:
            return "VecNormalize normalises rewards (normalize_rewards)"
        return pipeline

    def _warn_fallback_once(self, reason: str) -> None:
        if not self._fallback_warned:
            self._fallback_warned = True
            warnings.warn(f"act_in_workers: the learner acts instead of the workers, because {reason}", RuntimeWarning, stacklevel=3)

    def _requests(self, inner: WorkerVecEnv, norm: VecNormalize | None, n_steps: int) -> list[RolloutRequest]:
        state = RolloutActor(self.policy).state()
        seeds = torch.randint(0, 2**62, (len(inner.worker_slices),)).tolist()  # PPO's seeded torch generator
        stats = {}
        if norm is not None and norm.norm_obs:
            stats = {"obs_mean": norm.obs_rms.mean.copy(), "obs_var": norm.obs_rms.var.copy(), "epsilon": norm.epsilon,
                     "clip_obs": norm.clip_obs}  # fmt: skip
        low, high = self.action_space.low, self.action_space.high
        return [RolloutRequest(state, n_steps, int(seed), self.gamma, low, high, **stats) for seed in seeds]

    def collect_rollouts(self, env: VecEnv, callback: BaseCallback, rollout_buffer: RolloutBuffer, n_rollout_steps: int) -> bool:
        found = self._worker_actor(env)
        if found is None or isinstance(found, str):
            if found is not None:
                self._warn_fallback_once(found)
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
                               torch.as_tensor(r["values"][t]), torch.as_tensor(r["log_probs"][t]))  # fmt: skip
            episode_starts = dones
        with torch.no_grad():
            values = self.policy.predict_values(obs_as_tensor(new_obs, self.device))
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=self._last_episode_starts)
        callback.update_locals({"new_obs": new_obs, "dones": self._last_episode_starts})
        callback.on_rollout_end()
        return True
