"""Velocity feed-forward of the PD targets (EnvConfig.velocity_feedforward): the targets, the
servo force it amounts to, and where it is refused or carried."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from cosmo.data.clip import Clip
from imitation.config import EnvConfig
from imitation.env import TrackingEnv, servo_lead_s
from imitation.errors import ImitationConfigError
from imitation.recipe import RecipeConfig, as_json, phase_config, read_record
from sim import humanoid


def test_the_lead_is_the_servo_damping_over_its_stiffness() -> None:
    model = humanoid.load_model(scene=True)
    lead = servo_lead_s(model)
    knee = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "l_knee_y")
    wrist = [a for a in range(model.nu) if "wrist" in mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a)][0]
    assert lead[knee] == pytest.approx((50 + 2) / 500)  # assets/humanoid.xml: knee kp 500, kv 50, joint damping 2
    assert lead[wrist] == pytest.approx((2 + 0.2) / 20)
    model.actuator_biasprm[knee, 2] = -100.0  # read from the model, not assumed
    assert servo_lead_s(model)[knee] == pytest.approx((100 + 2) / 500)


@pytest.mark.slow
def test_the_targets_lead_the_reference_by_the_lag(walk_clip: Clip) -> None:
    plain = TrackingEnv(clip=walk_clip)
    led = TrackingEnv(clip=walk_clip, config=EnvConfig(velocity_feedforward=True))
    low, high = led.model.actuator_ctrlrange.T
    dofs = humanoid.actuator_qvel_adr(led.model)
    for env in (plain, led):
        env.reset(options={"start_frame": 30})
        env.step(np.zeros(48, dtype=np.float32))
    ref = led.reference
    np.testing.assert_allclose(plain.data.ctrl, np.clip(ref.ctrl[31], low, high))
    np.testing.assert_allclose(led.data.ctrl, np.clip(ref.ctrl[31] + servo_lead_s(led.model) * ref.qvel[31, dofs], low, high))
    assert np.abs(led.data.ctrl - plain.data.ctrl).max() > 0.05  # a walking knee moves at radians per second
    led.step(np.ones(48, dtype=np.float32))  # the residual still adds on top, clipped into ctrlrange
    np.testing.assert_allclose(led.data.ctrl, np.clip(ref.ctrl[32] + servo_lead_s(led.model) * ref.qvel[32, dofs] + 0.3, low, high))


@pytest.mark.slow
def test_the_led_servo_force_is_damped_towards_the_reference_velocity(walk_clip: Clip) -> None:
    """With the led target the position servo's force is kp (q_ref - q) + kv (qdot_ref - qdot)."""
    env = TrackingEnv(clip=walk_clip, config=EnvConfig(velocity_feedforward=True))
    env.reset(options={"start_frame": 50})
    m, d = env.model, env.data
    qadr, dofs = humanoid.actuator_qpos_adr(m), humanoid.actuator_qvel_adr(m)
    q_ref, qdot_ref = env.reference.qpos[50, qadr], env.reference.qvel[50, dofs]
    d.ctrl[:] = q_ref + servo_lead_s(m) * qdot_ref
    d.qpos[qadr] += 0.01  # off the reference, so that both terms act
    d.qvel[dofs] *= 0.5
    mujoco.mj_forward(m, d)
    kp, kv = m.actuator_gainprm[:, 0], -m.actuator_biasprm[:, 2]
    expected = kp * (q_ref - d.qpos[qadr]) + kv * (qdot_ref - d.qvel[dofs]) + m.dof_damping[dofs] * qdot_ref
    low, high = m.actuator_ctrlrange.T
    inside = (np.abs(expected) < m.actuator_forcerange[:, 1]) & (d.ctrl > low) & (d.ctrl < high)  # MuJoCo clamps both
    np.testing.assert_allclose(d.actuator_force[inside], expected[inside], rtol=1e-6, atol=1e-6)
    assert inside.sum() > 40


def test_feed_forward_needs_residual_actions() -> None:
    with pytest.raises(ImitationConfigError, match="velocity_feedforward.*'residual'"):
        EnvConfig(velocity_feedforward=True, action_mode="absolute")


def test_the_recipe_passes_it_to_the_base_and_the_fine_tune_inherits_it(small_dataset_path: Path, tmp_path: Path) -> None:
    base, _ = phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path), "base")
    assert base.env.velocity_feedforward and base.env.clip_sampling == "failure"  # the recipe's default since 52d389e's run
    plain, _ = phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path, velocity_feedforward=False), "base")
    assert not plain.env.velocity_feedforward
    _, given = phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path, velocity_feedforward=True), "mirror")
    assert "env" not in given and given["init"] == str(tmp_path.resolve() / "base")  # --init takes the base's env settings


def test_a_run_saved_before_the_setting_reads_as_without_it(tmp_path: Path) -> None:
    """A config.json written before the field existed (models/tracker's own, with the field taken
    out if it has one) reads as trained with plain targets."""
    from imitation.run_folder import RunFolder, read_run_config

    shipped = Path(__file__).resolve().parents[2] / "models" / "tracker"
    record = json.loads((shipped / "config.json").read_text())
    record["train"]["env"].pop("velocity_feedforward", None)
    (tmp_path / "config.json").write_text(json.dumps(record))
    config, _ = read_run_config(RunFolder(tmp_path))
    assert config.env.velocity_feedforward is False


def test_a_recipe_folder_from_before_the_setting_is_not_continued_with_it(small_dataset_path: Path, tmp_path: Path) -> None:
    """Its phases trained without the lead: continuing it with the lead would mix two control laws."""
    old = as_json(RecipeConfig(data=small_dataset_path, out=tmp_path, velocity_feedforward=False))
    del old["velocity_feedforward"]
    (tmp_path / "recipe.json").write_text(json.dumps({"recipe": old, "phases": {}}))
    with pytest.raises(ImitationConfigError, match="velocity_feedforward: saved False, given True"):
        read_record(RecipeConfig(data=small_dataset_path, out=tmp_path))
    record = read_record(RecipeConfig(data=small_dataset_path, out=tmp_path, velocity_feedforward=False))
    assert record["recipe"]["velocity_feedforward"] is False
