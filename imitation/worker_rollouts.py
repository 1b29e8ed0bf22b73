"""Rollouts collected inside the environment workers, with the policy acting there.

With the policy in the learner (stable-baselines3's collection), every
control step is a round trip: the learner runs the policy on all observations, sends the actions,
and waits while the workers step; the workers then wait for the next actions. On this 2-core
machine the three processes take turns, and the learner's share of every step (the forward pass,
the pipes, VecNormalize, the rollout buffer) is time in which no physics runs. Here the learner
sends each worker the policy (imitation.rollout_actor.RolloutActor.state(), about 2 MB) and the
observation statistics once per rollout; the worker runs the whole rollout of its environments
alone (normalise, act, step, bootstrap timeouts) and sends it back in one message, as the actors
of IMPALA and Sample Factory do. The learner is idle while they run, and the workers never wait.

What differs from the learner's collection: the observations are normalised with the statistics
as they were at the start of the rollout (VecNormalize's are updated after every step; here they
are updated with the same observations, in the same order, when the rollout is in, so they end
equal), and the actions' random numbers come from each worker's generator, seeded per rollout by
the learner. The actions, values and log-probabilities are those of the current policy on the
observation the buffer stores, so PPO's ratio is exact.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import torch
from stable_baselines3.common.vec_env import VecEnv

from imitation.rollout_actor import RolloutActor


@dataclasses.dataclass(frozen=True)
class RolloutRequest:
    """What a worker needs to collect one rollout of its environments."""

    actor: dict
    """RolloutActor.state() of the current policy."""
    n_steps: int
    """Control steps per environment."""
    seed: int
    """Seed of the worker's random numbers for this rollout's actions."""
    gamma: float
    """Discount, for bootstrapping time-limit truncations with the value of the terminal observation."""
    action_low: np.ndarray
    action_high: np.ndarray
    """The action space's bounds (the environments get the actions clipped to them; the buffer the sampled ones)."""
    obs_mean: np.ndarray | None = None
    """VecNormalize's running mean (None: the observations are not normalised)."""
    obs_var: np.ndarray | None = None
    """VecNormalize's running variance."""
    epsilon: float = 1e-8
    clip_obs: float = 10.0


@dataclasses.dataclass
class LocalRollout:
    """One worker's rollout, arrays (n_steps, n_envs, ...) in its environments' order."""

    obs: np.ndarray
    """The policy's input at each step (normalised)."""
    next_raw_obs: np.ndarray
    """Each step's resulting raw observations (after auto-reset), for VecNormalize's statistics."""
    actions: np.ndarray
    env_rewards: np.ndarray
    """The environments' rewards."""
    rewards: np.ndarray
    """The environments' rewards, plus gamma * the value of the terminal observation where an episode was truncated."""
    dones: np.ndarray
    values: np.ndarray
    log_probs: np.ndarray
    infos: list[list[dict]]
    """Per step, per environment (terminal observations normalised, as VecNormalize gives them)."""


def normalize_obs(obs: np.ndarray, request: RolloutRequest) -> np.ndarray:
    """VecNormalize.normalize_obs with the request's statistics."""
    if request.obs_mean is None or request.obs_var is None:
        return np.asarray(obs, dtype=np.float32)
    z = (obs - request.obs_mean) / np.sqrt(request.obs_var + request.epsilon)
    return np.clip(z, -request.clip_obs, request.clip_obs).astype(np.float32)


def collect_local_rollout(envs: VecEnv, current_raw_obs: np.ndarray, request: RolloutRequest) -> LocalRollout:
    """Run `request.n_steps` steps of `envs` (a worker's local VecEnv, whose latest raw observations
    are `current_raw_obs`) with the request's policy acting."""
    torch.set_num_threads(1)
    generator_state = torch.random.get_rng_state()
    torch.manual_seed(request.seed)
    try:
        actor = RolloutActor.from_state(request.actor)
        T, n = request.n_steps, envs.num_envs
        raw = np.array(current_raw_obs, dtype=np.float32)
        obs = np.empty((T, *raw.shape), dtype=np.float32)
        next_raw = np.empty_like(obs)
        actions = np.empty((T, n, *request.action_low.shape), dtype=np.float32)
        env_rewards = np.empty((T, n), dtype=np.float32)
        values = np.empty((T, n), dtype=np.float32)
        log_probs = np.empty((T, n), dtype=np.float32)
        dones = np.empty((T, n), dtype=bool)
        infos: list[list[dict]] = []
        rewards = np.empty((T, n), dtype=np.float32)
        for t in range(T):
            obs[t] = normalize_obs(raw, request)
            a, v, lp = actor(obs[t])
            actions[t], values[t], log_probs[t] = a, v.numpy()[:, 0], lp.numpy()
            envs.step_async(np.clip(a, request.action_low, request.action_high))
            raw_t, rew_t, done_t, info_t = envs.step_wait()
            env_rewards[t], dones[t] = rew_t, done_t
            rewards[t] = rew_t
            for k in np.flatnonzero(done_t):
                terminal = info_t[k].get("terminal_observation")
                if terminal is None:
                    continue
                info_t[k]["terminal_observation"] = terminal = normalize_obs(terminal, request)
                if info_t[k].get("TimeLimit.truncated", False):
                    rewards[t, k] += request.gamma * float(actor.values(terminal[None])[0, 0])
            next_raw[t] = raw_t
            raw = next_raw[t]
            infos.append([dict(i) for i in info_t])
    finally:
        torch.random.set_rng_state(generator_state)
    return LocalRollout(obs, next_raw, actions, env_rewards, rewards, dones, values, log_probs, infos)
