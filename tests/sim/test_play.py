"""sim.play: offscreen frames, videos, the viewer's playback clock and the command line.

Offscreen rendering runs in a subprocess: MuJoCo picks its GL backend when it is first imported,
and this test process has imported it already (whatever MUJOCO_GL said then); sim.play in a
fresh process sets MUJOCO_GL=egl itself unless the environment names one.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from cosmo.data.clip import Clip, save_clip
from sim import humanoid
from sim.play import (
    KEY_EQUAL,
    KEY_KP_SUBTRACT,
    KEY_MINUS,
    KEY_SPACE,
    Playback,
    frame_indices,
    side_by_side,
)
from sim.retarget.kinematics import body_positions
from sim.retarget.velocity import qvel_from_qpos

REPO = Path(__file__).resolve().parents[2]

RENDER_SCRIPT = textwrap.dedent(
    """
    import sys
    from sim.play import render_frames  # first: it picks the GL backend before mujoco is imported
    import numpy as np
    from sim import humanoid
    from sim.retarget.kinematics import body_positions
    model = humanoid.load_model()
    q = np.repeat(humanoid.home_qpos(model)[None], 3, axis=0)
    q[:, 0] += np.arange(3) * 0.05
    ref = body_positions(model, q)
    away = q.copy()
    away[:, 0] += 100.0  # the humanoid far out of view: the background alone (the camera tracks q)
    kw = dict(width=160, height=120)
    with_ref = render_frames(model, q, ref, ref_offset_m=(0.6, 0.0, 0.0), **kw)
    plain = render_frames(model, q, **kw)
    two = render_frames(model, q, second_qpos=q, second_offset_m=(0.8, 0.0, 0.0), **kw)
    background = render_frames(model, q, second_qpos=away, second_offset_m=(0.0, 0.0, 0.0), **kw)
    from sim.play import make_renderer
    import mujoco
    r = make_renderer(model, 160, 120)
    d = mujoco.MjData(model); d.qpos[:] = away[0]; mujoco.mj_forward(model, d)
    cam = mujoco.MjvCamera(); cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = (0.0, 0.0, 0.9); cam.distance = 3.5; cam.azimuth = 90.0; cam.elevation = -10.0
    r.update_scene(d, camera=cam); empty = r.render().copy()
    d.qpos[:] = q[0]; mujoco.mj_forward(model, d); r.update_scene(d, camera=cam); full = r.render().copy()
    r.close()
    np.savez(sys.argv[1], with_ref=with_ref, plain=plain, two=two, empty=empty, full=full)
    """
)


def _env() -> dict:
    env = dict(os.environ)
    env.pop("MUJOCO_GL", None)  # sim.play chooses (egl, falling back to osmesa on the command line)
    return env


@pytest.fixture(scope="module")
def rendered(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("render") / "frames.npz"
    done = subprocess.run([sys.executable, "-c", RENDER_SCRIPT, str(out)], capture_output=True, text=True,
                          timeout=120, cwd=REPO, env=_env())
    assert done.returncode == 0, done.stderr[-3000:]
    with np.load(out) as f:
        return {k: f[k] for k in f.files}


@pytest.mark.slow
def test_frames_are_not_blank(rendered) -> None:
    frames = rendered["plain"]
    assert frames.shape == (3, 120, 160, 3) and frames.dtype == np.uint8
    assert all(f.std() > 10.0 for f in frames)  # not a flat colour


def test_character_stands_out_from_the_background(rendered) -> None:
    full, empty = rendered["full"].astype(int), rendered["empty"].astype(int)
    diff = np.abs(full - empty).sum(axis=-1) > 30
    assert diff.mean() > 0.02  # the humanoid covers part of the image ...
    h, w = diff.shape
    assert diff[h // 4 : 3 * h // 4, w // 3 : 2 * w // 3].mean() > diff.mean()  # ... in the middle of it


def test_reference_spheres_and_second_humanoid_are_drawn(rendered) -> None:
    plain = rendered["plain"].astype(int)
    for key in ("with_ref", "two"):
        changed = (np.abs(rendered[key].astype(int) - plain).sum(axis=-1) > 30).mean()
        assert changed > 0.005, key
    red = rendered["with_ref"][..., 0].astype(int) - rendered["with_ref"][..., 2].astype(int)
    assert (red > 80).sum() > (rendered["plain"][..., 0].astype(int) - rendered["plain"][..., 2].astype(int) > 80).sum()


@pytest.fixture(scope="module")
def clip_file(tmp_path_factory) -> Path:
    model = humanoid.load_model()
    q = np.repeat(humanoid.home_qpos(model)[None], 8, axis=0)
    q[:, 0] += np.arange(8) * 0.03
    clip = Clip(body_positions(model, q).astype(np.float32), 30.0, "test", qpos=q, qvel=qvel_from_qpos(model, q, 1 / 30))
    return save_clip(tmp_path_factory.mktemp("clip") / "glide.npz", clip)


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_cli_writes_a_video(clip_file, tmp_path, suffix) -> None:
    import imageio.v2 as imageio

    out = tmp_path / f"glide{suffix}"
    cmd = [sys.executable, "-m", "sim.play", str(clip_file), "--video", str(out), "--frames", "5",
           "--video-width", "96", "--video-height", "64", "--ref", "positions", "--ref-offset-m", "0.5", "0", "0"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=REPO, env=_env())
    assert done.returncode == 0, done.stderr[-3000:]
    frames = imageio.mimread(out) if suffix == ".gif" else [f for f in imageio.get_reader(out)]  # (its len() is inf)
    assert len(frames) == 5 and frames[0].shape[:2] == (64, 96)
    assert np.asarray(frames[0]).std() > 10.0
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]  # no temp file left


@pytest.mark.slow
def test_cli_writes_a_strip_of_frames_spread_over_the_clip(clip_file, tmp_path) -> None:
    import imageio.v2 as imageio

    out = tmp_path / "glide.png"
    cmd = [sys.executable, "-m", "sim.play", str(clip_file), "--video", str(out), "--frames", "3",
           "--video-width", "96", "--video-height", "64", "--ref", "none"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=REPO, env=_env())
    assert done.returncode == 0, done.stderr[-3000:]
    assert "clip frames [0, 4, 7]" in done.stdout  # the first, the middle and the last of the 8
    image = np.asarray(imageio.imread(out))
    assert image.shape[:2] == (64, 3 * 96)
    panels = [image[:, k * 96:(k + 1) * 96].astype(int) for k in range(3)]
    assert np.abs(panels[0] - panels[2]).mean() > 0.5  # the body glided: the panels differ
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]


@pytest.mark.slow
def test_cli_refuses_a_bad_video_name(clip_file, tmp_path) -> None:
    out = tmp_path / "glide.avi"
    done = subprocess.run([sys.executable, "-m", "sim.play", str(clip_file), "--video", str(out)],
                          capture_output=True, text=True, timeout=120, cwd=REPO, env=_env())
    assert done.returncode == 2 and done.stderr.startswith("error: ") and ".mp4" in done.stderr
    assert not out.exists()


@pytest.mark.slow
def test_cli_falls_back_to_osmesa_when_egl_fails(clip_file, tmp_path) -> None:
    out = tmp_path / "glide.gif"
    env = dict(_env(), __EGL_VENDOR_LIBRARY_FILENAMES=str(tmp_path / "no_such_vendor.json"))  # glvnd finds no EGL
    cmd = [sys.executable, "-m", "sim.play", str(clip_file), "--video", str(out), "--frames", "2",
           "--video-width", "64", "--video-height", "48"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=REPO, env=env)
    assert done.returncode == 0, done.stderr[-3000:]
    assert out.is_file()
    if "retrying with MUJOCO_GL=osmesa" not in done.stderr:
        pytest.skip("could not make EGL fail on this machine (its libEGL ignores __EGL_VENDOR_LIBRARY_FILENAMES)")
    assert "EGL offscreen rendering failed" in done.stderr


# -- viewer ------------------------------------------------------------------------------------------
def test_playback_clock_pause_speed_and_loop() -> None:
    clock = Playback(n_frames=30, fps=30.0)
    assert clock.advance(0.5) == 15
    clock.on_key(KEY_SPACE)
    assert clock.paused and clock.advance(0.5) == 15
    clock.on_key(KEY_SPACE)
    clock.on_key(KEY_EQUAL)
    assert clock.speed == pytest.approx(1.25)
    assert clock.advance(0.4) == 0  # 0.5 s + 0.5 s at 1.25x = 1 s: looped to the start
    clock.on_key(KEY_MINUS)
    clock.on_key(KEY_KP_SUBTRACT)
    assert clock.speed == pytest.approx(0.8)


def test_frame_indices_play_in_real_time() -> None:
    np.testing.assert_array_equal(frame_indices(10, 30.0, 30.0, None), np.arange(10))
    np.testing.assert_array_equal(frame_indices(10, 30.0, 15.0, None), np.arange(0, 10, 2))
    np.testing.assert_array_equal(frame_indices(10, 30.0, 30.0, 4), np.arange(4))


def test_side_by_side() -> None:
    a = [np.zeros((4, 5, 3), np.uint8)] * 2
    assert side_by_side(a, a)[0].shape == (4, 10, 3)
    with pytest.raises(ValueError, match="as many frames on both sides, got 2 and 1"):
        side_by_side(a, a[:1])


@pytest.mark.skipif(
    not os.environ.get("DISPLAY") and shutil.which("xvfb-run") is None,
    reason="the interactive viewer (mujoco.viewer.launch_passive) needs a display; none here and xvfb-run is not installed",
)
@pytest.mark.slow
def test_viewer_opens_and_closes(clip_file) -> None:
    script = textwrap.dedent(
        f"""
        import time, mujoco.viewer
        from cosmo.data.clip import load_clip
        from sim import humanoid
        from sim.play import view, prepare
        model = humanoid.load_model()
        clip, ref = prepare(load_clip({str(clip_file)!r}), model, "positions")
        original = mujoco.viewer.launch_passive
        def launch(*a, **k):
            # stop after 2 s from the playback loop itself (closing from another thread
            # races the render loop under Xvfb)
            v = original(*a, **k)
            deadline, running = time.perf_counter() + 2.0, v.is_running
            v.is_running = lambda: running() and time.perf_counter() < deadline
            return v
        mujoco.viewer.launch_passive = launch
        view(model, clip, ref, (0.0, 0.0, 0.0))
        """
    )
    cmd = [sys.executable, "-c", script]
    if not os.environ.get("DISPLAY"):
        cmd = ["xvfb-run", "-a"] + cmd
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=REPO)
    assert done.returncode == 0, done.stderr[-3000:]
