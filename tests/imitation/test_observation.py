"""The observation is invariant to where on the floor and which way the humanoid is."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imitation.kinematics import BodyState
from imitation.observation import OWN_STATE_SIZE, REFERENCE_FRAME_SIZE, build_observation, observation_size


def random_body_state(rng: np.random.Generator) -> BodyState:
    rot = Rotation.random(21, random_state=int(rng.integers(1 << 31)))
    return BodyState(
        pos_w=rng.normal(size=(21, 3)),
        quat_w=rot.as_quat(scalar_first=True),
        mat_w=rot.as_matrix(),
        linvel_w=rng.normal(size=(21, 3)),
        angvel_w=rng.normal(size=(21, 3)),
        com_w=rng.normal(size=3),
        hinge_vel=rng.normal(size=48),
    )


def moved(state: BodyState, yaw: float, shift: np.ndarray) -> BodyState:
    turn = Rotation.from_rotvec([0.0, 0.0, yaw])
    m = turn.as_matrix()
    return BodyState(
        pos_w=state.pos_w @ m.T + shift,
        quat_w=(turn * Rotation.from_quat(state.quat_w, scalar_first=True)).as_quat(scalar_first=True),
        mat_w=m @ state.mat_w,
        linvel_w=state.linvel_w @ m.T,
        angvel_w=state.angvel_w @ m.T,
        com_w=m @ state.com_w + shift,
        hinge_vel=state.hinge_vel,
    )


def test_size_and_dtype() -> None:
    rng = np.random.default_rng(0)
    sim = random_body_state(rng)
    refs = [random_body_state(rng) for _ in range(2)]
    obs = build_observation(sim, 0.25, np.stack([r.pos_w for r in refs]), np.stack([r.mat_w for r in refs]))
    assert obs.dtype == np.float32 and obs.shape == (observation_size(2),)
    assert observation_size(2) == OWN_STATE_SIZE + 1 + 2 * REFERENCE_FRAME_SIZE
    assert obs[OWN_STATE_SIZE] == np.float32(0.25)  # the phase


def test_heading_and_ground_position_invariance() -> None:
    rng = np.random.default_rng(1)
    sim = random_body_state(rng)
    refs = [random_body_state(rng) for _ in range(2)]
    yaw, shift = 1.1, np.array([3.0, -2.0, 0.0])
    obs = build_observation(sim, 0.5, np.stack([r.pos_w for r in refs]), np.stack([r.mat_w for r in refs]))
    refs2 = [moved(r, yaw, shift) for r in refs]
    obs2 = build_observation(
        moved(sim, yaw, shift), 0.5, np.stack([r.pos_w for r in refs2]), np.stack([r.mat_w for r in refs2])
    )
    np.testing.assert_allclose(obs, obs2, atol=1e-5)
    # a vertical shift is not invariant: the pelvis height is observed
    obs3 = build_observation(moved(sim, 0.0, np.array([0.0, 0.0, 0.2])), 0.5,
                             np.stack([r.pos_w for r in refs]), np.stack([r.mat_w for r in refs]))
    assert obs3[0] == pytest.approx(obs[0] + 0.2, abs=1e-6)


def test_observation_is_the_documented_features_in_order() -> None:
    """build_observation (batched) = own state, phase, then each reference frame's features."""
    from imitation.frames import heading_rotation, heading_yaw
    from imitation.observation import own_state_features, reference_features

    rng = np.random.default_rng(3)
    sim = random_body_state(rng)
    refs = [random_body_state(rng) for _ in range(2)]
    obs = build_observation(sim, 0.25, np.stack([r.pos_w for r in refs]), np.stack([r.mat_w for r in refs]))
    heading = heading_rotation(heading_yaw(sim.mat_w[0]))
    parts = [own_state_features(sim, heading), [0.25]] + [reference_features(r.pos_w, r.mat_w, sim.pos_w[0], heading) for r in refs]
    np.testing.assert_allclose(obs, np.concatenate(parts).astype(np.float32), rtol=1e-6, atol=1e-6)


def test_cross3_is_the_cross_product() -> None:
    from imitation.kinematics import cross3

    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(2, 21, 3))
    np.testing.assert_allclose(cross3(a, b), np.cross(a, b), atol=1e-15)


def test_a_batch_of_states_gets_each_state_s_own_observation() -> None:
    """build_observation over (B, ...) states, phases and reference frames = each state's alone."""
    rng = np.random.default_rng(11)
    sims = [random_body_state(rng) for _ in range(4)]
    refs = [[random_body_state(rng) for _ in range(2)] for _ in range(4)]
    phases = rng.uniform(size=4)
    batch = build_observation(
        BodyState(*(np.stack([getattr(s, f) for s in sims]) for f in BodyState.__dataclass_fields__)),
        phases,
        np.stack([np.stack([r.pos_w for r in rs]) for rs in refs]),
        np.stack([np.stack([r.mat_w for r in rs]) for rs in refs]),
    )
    assert batch.shape == (4, observation_size(2)) and batch.dtype == np.float32
    for i in range(4):
        one = build_observation(sims[i], phases[i], np.stack([r.pos_w for r in refs[i]]), np.stack([r.mat_w for r in refs[i]]))
        np.testing.assert_allclose(batch[i], one, rtol=1e-6, atol=1e-6)
