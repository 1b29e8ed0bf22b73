"""sim.retarget.statistics: the retargeting's clip-wide statistics, and a clip that pins them."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cosmo.data.clip import Clip
from cosmo.data.contacts import foot_contacts
from cosmo.data.loader import load_motion
from cosmo.data.skeletons import JOINT_INDEX
from sim.retarget import RetargetConfig, RetargetError, retarget_clip
from sim.retarget.statistics import PINNED_KEY, ClipStatistics, clip_statistics, pinned_statistics

CHANGED_FROM = 40
"""The test clips differ from this frame on (90 frames in all)."""


@pytest.fixture(scope="module")
def walks(bandai_dir: Path) -> tuple[Clip, Clip]:
    """A real walk's first 90 frames, and the same with its ankles 2 cm lower from frame CHANGED_FROM
    on (the feet flatter by ~8 deg, as a later reference drawn again changes a composition's end)."""
    pos = load_motion(bandai_dir / "dataset-2_walk_normal_001.bvh").positions[:90].astype(np.float64)
    changed = pos.copy()
    changed[CHANGED_FROM:, [JOINT_INDEX["l_ankle"], JOINT_INDEX["r_ankle"]], 2] -= 0.02
    contacts = foot_contacts(pos, 30.0)  # the same labels on both: the test is about the statistics
    return tuple(Clip(p.astype(np.float32), 30.0, "mocap", {}, contacts=contacts) for p in (pos, changed))


@pytest.mark.slow
def test_statistics_round_trip_and_a_clip_pinning_its_own_retargets_to_the_bit(walks, model, rest) -> None:
    walk, _ = walks
    stats = clip_statistics(walk.positions.astype(np.float64), rest, RetargetConfig())
    assert ClipStatistics.from_dict(stats.to_dict()) == stats
    plain = retarget_clip(walk, model=model).clip
    pinned = retarget_clip(replace(walk, meta={PINNED_KEY: stats.to_dict()}), model=model).clip
    np.testing.assert_array_equal(pinned.qpos, plain.qpos)
    assert plain.meta["retarget"]["statistics_source"] == "the clip"
    assert pinned.meta["retarget"]["statistics_source"] == f"clip meta[{PINNED_KEY!r}]"


@pytest.mark.slow
def test_a_change_late_in_a_clip_moves_its_first_frames_unless_the_statistics_are_pinned(walks, model, rest) -> None:
    walk, changed = walks
    own = [clip_statistics(c.positions.astype(np.float64), rest, RetargetConfig()) for c in walks]
    assert abs(own[0].foot_pitch_offset_rad[0] - own[1].foot_pitch_offset_rad[0]) > np.radians(1.0)
    before = slice(0, CHANGED_FROM - 10)  # the ground offset and the qvel smoothing reach a few frames
    unpinned = [retarget_clip(c, model=model).clip.qpos for c in walks]
    assert np.abs(unpinned[1][before] - unpinned[0][before]).max() > 0.01  # rad or m, from frame 0
    meta = {PINNED_KEY: own[0].to_dict()}
    pinned = [retarget_clip(replace(c, meta=meta), model=model).clip for c in walks]
    np.testing.assert_array_equal(pinned[1].qpos[before], pinned[0].qpos[before])
    np.testing.assert_array_equal(pinned[0].qpos, unpinned[0])
    assert pinned[1].meta["retarget"]["targets"]["foot_pitch_offset_rad"] == list(own[0].foot_pitch_offset_rad)


def test_what_the_config_switches_off_stays_off_under_a_pin() -> None:
    meta = {PINNED_KEY: {"scale": 1.1, "degenerate_joints": ["l_clavicle"], "foot_pitch_offset_rad": [0.2, 0.3]}}
    assert pinned_statistics({}, RetargetConfig()) is None
    assert pinned_statistics(meta, RetargetConfig()) == ClipStatistics(1.1, ("l_clavicle",), (0.2, 0.3))
    assert pinned_statistics(meta, RetargetConfig(scale_from="none", proportions="source")) == ClipStatistics(1.0, ("l_clavicle",), (0.0, 0.0))


@pytest.mark.parametrize(
    ("pinned", "message"),
    [
        ({"scale": 1.0, "degenerate_joints": []}, r"missing keys \['foot_pitch_offset_rad'\]"),
        ({"scale": 1.0, "degenerate_joints": [], "foot_pitch_offset_rad": [0, 0], "scal": 1}, r"unknown keys \['scal'\]"),
        ({"scale": float("nan"), "degenerate_joints": [], "foot_pitch_offset_rad": [0, 0]}, r"\['scale'\] must be a finite number > 0"),
        ({"scale": 1.0, "degenerate_joints": [], "foot_pitch_offset_rad": [0.1]}, r"two finite numbers \(left, right\)"),
        ({"scale": 1.0, "degenerate_joints": ["l_elbowz"], "foot_pitch_offset_rad": [0, 0]}, r"names \['l_elbowz'\].*valid: \['spine'"),
        ([1.0, 2.0], "must be an object with keys"),
    ],
)
def test_a_malformed_pin_is_an_error_that_names_it(walks, model, pinned, message: str) -> None:
    walk, _ = walks
    with pytest.raises(RetargetError, match=message):
        retarget_clip(replace(walk, meta={PINNED_KEY: pinned}), model=model)


@pytest.mark.slow
def test_the_limit_demand_fit_uses_the_pinned_statistics_too(walks, model, rest) -> None:
    from sim.metrics.limits import unconstrained_fit

    walk, _ = walks
    pos = walk.positions.astype(np.float64)
    own = clip_statistics(pos, rest, RetargetConfig())
    np.testing.assert_array_equal(unconstrained_fit(pos, walk.contacts, model, statistics=own), unconstrained_fit(pos, walk.contacts, model))
    turned = ClipStatistics(own.scale, own.degenerate_joints, (own.foot_pitch_offset_rad[0] + 0.2, own.foot_pitch_offset_rad[1]))
    assert not np.array_equal(unconstrained_fit(pos, walk.contacts, model, statistics=turned), unconstrained_fit(pos, walk.contacts, model))
