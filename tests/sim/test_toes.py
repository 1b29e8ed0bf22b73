"""sim.retarget.toes: flat toes at push-off that ease back after lift-off instead of snapping."""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from cosmo.data.clip import Clip
from cosmo.data.contacts import foot_contacts
from cosmo.data.loader import load_motion
from sim.retarget import RetargetConfig, RetargetError, retarget_clip
from sim.retarget.toes import flatten_toes, release_limited


def test_release_limited_ramps_a_snap_back_and_follows_more_bend_at_once() -> None:
    snap = np.array([0.0, -0.4, -0.8, -1.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    out = release_limited(snap, 0.25)
    np.testing.assert_allclose(out[:4], snap[:4])  # bending further: followed at once
    np.testing.assert_allclose(out[4:], [-0.95, -0.7, -0.45, -0.2, 0.0, 0.0])  # back at 0.25 per frame
    assert np.all(np.abs(out) >= np.abs(snap) - 1e-12)  # never less bend than asked for
    # a sign change passes through 0 at the rate; infinity leaves the trajectory as it is
    np.testing.assert_allclose(release_limited(np.array([0.5, -0.5]), 0.25), [0.5, 0.25])
    np.testing.assert_array_equal(release_limited(snap, math.inf), snap)


def test_flatten_toes_rejects_a_bad_rate(model) -> None:
    with pytest.raises(ValueError, match="release_rate_rad_s > 0"):
        flatten_toes(model, np.tile(model.qpos0, (3, 1)), 0.03, 0.08, release_rate_rad_s=0.0)
    with pytest.raises(RetargetError, match="toe_release_rate_rad_s"):
        RetargetConfig(toe_release_rate_rad_s=-1.0)
    for rate in (None, 6.0):  # the clip meta records the config as strict JSON
        config = RetargetConfig(toe_release_rate_rad_s=rate)
        assert RetargetConfig.from_dict(json.loads(json.dumps(config.to_dict(), allow_nan=False))) == config


def _toe_adr(model: mujoco.MjModel) -> list[int]:
    return [int(model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{s}_toe_y")]) for s in "lr"]


def _toe_bodies(model: mujoco.MjModel, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, 2) world pitch of the left and right toe bodies (0 = flat) and (T, 2) their heights (m)."""
    data = mujoco.MjData(model)
    toes = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{s}_toe") for s in "lr"]
    pitch, height = np.empty((len(qpos), 2)), np.empty((len(qpos), 2))
    for t, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        for k, b in enumerate(toes):
            fwd = data.xmat[b].reshape(3, 3)[:, 0]
            pitch[t, k] = np.arctan2(-fwd[2], np.hypot(fwd[0], fwd[1]))
            height[t, k] = data.xpos[b, 2]
    return pitch, height


@pytest.mark.slow
def test_a_real_walk_toes_ease_back_within_the_rate_and_lie_flat_on_the_ground(bandai_dir: Path, model) -> None:
    """On a real walk the default (unlimited) recipe snaps the toes back faster than any foot moves;
    a release rate eases them back at that rate, and a ball on the ground still has a flat toe."""
    motion = load_motion(bandai_dir / "dataset-2_walk_active_001.bvh")
    pos = motion.positions[:150].astype(np.float32)
    clip = Clip(pos, motion.fps, "mocap", {}, contacts=foot_contacts(pos, motion.fps))
    config = RetargetConfig(toe_release_rate_rad_s=6.0)
    assert RetargetConfig().toe_release_rate_rad_s is None  # the default snaps (config docstring)
    snapping = retarget_clip(clip, RetargetConfig(), model=model).clip.qpos
    eased = retarget_clip(clip, config, model=model).clip.qpos
    adr = _toe_adr(model)
    speed_snap = np.abs(np.diff(snapping[:, adr], axis=0)) * clip.fps
    speed_eased = np.abs(np.diff(eased[:, adr], axis=0)) * clip.fps
    assert speed_snap.max() > 2.0 * config.toe_release_rate_rad_s  # the artefact is there without the limit
    back = np.abs(eased[1:, adr]) < np.abs(eased[:-1, adr])  # frames where a toe moves back toward 0
    assert speed_eased[back].max() <= config.toe_release_rate_rad_s + 1e-6
    # the rest of the pose is the same but for the ground correction's root height (it reads the
    # toe boxes' lowest points), and where the ball is on the ground the toe is flat
    others = np.setdiff1d(np.arange(model.nq), adr + [2])
    np.testing.assert_allclose(eased[:, others], snapping[:, others], atol=1e-9)
    assert np.abs(eased[:, 2] - snapping[:, 2]).max() < 0.01
    pitch, ball_z = _toe_bodies(model, eased)
    low = config.toe_flatten_heights_m[0]
    on_ground = ball_z < low
    lo, hi = model.jnt_range[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "l_toe_y")]
    inside = (eased[:, adr] > lo + 1e-6) & (eased[:, adr] < hi - 1e-6)  # not held at the hinge's limit
    flat = on_ground & inside
    assert flat.sum() > 20
    assert np.abs(pitch[flat]).max() < np.radians(1.0)  # heights read before the ground correction
