"""The tracking environment on a real, retargeted Bandai walk."""

from __future__ import annotations

import dataclasses
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from stable_baselines3.common.env_checker import check_env

import imitation
from cosmo.data.clip import Clip, save_clip
from cosmo.data.errors import ClipFormatError
from imitation.config import EnvConfig
from imitation.env import TrackingEnv, control_substeps
from imitation.errors import ClipTooShortError, ImitationError
from imitation.reward import TERM_NAMES
from sim import humanoid


@pytest.fixture(scope="module")
def env(walk_clip: Clip) -> TrackingEnv:
    e = TrackingEnv(clip=walk_clip)
    yield e
    e.close()


def short_clip(clip: Clip, n: int) -> Clip:
    return dataclasses.replace(
        clip, positions=clip.positions[:n], qpos=clip.qpos[:n], qvel=clip.qvel[:n], contacts=clip.contacts[:n]
    )


@pytest.mark.slow
def test_passes_the_sb3_env_checker(walk_clip: Clip) -> None:
    e = TrackingEnv(clip=walk_clip)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the checker only warns about the unbounded observation box
        check_env(e, warn=True)


@pytest.mark.slow
def test_registered_and_made_from_a_clip_file(walk_clip_path) -> None:
    assert imitation.ENV_ID in gym.registry
    e = gym.make(imitation.ENV_ID, clip_path=walk_clip_path, config=EnvConfig(future_frames=(1,)))
    obs, info = e.reset(seed=0)
    assert e.observation_space.contains(obs) and e.observation_space.dtype == np.float32
    assert e.action_space.dtype == np.float32 and e.action_space.shape == (48,)
    assert np.all(e.action_space.low == -1) and np.all(e.action_space.high == 1)
    e.close()


@pytest.mark.slow
def test_physics_runs_at_the_clip_rate(env: TrackingEnv, walk_clip) -> None:
    assert env.n_substeps == 10 and env.model.opt.timestep == pytest.approx(1.0 / 300.0)  # default 300 Hz
    assert TrackingEnv(clip=walk_clip, config=EnvConfig(physics_hz=150)).n_substeps == 5
    assert control_substeps(30.0, 1.0 / 300.0) == 10
    with pytest.raises(ImitationError, match="whole number"):
        control_substeps(24.0, 1.0 / 300.0)


def test_reset_puts_the_humanoid_on_the_reference(env: TrackingEnv) -> None:
    obs, info = env.reset(options={"start_frame": 40})
    assert info["frame"] == 40 and env.frame == 40
    np.testing.assert_allclose(env.data.qpos, env.reference.qpos[40])
    np.testing.assert_allclose(env.data.qvel, env.reference.qvel[40])
    assert np.all(np.isfinite(obs))


def test_reference_targets_track_well_for_the_first_steps(env: TrackingEnv) -> None:
    env.reset(options={"start_frame": 0})
    for _ in range(5):
        _, reward, terminated, truncated, info = env.step(np.zeros(48, dtype=np.float32))
        assert not (terminated or truncated)
        assert 0.8 < reward <= 1.0
        for term in TERM_NAMES:
            assert 0.0 <= info[f"reward_{term}"] <= 1.0
        assert info["mean_body_distance_m"] < 0.1


@pytest.mark.slow
def test_same_seed_same_trajectory(walk_clip: Clip) -> None:
    def trajectory(seed: int) -> tuple[np.ndarray, np.ndarray]:
        e = TrackingEnv(clip=walk_clip)
        rng = np.random.default_rng(123)
        obs, _ = e.reset(seed=seed)
        observations, rewards = [obs], []
        for _ in range(30):
            obs, r, terminated, truncated, _ = e.step(rng.uniform(-1, 1, 48).astype(np.float32))
            observations.append(obs)
            rewards.append(r)
            if terminated or truncated:
                obs, _ = e.reset()
                observations.append(obs)
        return np.stack(observations), np.asarray(rewards)

    a, b, c = trajectory(7), trajectory(7), trajectory(8)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert a[0].shape != c[0].shape or not np.array_equal(a[0], c[0])


@pytest.mark.slow
def test_random_start_covers_the_clip(env: TrackingEnv) -> None:
    starts = {env.reset(seed=s)[1]["frame"] for s in range(20)}
    assert len(starts) > 10 and max(starts) < env.reference.n_frames - 1
    fixed = TrackingEnv(clip=env.clip, config=EnvConfig(random_start=False))
    assert {fixed.reset(seed=s)[1]["frame"] for s in range(5)} == {0}


def test_truncated_at_the_clip_end_with_episode_metrics(env: TrackingEnv) -> None:
    last = env.reference.n_frames - 1
    env.reset(options={"start_frame": last - 2})
    env.step(np.zeros(48, dtype=np.float32))
    _, _, terminated, truncated, info = env.step(np.zeros(48, dtype=np.float32))
    assert truncated and not terminated
    m = info["tracking"]
    assert m["termination"] == "clip_end" and m["normalized_length"] == 1.0 and m["success"]
    assert m["n_steps"] == 2 and m["start_frame"] == last - 2
    assert 0 < m["normalized_return"] <= 1 and m["g_mpjpe_mm"] < 100


