"""`RolloutActor`: the policy's forward pass for rollout collection, without the overhead.

During collection PPO runs its policy on a handful of observations per step (16 here), where
torch's per-module and per-distribution overhead, not the arithmetic, is most of the time:
SB3's ActorCriticPolicy.forward takes about 0.9 ms for 16 observations of 692 numbers through two
[512, 256] MLPs, the matrix products a third of it. For the policies this project trains (an MLP
policy and value network over flat observations, a diagonal Gaussian) this computes the same
thing (actions sampled from N(mean, exp(log_std)), their log-probability, the value) in fewer,
larger operations: both networks' first layers in one matrix product and the Gaussian's sampling
and log-probability written out. The weights are read when the actor is built, so build one per
rollout (after each update). `RolloutActor.supports(policy)` says whether a policy is of that kind.
`state()` / `from_state()` carry an actor to another process (imitation.worker_rollouts).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import torch
import torch.nn.functional as F
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import FlattenExtractor
from torch import nn

_ACTIVATIONS: dict[type[nn.Module], str] = {nn.ReLU: "relu", nn.Tanh: "tanh", nn.ELU: "elu", nn.SiLU: "silu"}
_BY_NAME: dict[str, Callable[[torch.Tensor], torch.Tensor]] = {"relu": torch.relu, "tanh": torch.tanh, "elu": F.elu, "silu": F.silu}
_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


def _layers(net: nn.Sequential) -> list[tuple[nn.Linear, str]] | None:
    """[(linear, activation name), ...] of a Linear/activation Sequential, None when it is not one."""
    modules = list(net)
    if not modules or len(modules) % 2:
        return None
    pairs = []
    for linear, act in zip(modules[::2], modules[1::2]):
        if type(linear) is not nn.Linear or type(act) not in _ACTIVATIONS:
            return None
        pairs.append((linear, _ACTIVATIONS[type(act)]))
    return pairs


class RolloutActor:
    """actions, values, log_probs = actor(obs), as ActorCriticPolicy.forward(obs) (stochastic)."""

    @staticmethod
    def supports(policy: object) -> bool:
        if not isinstance(policy, ActorCriticPolicy) or type(policy.action_dist) is not DiagGaussianDistribution:
            return False
        if type(policy.pi_features_extractor) is not FlattenExtractor or type(policy.vf_features_extractor) is not FlattenExtractor:
            return False
        if policy.squash_output or policy.use_sde:
            return False
        pi, vf = _layers(policy.mlp_extractor.policy_net), _layers(policy.mlp_extractor.value_net)
        return pi is not None and vf is not None

    def __init__(self, policy: ActorCriticPolicy) -> None:
        if not self.supports(policy):
            raise TypeError("RolloutActor needs an MLP ActorCriticPolicy with a diagonal Gaussian over flat observations")
        pi = _layers(policy.mlp_extractor.policy_net)
        vf = _layers(policy.mlp_extractor.value_net)
        assert pi is not None and vf is not None
        with torch.no_grad():
            self.first_weight = torch.cat([pi[0][0].weight, vf[0][0].weight]).contiguous()
            self.first_bias = torch.cat([pi[0][0].bias, vf[0][0].bias]).contiguous()
        self.split = pi[0][0].out_features
        self.first_acts = (pi[0][1], vf[0][1])
        self.pi_rest = [(lin.weight, lin.bias, act) for lin, act in pi[1:]]
        self.vf_rest = [(lin.weight, lin.bias, act) for lin, act in vf[1:]]
        self.action_net = (policy.action_net.weight, policy.action_net.bias)
        self.value_net = (policy.value_net.weight, policy.value_net.bias)
        self.log_std = policy.log_std

    def state(self) -> dict:
        """The actor as numpy arrays and names (a copy, picklable: for an actor in another process)."""
        arr = lambda t: t.detach().numpy().copy()  # noqa: E731
        return {
            "first": (arr(self.first_weight), arr(self.first_bias)),
            "split": self.split,
            "first_acts": self.first_acts,
            "pi_rest": [(arr(w), arr(b), act) for w, b, act in self.pi_rest],
            "vf_rest": [(arr(w), arr(b), act) for w, b, act in self.vf_rest],
            "action_net": tuple(arr(t) for t in self.action_net),
            "value_net": tuple(arr(t) for t in self.value_net),
            "log_std": arr(self.log_std),
        }

    @classmethod
    def from_state(cls, state: dict) -> RolloutActor:
        """The actor of `state()` (the same actions, values and log-probabilities for the same random numbers)."""
        t = torch.from_numpy
        actor = cls.__new__(cls)
        actor.first_weight, actor.first_bias = (t(a) for a in state["first"])
        actor.split = state["split"]
        actor.first_acts = tuple(state["first_acts"])
        actor.pi_rest = [(t(w), t(b), act) for w, b, act in state["pi_rest"]]
        actor.vf_rest = [(t(w), t(b), act) for w, b, act in state["vf_rest"]]
        actor.action_net = tuple(t(a) for a in state["action_net"])
        actor.value_net = tuple(t(a) for a in state["value_net"])
        actor.log_std = t(state["log_std"])
        return actor

    def _hidden(self, obs: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        x = torch.as_tensor(obs, dtype=torch.float32).flatten(1)
        h = F.linear(x, self.first_weight, self.first_bias)
        h_pi, h_vf = _BY_NAME[self.first_acts[0]](h[:, : self.split]), _BY_NAME[self.first_acts[1]](h[:, self.split :])
        for weight, bias, act in self.pi_rest:
            h_pi = _BY_NAME[act](F.linear(h_pi, weight, bias))
        for weight, bias, act in self.vf_rest:
            h_vf = _BY_NAME[act](F.linear(h_vf, weight, bias))
        return h_pi, h_vf

    def values(self, obs: np.ndarray) -> torch.Tensor:
        """The value of each observation, (n, 1), as ActorCriticPolicy.predict_values."""
        with torch.no_grad():
            return F.linear(self._hidden(obs)[1], *self.value_net)

    def __call__(self, obs: np.ndarray) -> tuple[np.ndarray, torch.Tensor, torch.Tensor]:
        with torch.no_grad():
            h_pi, h_vf = self._hidden(obs)
            mean = F.linear(h_pi, *self.action_net)
            values = F.linear(h_vf, *self.value_net)
            eps = torch.randn_like(mean)
            actions = mean + self.log_std.exp() * eps
            log_probs = (-0.5 * eps.square() - self.log_std - _HALF_LOG_2PI).sum(-1)
        return actions.numpy(), values, log_probs
