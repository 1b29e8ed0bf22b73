"""benchmarks/env_speed.py compares today's defaults, not a stale copy of them, with the previous ones."""

from __future__ import annotations

from pathlib import Path

from benchmarks.env_speed import DEFAULTS_ROW, levers
from imitation.config import EnvConfig, PPOConfig, TrainConfig


def test_the_defaults_row_is_todays_defaults_and_the_rest_are_marked_not_taken() -> None:
    rows = levers(Path("clip.npz"))
    first, defaults = rows[0].config, rows[DEFAULTS_ROW].config
    assert defaults.env == EnvConfig() and defaults.ppo == PPOConfig() and defaults.envs == TrainConfig().envs
    assert (first.envs, first.ppo.n_steps, first.env.contact_check) == (2, 1024, "substep")  # the previous defaults
    assert first.envs * first.ppo.n_steps == defaults.envs * defaults.ppo.n_steps  # same rollout size
    assert all(r.name.startswith("(not taken)") for r in rows[DEFAULTS_ROW + 1 :])
    assert not any(r.name.startswith("(not taken)") for r in rows[: DEFAULTS_ROW + 1])


def test_the_previous_defaults_collect_as_stable_baselines3_does_and_todays_in_the_workers() -> None:
    rows = levers(Path("clip.npz"))
    assert rows[0].sb3_collection and rows[0].subproc
    assert not rows[DEFAULTS_ROW].sb3_collection and not rows[DEFAULTS_ROW].subproc
    assert rows[2].subproc and rows[2].sb3_collection and rows[2].config == rows[DEFAULTS_ROW].config  # SB3 at today's settings
