"""`WorkerVecEnv`: many environments in few processes (a stable-baselines3 VecEnv).

SB3's SubprocVecEnv runs one environment per process: with more environments than cores, every
step costs a pipe round trip and a context switch per environment, and on this 2-core machine the
processes fight the learner for the CPU. Here each of `workers` processes holds a DummyVecEnv of
its share of the environments and steps them in turn, so a vector step is one message per worker
(all its actions in, stacked observations, rewards, dones and infos out). The environments see
exactly what a DummyVecEnv would give them (auto-reset, "terminal_observation",
"TimeLimit.truncated", seeds and options once per reset), so training is the same as with
SubprocVecEnv, only faster when there are more environments than workers.

Groups (double-buffered sampling, as Sample Factory and EnvPool's async mode do it): with
`groups=2` each worker's share is split in two halves, and `step_group_async(g, actions)` /
`step_group_wait(g)` step one group alone. A learner that computes group B's actions while the
workers step group A (imitation.pipelined_ppo.PipelinedPPO) keeps both the CPUs and itself busy
instead of taking turns. Groups are stepped first in, first out; `step` still steps every
environment at once (and refuses while a group is in flight).
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.env_util import is_wrapped
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv
from stable_baselines3.common.vec_env.base_vec_env import CloudpickleWrapper, VecEnvIndices, VecEnvStepReturn
from stable_baselines3.common.vec_env.util import dict_to_obs

from imitation.worker_rollouts import LocalRollout, RolloutRequest, collect_local_rollout


class SendingDummyVecEnv(DummyVecEnv):
    """DummyVecEnv whose step results are pickled and sent at once: the deep copies of the
    observation buffer and the info dicts that DummyVecEnv makes (so that a caller holding them
    is not surprised by the next step) are not needed, and cost as much as a quarter of the env's
    own Python time. Otherwise DummyVecEnv.step_wait as in stable-baselines3 2.x."""

    def _step_one(self, i: int, action: np.ndarray) -> None:
        obs, self.buf_rews[i], terminated, truncated, self.buf_infos[i] = self.envs[i].step(action)
        self.buf_dones[i] = terminated or truncated
        self.buf_infos[i]["TimeLimit.truncated"] = truncated and not terminated
        if self.buf_dones[i]:
            self.buf_infos[i]["terminal_observation"] = obs
            obs, self.reset_infos[i] = self.envs[i].reset()
        self._save_obs(i, obs)

    def step_wait(self) -> VecEnvStepReturn:
        for i in range(self.num_envs):
            self._step_one(i, self.actions[i])
        return dict_to_obs(self.observation_space, self.buf_obs), self.buf_rews, self.buf_dones, self.buf_infos

    def step_some(self, ids: list[int], actions: np.ndarray) -> VecEnvStepReturn:
        """Step only the environments `ids` (local indices, in order) with `actions`; their results."""
        for i, action in zip(ids, actions):
            self._step_one(i, action)
        obs = dict_to_obs(self.observation_space, self.buf_obs)
        return obs[ids], self.buf_rews[ids], self.buf_dones[ids], [self.buf_infos[i] for i in ids]


def _worker(remote, parent_remote, fns_wrapper: CloudpickleWrapper, cpu: int | None, local_vec_env: type[SendingDummyVecEnv]) -> None:
    parent_remote.close()
    if cpu is not None and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {cpu})
    envs = local_vec_env(fns_wrapper.var)
    while True:
        try:
            cmd, data = remote.recv()
        except (EOFError, ConnectionResetError, KeyboardInterrupt):  # the learner is gone
            break
        if cmd == "step":
            remote.send(envs.step(data))
        elif cmd == "step_some":
            remote.send(envs.step_some(data[0], data[1]))
        elif cmd == "rollout":
            remote.send(collect_local_rollout(envs, envs.buf_obs[None], data))
        elif cmd == "reset":
            envs._seeds, envs._options = list(data[0]), list(data[1])
            obs = envs.reset()
            remote.send((obs, envs.reset_infos))
        elif cmd == "get_spaces":
            remote.send((envs.observation_space, envs.action_space))
        elif cmd == "get_attr":
            remote.send(envs.get_attr(data[0], data[1]))
        elif cmd == "set_attr":
            remote.send(envs.set_attr(data[0], data[1], data[2]))
        elif cmd == "env_method":
            remote.send(envs.env_method(data[0], *data[1], indices=data[3], **data[2]))
        elif cmd == "is_wrapped":
            remote.send([is_wrapped(e, data[0]) for i, e in enumerate(envs.envs) if data[1] is None or i in data[1]])
        elif cmd == "close":
            envs.close()
            remote.close()
            break
        else:
            raise NotImplementedError(f"WorkerVecEnv worker: unknown command {cmd!r}")


def _gather(results: list[VecEnvStepReturn]) -> VecEnvStepReturn:
    """The workers' step results (in worker order) as one vector step."""
    obs = np.concatenate([r[0] for r in results])
    rewards = np.concatenate([r[1] for r in results])
    dones = np.concatenate([r[2] for r in results])
    return obs, rewards, dones, [info for r in results for info in r[3]]


