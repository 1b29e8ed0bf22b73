"""KL-adaptive learning rate (PPOConfig.desired_kl): the factor's rule, and a real training adapting it."""

from __future__ import annotations

from pathlib import Path

import pytest

from imitation import train
from imitation.config import PPOConfig
from imitation.errors import ImitationConfigError
from imitation.ppo import KL_LR_FACTOR_RANGE, TrackingPPO, adapt_lr_factor
from imitation.run_folder import RunFolder, read_run_config

SMALL = ["--ppo.n-steps", "128", "--ppo.batch-size", "64", "--ppo.n-epochs", "2",
         "--ppo.policy-layers", "64", "64", "--ppo.value-layers", "64", "64"]


def test_the_factor_shrinks_above_twice_the_target_grows_below_half_and_stays_in_range() -> None:
    assert adapt_lr_factor(0.5, kl=0.05, desired_kl=0.01) == pytest.approx(0.5 / 1.5)
    assert adapt_lr_factor(0.5, kl=0.001, desired_kl=0.01) == pytest.approx(0.75)
    assert adapt_lr_factor(0.5, kl=0.015, desired_kl=0.01) == 0.5  # within [target / 2, 2 x target]
    assert adapt_lr_factor(1.0, kl=0.0, desired_kl=0.01) == KL_LR_FACTOR_RANGE[1]  # never above the schedule
    assert adapt_lr_factor(KL_LR_FACTOR_RANGE[0], kl=9.0, desired_kl=0.01) == KL_LR_FACTOR_RANGE[0]


@pytest.mark.parametrize("bad", [0.0, -0.01, float("nan")])
def test_a_bad_target_is_refused_by_name(bad: float) -> None:
    with pytest.raises(ImitationConfigError, match="ppo desired_kl must be > 0"):
        PPOConfig(desired_kl=bad)


@pytest.mark.slow
@pytest.mark.parametrize(("desired_kl", "factor"), [("1e-9", 1 / 1.5**2), ("1000", 1.0)])
def test_a_training_measures_each_updates_kl_and_adapts_the_rate(walk_raw_clip_path: Path, tmp_path: Path,
                                                                 desired_kl: str, factor: float) -> None:
    """Two updates (2 envs x 128 steps, 512 samples): any update moves the policy by more than 2e-9,
    so a tiny target divides the factor by 1.5 twice; nothing moves it by 500, and the factor stays at 1
    (a constant rate: the linear schedule reaches 0 at the last update, which then moves nothing)."""
    out = tmp_path / "run"
    argv = ["--clip", str(walk_raw_clip_path), "--out", str(out), "--timesteps", "512", "--envs", "2", "--seed", "1",
            "--eval-every", "512", "--checkpoint-every", "512", "--no-progress-bar", "--ppo.desired-kl", desired_kl, "--ppo.learning-rate-schedule", "constant", *SMALL]
    assert train.main(argv) == 0
    config, _ = read_run_config(RunFolder(out))
    assert config.ppo.desired_kl == float(desired_kl)
    model = TrackingPPO.load(str(RunFolder(out).final_model), device="cpu")
    assert model.kl_lr_factor == pytest.approx(factor)
