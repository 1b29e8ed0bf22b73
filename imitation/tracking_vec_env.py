"""`TrackingVecEnv`: a DummyVecEnv of tracking environments stepped as one batch.

Stepping N TrackingEnvs one after the other repeats the env's Python N times: the PD targets, the
body-state reads, the DeepMimic reward and the 692-d observation are each a few dozen small numpy
operations, and for one humanoid those cost more in call overhead than in arithmetic. Here the
physics still runs env by env (mj_step in C), and everything else runs once over the batch
(imitation.env.step_tracking_envs), as EnvPool and Isaac Lab batch their envs. Each environment
gets exactly what its own step() would give it: the same observations, rewards, terminations,
infos and per-episode bookkeeping (tested against a DummyVecEnv of Monitor-wrapped envs).

What stable-baselines3's wrappers would add is added here, since wrappers are bypassed by the
batch: DummyVecEnv's auto-reset ("terminal_observation", "TimeLimit.truncated") and Monitor's
info["episode"] ({"r": return, "l": length, "t": seconds since the env was made}). The envs must
therefore be bare TrackingEnvs; a wrapped one is refused by name.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from imitation.env import TrackingEnv, step_tracking_envs
from imitation.errors import ImitationError


class TrackingVecEnv(DummyVecEnv):
    """The environments of `env_fns` (each a bare TrackingEnv, one model and one EnvConfig),
    stepped as one batch (module docstring)."""

    def __init__(self, env_fns: list[Callable[[], gym.Env]]) -> None:
        super().__init__(env_fns)
        bad = [type(e).__name__ for e in self.envs if not isinstance(e, TrackingEnv)]
        if bad:
            raise ImitationError(
                f"TrackingVecEnv steps bare TrackingEnvs (wrappers would be bypassed by the batch), got {bad[:3]}; "
                "make the envs without Monitor or other wrappers (imitation.train.make_env_fn(monitor=False))"
            )
        self.tracking_envs: list[TrackingEnv] = list(self.envs)  # type: ignore[arg-type]
        first = self.tracking_envs[0]
        if any(e.config != first.config for e in self.tracking_envs):
            raise ImitationError("TrackingVecEnv needs one EnvConfig for all of its environments")
        if first.config.failure_stats == "worker":  # one table of running failure rates for the batch
            for env in self.tracking_envs[1:]:
                env.share_failure_statistics(first)
        self._t_start = time.time()
        self._returns = [0.0] * self.num_envs
        self._lengths = [0] * self.num_envs

    def reset(self):
        obs = super().reset()
        self._returns = [0.0] * self.num_envs
        self._lengths = [0] * self.num_envs
        return obs

    def step_wait(self) -> VecEnvStepReturn:
        self._step_batch(list(range(self.num_envs)), self.actions)
        return self.buf_obs[None], self.buf_rews, self.buf_dones, self.buf_infos

    def _step_batch(self, ids: list[int], actions: np.ndarray) -> None:
        obs, rewards, terminated, truncated, infos = step_tracking_envs([self.tracking_envs[i] for i in ids], np.asarray(actions))
        buf_obs = self.buf_obs[None]
        for k, i in enumerate(ids):
            reward = float(rewards[k])
            done = bool(terminated[k] or truncated[k])
            info = infos[k]
            self.buf_rews[i] = reward
            self.buf_dones[i] = done
            info["TimeLimit.truncated"] = bool(truncated[k] and not terminated[k])
            self._returns[i] += reward
            self._lengths[i] += 1
            if done:  # Monitor's record, then DummyVecEnv's auto-reset
                info["episode"] = {"r": round(self._returns[i], 6), "l": self._lengths[i], "t": round(time.time() - self._t_start, 6)}
                self._returns[i], self._lengths[i] = 0.0, 0
                info["terminal_observation"] = obs[k]
                buf_obs[i], self.reset_infos[i] = self.envs[i].reset()
            else:
                buf_obs[i] = obs[k]
            self.buf_infos[i] = info
