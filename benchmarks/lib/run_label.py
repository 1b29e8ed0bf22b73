"""A tracking run's label: how its saved TrainConfig differs from the defaults, in what it learns with
(benchmarks/imitation_learning.py and experiments/ppo_settings.py name their runs by it)."""

from __future__ import annotations

from cosmo.dataclass_cli import flatten, to_dict
from imitation.config import TrainConfig

#: Settings that do not change what is learned (left out of the labels).
BOOKKEEPING = {"clip", "clips", "out", "timesteps", "resume", "checkpoint_every", "eval_every", "eval_episodes",
               "torch_threads", "progress_bar", "tensorboard", "workers", "retarget_workers", "target_return",
               "eval_clips", "init"}


def label(config: TrainConfig) -> str:
    """How a run's config differs from the defaults (what it learns with)."""
    default = flatten(to_dict(TrainConfig()))
    mine = flatten(to_dict(config))
    diff = [f"{k}={mine[k]}" for k in mine if k.split(".")[0] not in BOOKKEEPING and mine[k] != default.get(k)]
    return ", ".join(diff) or "default config"