class WorkerVecEnv(VecEnv):
    """`len(env_fns)` environments spread over `workers` processes (module docstring); each
    worker holds its share in a `local_vec_env` (SendingDummyVecEnv, or a subclass that steps
    them otherwise, e.g. imitation.tracking_vec_env.TrackingVecEnv as one batch)."""

    def __init__(self, env_fns: list[Callable[[], gym.Env]], workers: int, start_method: str | None = None, pin: bool = False,
                 groups: int = 1, shares: Sequence[int] | None = None,
                 local_vec_env: type[SendingDummyVecEnv] = SendingDummyVecEnv):  # fmt: skip
        if not env_fns:
            raise ValueError("WorkerVecEnv needs at least one environment")
        if workers < 1:
            raise ValueError(f"WorkerVecEnv needs workers >= 1, got {workers}")
        workers = min(workers, len(env_fns))
        if shares is None:
            bounds = np.linspace(0, len(env_fns), workers + 1).round().astype(int)
        else:
            if len(shares) != workers or min(shares) < 1 or sum(shares) != len(env_fns):
                raise ValueError(f"WorkerVecEnv shares must be {workers} counts >= 1 adding up to {len(env_fns)}, got {list(shares)}")
            bounds = np.concatenate([[0], np.cumsum(shares)])
        self._slices = [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]
        smallest = min(part.stop - part.start for part in self._slices)
        if not 1 <= groups <= smallest:
            raise ValueError(f"WorkerVecEnv groups must be in [1, {smallest}] (the environments of the smallest worker), got {groups}")
        #: per group: (worker index, local indices in that worker) and the group's global env indices
        self._group_routes: list[list[tuple[int, list[int]]]] = [[] for _ in range(groups)]
        for w, part in enumerate(self._slices):
            cuts = np.linspace(0, part.stop - part.start, groups + 1).round().astype(int)
            for g in range(groups):
                self._group_routes[g].append((w, list(range(int(cuts[g]), int(cuts[g + 1])))))
        self.group_ids: list[np.ndarray] = [
            np.array([self._slices[w].start + i for w, local in routes for i in local], dtype=int) for routes in self._group_routes
        ]
        self._in_flight: deque[int] = deque()
        if start_method is None:
            start_method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
        ctx = mp.get_context(start_method)
        self.remotes, work_remotes = zip(*[ctx.Pipe() for _ in self._slices])
        self.processes = []
        cpus = sorted(os.sched_getaffinity(0)) if pin and hasattr(os, "sched_getaffinity") else []
        for k, (work_remote, remote, part) in enumerate(zip(work_remotes, self.remotes, self._slices)):
            cpu = cpus[k % len(cpus)] if cpus else None
            proc = ctx.Process(target=_worker, args=(work_remote, remote, CloudpickleWrapper(env_fns[part]), cpu, local_vec_env), daemon=True)
            proc.start()
            self.processes.append(proc)
            work_remote.close()
        self.waiting = False
        self.closed = False
        self.remotes[0].send(("get_spaces", None))
        observation_space, action_space = self.remotes[0].recv()
        super().__init__(len(env_fns), observation_space, action_space)

    # -- stepping --------------------------------------------------------------------------------
    def step_async(self, actions: np.ndarray) -> None:
        if self._in_flight:
            raise RuntimeError(f"WorkerVecEnv.step_async while groups {list(self._in_flight)} are in flight: wait for them first")
        for remote, part in zip(self.remotes, self._slices):
            remote.send(("step", actions[part]))
        self.waiting = True

    def step_group_async(self, group: int, actions: np.ndarray) -> None:
        """Step group `group`'s environments (self.group_ids[group], in that order) with `actions`."""
        if self.waiting or group in self._in_flight:
            raise RuntimeError(f"WorkerVecEnv.step_group_async({group}): that group or a full step is already in flight")
        if len(actions) != len(self.group_ids[group]):
            raise ValueError(f"group {group} has {len(self.group_ids[group])} environments, got {len(actions)} actions")
        k = 0
        for w, local in self._group_routes[group]:  # every worker holds >= 1 env of every group
            self.remotes[w].send(("step_some", (local, actions[k : k + len(local)])))
            k += len(local)
        self._in_flight.append(group)

    def step_group_wait(self, group: int) -> VecEnvStepReturn:
        """The results of group `group`'s step, in self.group_ids[group] order; groups are waited
        for in the order they were stepped."""
        if not self._in_flight or self._in_flight[0] != group:
            raise RuntimeError(f"WorkerVecEnv.step_group_wait({group}): groups in flight, oldest first: {list(self._in_flight)}")
        self._in_flight.popleft()
        return _gather([self.remotes[w].recv() for w, _ in self._group_routes[group]])

    def step_wait(self) -> VecEnvStepReturn:
        results = [remote.recv() for remote in self.remotes]
        self.waiting = False
        return _gather(results)

    def collect_rollouts(self, requests: Sequence[RolloutRequest]) -> list[LocalRollout]:
        """One rollout per worker (imitation.worker_rollouts), the policy acting in the workers:
        `requests[w]` for worker w; the rollouts in worker order (their environments are
        self.worker_slices[w] of the global order)."""
        self._refuse_in_flight("collect_rollouts")
        if len(requests) != len(self.remotes):
            raise ValueError(f"collect_rollouts needs one request per worker ({len(self.remotes)}), got {len(requests)}")
        for remote, request in zip(self.remotes, requests):
            remote.send(("rollout", request))
        return [remote.recv() for remote in self.remotes]

    @property
    def worker_slices(self) -> list[slice]:
        """The global environment indices each worker holds, in worker order."""
        return list(self._slices)

    def _refuse_in_flight(self, what: str) -> None:
        if self._in_flight or self.waiting:
            raise RuntimeError(f"WorkerVecEnv.{what} while a step is in flight (groups {list(self._in_flight)}): wait for it first")

    def reset(self):
        self._refuse_in_flight("reset")
        for remote, part in zip(self.remotes, self._slices):
            remote.send(("reset", (self._seeds[part], self._options[part])))
        results = [remote.recv() for remote in self.remotes]
        self.reset_infos = [info for r in results for info in r[1]]
        self._reset_seeds()
        self._reset_options()
        return np.concatenate([r[0] for r in results])

    def close(self) -> None:
        if self.closed:
            return
        while self._in_flight:
            self.step_group_wait(self._in_flight[0])
        if self.waiting:
            for remote in self.remotes:
                remote.recv()
        for remote in self.remotes:
            remote.send(("close", None))
        for proc in self.processes:
            proc.join()
        for remote in self.remotes:
            remote.close()
        self.closed = True

    # -- attributes and methods, routed to the worker that holds each environment -----------------
    def _route(self, indices: VecEnvIndices) -> list[tuple[Any, list[int]]]:
        """(remote, local indices) per worker holding some of `indices`, in worker order."""
        self._refuse_in_flight("get_attr / set_attr / env_method / env_is_wrapped")
        wanted = self._get_indices(indices)
        out = []
        for remote, part in zip(self.remotes, self._slices):
            local = [i - part.start for i in wanted if part.start <= i < part.stop]
            if local:
                out.append((remote, local))
        return out

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        routes = self._route(indices)
        for remote, local in routes:
            remote.send(("get_attr", (attr_name, local)))
        return [x for remote, _ in routes for x in remote.recv()]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        routes = self._route(indices)
        for remote, local in routes:
            remote.send(("set_attr", (attr_name, value, local)))
        for remote, _ in routes:
            remote.recv()

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        routes = self._route(indices)
        for remote, local in routes:
            remote.send(("env_method", (method_name, method_args, method_kwargs, local)))
        return [x for remote, _ in routes for x in remote.recv()]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        routes = self._route(indices)
        for remote, local in routes:
            remote.send(("is_wrapped", (wrapper_class, local)))
        return [x for remote, _ in routes for x in remote.recv()]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs
