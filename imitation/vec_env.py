"""`WorkerVecEnv`: many environments in few processes (a stable-baselines3 VecEnv).

SB3's SubprocVecEnv runs one environment per process: with more environments than cores, every
step costs a pipe round trip and a context switch per environment, and on this 2-core machine the
processes fight the learner for the CPU. Here each of `workers` processes holds a DummyVecEnv of
its share of the environments and steps them in turn, so a vector step is one message per worker
(all its actions in, stacked observations, rewards, dones and infos out). The environments see
exactly what a DummyVecEnv would give them (auto-reset, "terminal_observation",
"TimeLimit.truncated", seeds and options once per reset), so training is the same as with
SubprocVecEnv, only faster when there are more environments than workers.

Each worker holds its share in an imitation.tracking_vec_env.TrackingVecEnv (stepped as one batch),
and with the policy acting in the workers (imitation.ppo.TrackingPPO) a whole rollout is one
message per worker (collect_rollouts).
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.env_util import is_wrapped
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import CloudpickleWrapper, VecEnvIndices, VecEnvStepReturn

from imitation.tracking_vec_env import TrackingVecEnv
from imitation.worker_rollouts import LocalRollout, RolloutRequest, collect_local_rollout


def _worker(remote, parent_remote, fns_wrapper: CloudpickleWrapper, cpu: int | None) -> None:
    parent_remote.close()
    if cpu is not None and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {cpu})
    try:
        envs = TrackingVecEnv(fns_wrapper.var)
    except Exception as exc:  # e.g. wrapped envs: the learner raises it (get_spaces), not a reset pipe
        remote.send(("error", exc))
        remote.close()
        return
    remote.send(("ready", None))
    while True:
        try:
            cmd, data = remote.recv()
        except (EOFError, ConnectionResetError, KeyboardInterrupt):  # the learner is gone
            break
        if cmd == "step":
            remote.send(envs.step(data))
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
    """`len(env_fns)` environments (bare TrackingEnvs) spread over `workers` processes (module
    docstring); `shares`: how many each worker holds (default: as even as can be)."""

    def __init__(self, env_fns: list[Callable[[], gym.Env]], workers: int, start_method: str | None = None, pin: bool = False,
                 shares: Sequence[int] | None = None):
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
        if start_method is None:
            start_method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
        ctx = mp.get_context(start_method)
        self.remotes, work_remotes = zip(*[ctx.Pipe() for _ in self._slices])
        self.processes = []
        cpus = sorted(os.sched_getaffinity(0)) if pin and hasattr(os, "sched_getaffinity") else []
        for k, (work_remote, remote, part) in enumerate(zip(work_remotes, self.remotes, self._slices)):
            cpu = cpus[k % len(cpus)] if cpus else None
            proc = ctx.Process(target=_worker, args=(work_remote, remote, CloudpickleWrapper(env_fns[part]), cpu), daemon=True)
            proc.start()
            self.processes.append(proc)
            work_remote.close()
        self.waiting = False
        self.closed = False
        for remote in self.remotes:
            status, exc = remote.recv()
            if status == "error":
                self._abort()
                raise exc
        self.remotes[0].send(("get_spaces", None))
        observation_space, action_space = self.remotes[0].recv()
        super().__init__(len(env_fns), observation_space, action_space)

    # -- stepping --------------------------------------------------------------------------------
    def step_async(self, actions: np.ndarray) -> None:
        self._refuse_in_flight("step_async")
        for remote, part in zip(self.remotes, self._slices):
            remote.send(("step", actions[part]))
        self.waiting = True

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
        if self.waiting:
            raise RuntimeError(f"WorkerVecEnv.{what} while a step is in flight: wait for it first (step_wait)")

    def reset(self):
        self._refuse_in_flight("reset")
        for remote, part in zip(self.remotes, self._slices):
            remote.send(("reset", (self._seeds[part], self._options[part])))
        results = [remote.recv() for remote in self.remotes]
        self.reset_infos = [info for r in results for info in r[1]]
        self._reset_seeds()
        self._reset_options()
        return np.concatenate([r[0] for r in results])

    def _abort(self) -> None:
        """Stop the workers after one failed to start (its pipe may be closed already)."""
        for remote in self.remotes:
            try:
                remote.send(("close", None))
            except OSError:
                pass
        for proc in self.processes:
            proc.join(timeout=10)
            if proc.is_alive():
                proc.terminate()
        self.closed = True

    def close(self) -> None:
        if self.closed:
            return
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
