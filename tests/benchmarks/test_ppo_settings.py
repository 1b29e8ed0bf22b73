"""benchmarks/lib/run_label.py labels runs by what they learn with."""

from __future__ import annotations

import dataclasses

from benchmarks.lib.run_label import label
from imitation.config import PPOConfig, TrainConfig


def test_label_names_only_the_learning_settings_that_differ() -> None:
    assert label(TrainConfig()) == "default config"
    # bookkeeping (budget, logging, worker processes) is not a learning setting; the number of
    # environments is (the rollout is envs x n_steps)
    assert label(TrainConfig(timesteps=123, eval_every=7, workers=1, torch_threads=1)) == "default config"
    assert label(TrainConfig(envs=2)) == "envs=2"
    changed = dataclasses.replace(TrainConfig(), ppo=PPOConfig(learning_rate=3e-4, learning_rate_schedule="constant"), seed=3)
    assert label(changed) == "seed=3, ppo.learning_rate=0.0003, ppo.learning_rate_schedule=constant"
