"""imitation.evaluate.rollout's action_bound_fraction: the share of action components at the
action space's bound, measured on the actions the policy gave (not after the env clipped them)."""

from __future__ import annotations

import numpy as np
import pytest

from imitation.config import EnvConfig
from imitation.env import TrackingEnv
from imitation.evaluate import rollout


class _Constant:
    """A policy whose every action component is `value` on half the joints and 0 on the rest."""

    def __init__(self, value: float, n: int) -> None:
        self.action = np.zeros(n, np.float32)
        self.action[: n // 2] = value

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        return self.action[None].copy(), None


class _Identity:
    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        return obs


@pytest.mark.parametrize("value, fraction", [(0.0, 0.0), (0.5, 0.0), (1.0, 0.5), (-1.0, 0.5)])
def test_the_share_of_components_at_the_bound_is_counted(walk_clip, value: float, fraction: float) -> None:
    env = TrackingEnv(clip=walk_clip, config=EnvConfig(random_start=False))
    n = env.action_space.shape[0]
    metrics, qpos, _ = rollout(env, _Constant(value, n), _Identity(), deterministic=True, seed=0)
    assert metrics["action_bound_fraction"] == pytest.approx(fraction)
    assert len(qpos) >= 2
