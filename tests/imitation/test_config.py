"""Typed configs: command-line parsing, JSON round trip, clear errors."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

from cosmo.dataclass_cli import ConfigError, add_arguments, field_docs, from_dict, given_options, to_dict
from imitation.config import EnvConfig, EvalConfig, PPOConfig, TrainConfig
from imitation.errors import ImitationConfigError
from imitation.train import parse_args


@pytest.mark.slow
def test_every_field_has_a_help_string() -> None:
    import dataclasses

    from imitation.reward import RewardConfig

    for cls in (TrainConfig, EnvConfig, PPOConfig, EvalConfig, RewardConfig):
        docs = field_docs(cls)
        assert {f.name for f in dataclasses.fields(cls)} == set(docs), cls.__name__


@pytest.mark.slow
def test_command_line_reaches_nested_fields() -> None:
    config, given = parse_args(
        ["--clip", "c.npz", "--timesteps", "1000", "--envs", "1", "--env.future-frames", "1", "2", "5",
         "--no-env.random-start", "--ppo.learning-rate", "3e-4", "--ppo.policy-layers", "64", "64",
         "--env.reward.com-scale", "5", "--env.action-mode", "absolute"]
    )
    assert config.clip == Path("c.npz") and config.timesteps == 1000 and config.envs == 1
    assert config.env.future_frames == (1, 2, 5) and config.env.random_start is False
    assert config.env.action_mode == "absolute" and config.env.reward.com_scale == 5.0
    assert config.ppo.learning_rate == 3e-4 and config.ppo.policy_layers == (64, 64)
    assert config.ppo.gamma == PPOConfig().gamma  # untouched fields keep their defaults
    assert given == {
        "clip": Path("c.npz"), "timesteps": 1000, "envs": 1,
        "env": {"future_frames": [1, 2, 5], "random_start": False, "action_mode": "absolute", "reward": {"com_scale": 5.0}},
        "ppo": {"learning_rate": 3e-4, "policy_layers": [64, 64]},
    }


def test_json_round_trip() -> None:
    config = TrainConfig(clip=Path("/x/c.npz"), env=EnvConfig(future_frames=(2,)), ppo=PPOConfig(n_steps=64))
    assert from_dict(TrainConfig, to_dict(config)) == config


@pytest.mark.slow
def test_unknown_and_bad_values_are_refused(capsys) -> None:
    with pytest.raises(ImitationConfigError, match="unknown train.env key"):
        from_dict(TrainConfig, {"env": {"future_frame": [1]}}, "train", ImitationConfigError)
    with pytest.raises(ImitationConfigError, match="must be int"):
        from_dict(TrainConfig, {"timesteps": 1.5}, "train", ImitationConfigError)
    with pytest.raises(ConfigError, match="one of"):  # the shared helper's own error type by default
        from_dict(EnvConfig, {"action_mode": "torque"}, "env")
    with pytest.raises(ImitationConfigError, match="future_frames"):
        EnvConfig(future_frames=(0,))
    with pytest.raises(ImitationConfigError, match=r"envs .* must be >= 1, got .*, 0, "):
        TrainConfig(envs=0)
    with pytest.raises(SystemExit, match="^2$"):
        parse_args(["--env.action-mode", "torque"])
    assert "--env.action-mode: invalid choice: 'torque'" in capsys.readouterr().err


def test_optional_paths_parse() -> None:
    parser = argparse.ArgumentParser()
    add_arguments(parser, EvalConfig)
    given = given_options(parser.parse_args(["--video", "v.mp4", "--episodes", "3"]))
    config = from_dict(EvalConfig, given)
    assert config.video == Path("v.mp4") and config.json is None and config.episodes == 3


def test_linear_learning_rate_schedule_decays_to_zero() -> None:
    from imitation.config import PPOConfig
    from imitation.errors import ImitationConfigError
    from imitation.train import LinearSchedule

    schedule = LinearSchedule(3e-4)
    assert schedule(1.0) == pytest.approx(3e-4) and schedule(0.5) == pytest.approx(1.5e-4) and schedule(0.0) == 0.0
    with pytest.raises(ImitationConfigError, match="'constant', 'linear' or 'linear-wall'"):
        PPOConfig(learning_rate_schedule="cosine")


def test_wall_clock_schedule_ends_annealed_at_the_limit_or_the_samples_whichever_first() -> None:
    import pickle

    from imitation.train import LinearSchedule, WallClockLinearSchedule

    now = [100.0]
    schedule = WallClockLinearSchedule(1e-4, limit_s=1000.0, clock=lambda: now[0])
    assert schedule(1.0) == pytest.approx(1e-4)
    now[0] = 600.0  # 50 % of the limit, 10 % of the samples: the clock decides
    assert schedule(0.9) == pytest.approx(0.5e-4)
    assert schedule(0.3) == pytest.approx(0.3e-4)  # the samples run out faster: they decide
    now[0] = 1100.0
    assert schedule(0.9) == 0.0
    now[0] = 5000.0  # past the limit: 0, never negative
    assert schedule(0.9) == 0.0
    # a resumed run decays from where it stands (40 % of its samples left) to 0 at its new limit
    now[0] = 0.0
    resumed = WallClockLinearSchedule(1e-4, limit_s=100.0, start_remaining=0.4, clock=lambda: now[0])
    assert resumed(0.4) == pytest.approx(0.4e-4)
    now[0] = 75.0
    assert resumed(0.39) == pytest.approx(0.1e-4)
    # a saved model holds a plain sample schedule, not a stale clock
    restored = pickle.loads(pickle.dumps(resumed))
    assert type(restored) is LinearSchedule and restored(0.5) == pytest.approx(0.5e-4)
    with pytest.raises(ValueError, match="must be > 0 s"):
        WallClockLinearSchedule(1e-4, limit_s=0.0)


def test_wall_clock_schedule_needs_a_wall_clock_limit() -> None:
    from imitation.config import PPOConfig, TrainConfig
    from imitation.errors import ImitationConfigError

    with pytest.raises(ImitationConfigError, match="'linear-wall' decays over the --max-wall-s limit: give one"):
        TrainConfig(ppo=PPOConfig(learning_rate_schedule="linear-wall"))
    assert TrainConfig(ppo=PPOConfig(learning_rate_schedule="linear-wall"), max_wall_s=60.0).max_wall_s == 60.0


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (lambda: EnvConfig(contact_check="never"), "env contact_check must be 'substep' or 'control_step', got 'never'"),
        (lambda: PPOConfig(learning_rate_schedule="cosine"), "must be 'constant', 'linear' or 'linear-wall', got 'cosine'"),
        (lambda: PPOConfig(activation="gelu"), "ppo activation must be 'relu', 'elu', 'tanh' or 'silu', got 'gelu'"),
        (lambda: EvalConfig(model="middle"), "model must be 'final', 'best' or 'latest', got 'middle'"),
    ],
)
def test_a_choice_outside_its_literal_type_lists_the_valid_ones(make, needle: str) -> None:
    with pytest.raises(ImitationConfigError, match=re.escape(needle)):
        make()
