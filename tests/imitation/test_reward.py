"""The DeepMimic reward as pure functions (no physics)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imitation.errors import ImitationConfigError
from imitation.reward import (
    END_EFFECTORS,
    RewardConfig,
    TrackingState,
    end_effector_error,
    local_rotations,
    pose_error,
    rotation_angle,
    tracking_reward,
)
from sim.humanoid import CANONICAL_PARENTS

PARENTS = np.asarray(CANONICAL_PARENTS)


def random_state(rng: np.random.Generator) -> TrackingState:
    quat = Rotation.random(21, random_state=rng.integers(1 << 31)).as_quat(scalar_first=True)
    return TrackingState(
        body_quat_w=quat,
        body_pos_w=rng.normal(size=(21, 3)),
        hinge_vel=rng.normal(size=48),
        com_w=rng.normal(size=3),
    )


def test_identical_states_give_one_everywhere() -> None:
    s = random_state(np.random.default_rng(0))
    terms = tracking_reward(s, s, PARENTS, RewardConfig())
    assert terms.as_dict() == pytest.approx({"total": 1, "pose": 1, "velocity": 1, "end_effector": 1, "com": 1})


def test_every_term_and_the_total_lie_in_unit_interval() -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        terms = tracking_reward(random_state(rng), random_state(rng), PARENTS, RewardConfig())
        for value in terms.as_dict().values():
            assert 0.0 <= value <= 1.0


def test_total_is_the_normalized_weighted_sum() -> None:
    rng = np.random.default_rng(2)
    a, b = random_state(rng), random_state(rng)
    b = TrackingState(a.body_quat_w, a.body_pos_w + 0.05, a.hinge_vel + 0.3, a.com_w + 0.1)
    config = RewardConfig()
    t = tracking_reward(a, b, PARENTS, config)
    expected = 0.65 * t.pose + 0.1 * t.velocity + 0.15 * t.end_effector + 0.1 * t.com
    assert t.total == pytest.approx(expected)
    doubled = RewardConfig(pose_weight=1.3, velocity_weight=0.2, end_effector_weight=0.3, com_weight=0.2)
    assert tracking_reward(a, b, PARENTS, doubled).total == pytest.approx(t.total)


def test_velocity_and_com_terms_follow_their_formulas() -> None:
    s = random_state(np.random.default_rng(3))
    dq = np.zeros(48)
    dq[5] = 2.0
    moved = TrackingState(s.body_quat_w, s.body_pos_w, s.hinge_vel + dq, s.com_w + np.array([0.0, 0.3, 0.0]))
    t = tracking_reward(moved, s, PARENTS, RewardConfig())
    assert t.velocity == pytest.approx(np.exp(-0.1 * 4.0))
    assert t.com == pytest.approx(np.exp(-10 * 0.09))
    assert t.pose == pytest.approx(1.0) and t.end_effector == pytest.approx(1.0)


def test_end_effectors_are_root_relative() -> None:
    s = random_state(np.random.default_rng(4))
    shifted = s.body_pos_w + np.array([1.0, -2.0, 0.5])
    assert end_effector_error(shifted, s.body_pos_w) == pytest.approx(0.0)
    hand = s.body_pos_w.copy()
    hand[END_EFFECTORS[0]] += np.array([0.1, 0.0, 0.0])
    assert end_effector_error(hand, s.body_pos_w) == pytest.approx(0.01)


def test_pose_error_sums_squared_joint_angles() -> None:
    local = np.tile([1.0, 0.0, 0.0, 0.0], (21, 1))
    bent = local.copy()
    bent[14] = Rotation.from_rotvec([0.0, 0.4, 0.0]).as_quat(scalar_first=True)  # l_knee, 0.4 rad
    bent[0] = Rotation.from_rotvec([0.0, 0.0, 0.3]).as_quat(scalar_first=True)  # root heading
    assert pose_error(bent, local, include_root=True) == pytest.approx(0.4**2 + 0.3**2)
    assert pose_error(bent, local, include_root=False) == pytest.approx(0.4**2)
    # q and -q are the same rotation
    assert rotation_angle(bent, -bent) == pytest.approx(np.zeros(21), abs=1e-6)


def test_local_rotations_are_relative_to_the_parent() -> None:
    rng = np.random.default_rng(5)
    world = Rotation.random(21, random_state=6).as_quat(scalar_first=True)
    local = local_rotations(world, PARENTS)
    np.testing.assert_allclose(local[0], world[0])
    for j in range(1, 21):
        expected = Rotation.from_quat(world[PARENTS[j]], scalar_first=True).inv() * Rotation.from_quat(world[j], scalar_first=True)
        assert rotation_angle(local[j], expected.as_quat(scalar_first=True)) < 1e-6
    # a rotation of the whole body leaves every local rotation but the root's unchanged
    turn = Rotation.from_rotvec(rng.normal(size=3))
    turned = (turn * Rotation.from_quat(world, scalar_first=True)).as_quat(scalar_first=True)
    assert np.all(rotation_angle(local_rotations(turned, PARENTS)[1:], local[1:]) < 1e-6)


@pytest.mark.parametrize(
    "kwargs",
    [{"pose_weight": -1.0}, {"pose_weight": 0.0, "velocity_weight": 0.0, "end_effector_weight": 0.0, "com_weight": 0.0},
     {"com_scale": -1.0}],
)
def test_bad_reward_config_is_refused(kwargs: dict) -> None:
    with pytest.raises(ImitationConfigError, match=r"reward (weights must be >= 0 with a positive sum|scales must be >= 0)"):
        RewardConfig(**kwargs)


def test_a_batch_of_states_gets_each_state_s_own_reward() -> None:
    """tracking_reward over (B, ...) states = the reward of each state alone, term by term."""
    rng = np.random.default_rng(7)
    pairs = [(random_state(rng), random_state(rng)) for _ in range(5)]
    stack = lambda states: TrackingState(*(np.stack([getattr(s, f) for s in states]) for f in ("body_quat_w", "body_pos_w", "hinge_vel", "com_w")))  # noqa: E731
    config = RewardConfig(pose_include_root=False)
    batch = tracking_reward(stack([a for a, _ in pairs]), stack([b for _, b in pairs]), PARENTS, config)
    assert batch.total.shape == (5,)
    for i, (a, b) in enumerate(pairs):
        one = tracking_reward(a, b, PARENTS, config)
        for name, value in one.as_dict().items():
            assert isinstance(value, float)
            assert batch.as_dict()[name][i] == pytest.approx(value, rel=1e-12, abs=1e-15)