def test_terminates_when_the_trunk_touches_the_ground(env: TrackingEnv) -> None:
    env.reset(options={"start_frame": 0})
    # lay the humanoid face down just above the floor: the trunk lands on it in the first step
    env.data.qpos[2] = 0.12
    env.data.qpos[3:7] = [np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0]
    env.data.qvel[:] = 0.0
    mujoco.mj_forward(env.model, env.data)
    _, _, terminated, truncated, info = env.step(np.zeros(48, dtype=np.float32))
    assert terminated and not truncated
    assert info["tracking"]["termination"] == "ground_contact"
    assert not info["tracking"]["success"]


def test_feet_on_the_ground_do_not_terminate(env: TrackingEnv) -> None:
    env.reset(options={"start_frame": 0})
    feet = np.concatenate(list(humanoid.foot_geom_ids(env.model).values()))
    touched = set()
    for _ in range(5):
        _, _, terminated, _, _ = env.step(np.zeros(48, dtype=np.float32))
        assert not terminated
        touched |= {int(g) for pair in env.data.contact.geom[: env.data.ncon] for g in pair}
    assert touched & set(feet.tolist())  # the feet do touch the floor


@pytest.mark.slow
def test_terminates_when_too_far_from_the_reference(walk_clip: Clip) -> None:
    e = TrackingEnv(clip=walk_clip, config=EnvConfig(termination_distance_m=1e-4))
    e.reset(options={"start_frame": 0})
    _, _, terminated, _, info = e.step(np.ones(48, dtype=np.float32))
    assert terminated and info["tracking"]["termination"] == "distance"


@pytest.mark.slow
def test_actions_are_pd_targets_within_ctrlrange(walk_clip: Clip, env: TrackingEnv) -> None:
    low, high = env.model.actuator_ctrlrange.T
    env.reset(options={"start_frame": 10})
    env.step(np.zeros(48, dtype=np.float32))
    np.testing.assert_allclose(env.data.ctrl, np.clip(env.reference.ctrl[11], low, high))
    env.step(np.ones(48, dtype=np.float32))
    np.testing.assert_allclose(env.data.ctrl, np.clip(env.reference.ctrl[12] + 0.3, low, high))
    absolute = TrackingEnv(clip=walk_clip, config=EnvConfig(action_mode="absolute"))
    absolute.reset(options={"start_frame": 10})
    absolute.step(-np.ones(48, dtype=np.float32))
    np.testing.assert_allclose(absolute.data.ctrl, low)
    absolute.step(np.ones(48, dtype=np.float32))
    np.testing.assert_allclose(absolute.data.ctrl, high)


def test_no_hidden_forces(env: TrackingEnv) -> None:
    env.reset(seed=3)
    for _ in range(10):
        env.step(np.random.default_rng(0).uniform(-1, 1, 48).astype(np.float32))
        assert not np.any(env.data.xfrc_applied) and not np.any(env.data.qfrc_applied)
    assert env.model.nu == 48 and np.all(env.model.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT)
    root_dofs = set(range(6))
    assert not root_dofs & set(humanoid.actuator_qvel_adr(env.model).tolist())


@pytest.mark.slow
def test_a_clip_without_qpos_is_retargeted_on_the_fly(walk_raw_clip_path, walk_clip: Clip) -> None:
    e = TrackingEnv(clip_path=walk_raw_clip_path)
    assert e.clip.qpos is not None and "retarget" in e.clip.meta
    # the file stores positions as float32, so the IK solution differs by round-off only
    np.testing.assert_allclose(e.clip.qpos, walk_clip.qpos, atol=1e-3)


@pytest.mark.slow
def test_bad_inputs_give_clear_errors(walk_clip: Clip, tmp_path) -> None:
    with pytest.raises(ClipTooShortError, match="at least 5"):
        TrackingEnv(clip=short_clip(walk_clip, 4))
    TrackingEnv(clip=short_clip(walk_clip, 5))  # exactly enough
    with pytest.raises(FileNotFoundError, match=r"clip file not found: .*missing\.npz"):
        TrackingEnv(clip_path=tmp_path / "missing.npz")
    nan_file = tmp_path / "nan.npz"
    save_clip(nan_file, walk_clip)
    with np.load(nan_file) as data:
        arrays = dict(data)
    arrays["qpos"][3, 2] = np.nan
    np.savez(nan_file, **arrays)
    with pytest.raises(ClipFormatError, match="qpos"):
        TrackingEnv(clip_path=nan_file)
    narrow = dataclasses.replace(walk_clip, qpos=walk_clip.qpos[:, :20], qvel=walk_clip.qvel[:, :20])
    with pytest.raises(ImitationError, match="nq=55"):
        TrackingEnv(clip=narrow)
    with pytest.raises(ImitationError, match="exactly one"):
        TrackingEnv()
    e = TrackingEnv(clip=walk_clip)
    with pytest.raises(ImitationError, match="reset"):
        e.step(np.zeros(48, dtype=np.float32))
    e.reset(seed=0)
    with pytest.raises(ImitationError, match="shape"):
        e.step(np.zeros(47, dtype=np.float32))
    with pytest.raises(ImitationError, match="start_frame"):
        e.reset(options={"start_frame": walk_clip.n_frames - 1})
