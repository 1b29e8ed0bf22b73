"""imitation.interpolate's pure parts: the weight mix and the observation-statistics mix."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from stable_baselines3.common.running_mean_std import RunningMeanStd

from imitation.errors import ImitationError
from imitation.export import joined_curves
from imitation.interpolate import mix_obs_statistics, mix_state_dicts


def test_the_mix_is_linear_in_alpha_and_keeps_integer_buffers() -> None:
    g = torch.Generator().manual_seed(0)
    a = {"w": torch.randn(4, 3, generator=g), "steps": torch.tensor(3)}
    b = {"w": torch.randn(4, 3, generator=g), "steps": torch.tensor(7)}
    assert torch.equal(mix_state_dicts(a, b, 0.0)["w"], a["w"]) and torch.equal(mix_state_dicts(a, b, 1.0)["w"], b["w"])
    quarter = mix_state_dicts(a, b, 0.25)
    torch.testing.assert_close(quarter["w"], 0.75 * a["w"] + 0.25 * b["w"])
    assert int(quarter["steps"]) == 7  # not a weight: the tuned value


def test_mismatched_policies_are_refused_by_name() -> None:
    a = {"w": torch.zeros(4, 3)}
    with pytest.raises(ImitationError, match=r"only in tuned \['v'\]"):
        mix_state_dicts(a, {"w": torch.zeros(4, 3), "v": torch.zeros(1)}, 0.5)
    with pytest.raises(ImitationError, match=r"parameter 'w' has shape \(4, 3\) in start and \(4, 2\) in tuned"):
        mix_state_dicts(a, {"w": torch.zeros(4, 2)}, 0.5)


class _Stats:  # the attributes of VecNormalize that the mix reads
    def __init__(self, mean, var, count, clip_obs=10.0):
        self.obs_rms = RunningMeanStd(shape=np.shape(mean))
        self.obs_rms.mean, self.obs_rms.var, self.obs_rms.count = np.asarray(mean, float), np.asarray(var, float), count
        self.clip_obs, self.epsilon = clip_obs, 1e-8


def test_observation_statistics_mix_like_the_weights() -> None:
    mixed = mix_obs_statistics(_Stats([0.0, 2.0], [1.0, 4.0], 100.0), _Stats([1.0, 0.0], [3.0, 2.0], 300.0), 0.5)
    np.testing.assert_allclose(mixed.obs_rms.mean, [0.5, 1.0])
    np.testing.assert_allclose(mixed.obs_rms.var, [2.0, 3.0])
    assert mixed.obs_rms.count == 200.0
    with pytest.raises(ImitationError, match="observation statistics have shape"):
        mix_obs_statistics(_Stats([0.0], [1.0], 1.0), _Stats([0.0, 1.0], [1.0, 1.0], 1.0), 0.5)
    with pytest.raises(ImitationError, match="clip_obs, epsilon"):
        mix_obs_statistics(_Stats([0.0], [1.0], 1.0), _Stats([0.0], [1.0], 1.0, clip_obs=5.0), 0.5)


def test_the_mixes_curve_is_the_start_then_the_fine_tune() -> None:
    row = {"eval_normalized_return": 0.5, "eval_normalized_length": 1.0, "train_normalized_return": 0.4,
           "train_normalized_length": 0.9, "train_success_rate": 0.8, "train_episodes": 10.0}
    start = [{**row, "samples": 100.0, "wall_s": 10.0}, {**row, "samples": 200.0, "wall_s": 20.0}]
    tuned = [{**row, "samples": 50.0, "wall_s": 4.0}]
    joined = joined_curves(start, tuned, 210)
    assert [r["samples"] for r in joined] == [100.0, 200.0, 260.0] and [r["wall_s"] for r in joined] == [10.0, 20.0, 24.0]
