"""Play a clip on the humanoid: the interactive MuJoCo viewer, or a video rendered offscreen.

    python -m sim.play clip.npz                      # viewer: space = pause, + / - = speed
    python -m sim.play clip.npz --video out.mp4      # or out.gif; --fps, --video-width, --video-height, --frames
    python -m sim.play clip.npz --video strip.png    # a still: --frames (default 6) frames spread over the clip, side by side

A clip without qpos is retargeted on the fly (sim.retarget, default settings). The reference
joints are drawn as small spheres with thin bones: by default the IK targets the retargeter
used (rebuilt from meta["retarget"]), at the humanoid, or shifted by --ref-offset-m.

Offscreen rendering uses MUJOCO_GL=egl unless MUJOCO_GL is set; if EGL fails, the command line
says so and reruns itself with MUJOCO_GL=osmesa (MuJoCo picks its GL backend when it is first
imported, so the choice must precede `import mujoco`).

Side by side (policy vs reference): `render_frames(model, policy_qpos, second_qpos=reference_qpos,
second_offset_m=(0, 1, 0))` draws a second, tinted humanoid into the same scene; or render two
sequences separately and join them with `side_by_side(frames_a, frames_b)`.
"""

from __future__ import annotations

import os
import sys

_GL_FROM_USER = "MUJOCO_GL" in os.environ
if "mujoco" not in sys.modules:
    os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from cosmo.cli import cli_main, deprecated_alias
from cosmo.data.atomic import atomic_path
from cosmo.data.clip import Clip, load_clip
from cosmo.data.skeletons import CANONICAL_PARENTS
from cosmo.errors import CosmoPhysError
from sim import humanoid
from sim.retarget import RetargetError, make_targets, retarget_clip
from sim.retarget.kinematics import rest_body_positions
from sim.retarget.targets import target_frame_from_meta

REF_RGBA = (0.95, 0.25, 0.2, 1.0)
SECOND_RGBA = (0.35, 0.55, 0.95, 1.0)
VIDEO_SUFFIXES = (".mp4", ".gif")
#: --video as a still strip of frames instead of a video.
STRIP_SUFFIX = ".png"
STRIP_FRAMES = 6
"""Frames of a strip unless --frames says otherwise."""
#: GLFW key codes used by the viewer.
KEY_SPACE, KEY_MINUS, KEY_EQUAL, KEY_KP_SUBTRACT, KEY_KP_ADD = 32, 45, 61, 333, 334


class RenderError(CosmoPhysError, RuntimeError):
    """Offscreen rendering is not available (names the GL backend and what to try)."""


# -- drawing into a scene ------------------------------------------------------------------------
def add_reference(scene: mujoco.MjvScene, points_w: np.ndarray, radius_m: float = 0.025,
                  rgba=REF_RGBA, bones: bool = True) -> None:
    """Append spheres at `points_w` (21, 3) and thin capsules along the canonical bones."""
    rgba = np.asarray(rgba, dtype=np.float32)
    eye = np.eye(3).ravel()
    need = len(points_w) + (len(points_w) - 1 if bones else 0)
    if scene.ngeom + need > scene.maxgeom:
        raise RenderError(f"scene has room for {scene.maxgeom - scene.ngeom} more geoms, need {need}")
    for p in points_w:
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_SPHERE, np.array([radius_m, 0, 0]), np.asarray(p, float), eye, rgba)
        scene.ngeom += 1
    if bones:
        for j, parent in enumerate(CANONICAL_PARENTS):
            if parent < 0:
                continue
            g = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), eye, rgba)
            mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.35 * radius_m,
                                 np.asarray(points_w[parent], float), np.asarray(points_w[j], float))
            scene.ngeom += 1


def add_humanoid(model: mujoco.MjModel, data: mujoco.MjData, scene: mujoco.MjvScene, option: mujoco.MjvOption,
                 rgba=SECOND_RGBA) -> None:
    """Append the humanoid of `data` (its bodies only, not the floor) to the scene, tinted."""
    start = scene.ngeom
    mujoco.mjv_addGeoms(model, data, option, mujoco.MjvPerturb(), mujoco.mjtCatBit.mjCAT_DYNAMIC, scene)
    for i in range(start, scene.ngeom):
        scene.geoms[i].rgba = np.asarray(rgba, dtype=np.float32)


# -- offscreen ---------------------------------------------------------------------------------
def _camera(model: mujoco.MjModel, camera: str) -> mujoco.MjvCamera | str:
    if camera == "track":
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "track") < 0:
            raise RenderError("model has no camera named 'track'")
        return "track"
    if camera == "follow":
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        cam.trackbodyid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "pelvis")
        cam.distance, cam.azimuth, cam.elevation = 4.0, 135.0, -15.0
        return cam
    raise RenderError(f"unknown camera {camera!r}; use 'track' (the model's side view) or 'follow'")


def make_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """mujoco.Renderer, or a RenderError naming the GL backend and the alternative."""
    if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
        raise RenderError(
            f"{width}x{height} exceeds the model's offscreen buffer "
            f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}"
        )
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # the GL backends raise several unrelated types
        backend = os.environ.get("MUJOCO_GL", "")
        raise RenderError(
            f"offscreen rendering with MUJOCO_GL={backend!r} failed ({type(exc).__name__}: {exc}); "
            "set MUJOCO_GL=osmesa (software) or MUJOCO_GL=egl before starting Python"
        ) from exc


def render_frames(
    model: mujoco.MjModel,
    qpos_seq: np.ndarray,
    ref_positions: np.ndarray | None = None,
    *,
    width: int = 640,
    height: int = 480,
    camera: str = "track",
    ref_offset_m=(0.0, 0.0, 0.0),
    ref_radius_m: float = 0.025,
    second_qpos: np.ndarray | None = None,
    second_offset_m=(0.0, 0.0, 0.0),
    second_rgba=SECOND_RGBA,
    renderer: mujoco.Renderer | None = None,
) -> list[np.ndarray]:
    """RGB frames (height, width, 3) uint8 of the humanoid along `qpos_seq` (T, nq).

    ref_positions: (T, 21, 3) points drawn as spheres (+ bones), shifted by `ref_offset_m`.
    second_qpos: (T, nq) a second humanoid drawn into the same scene, shifted by
    `second_offset_m` and tinted (e.g. policy vs reference). The camera follows the first.
    """
    qpos_seq = np.asarray(qpos_seq, dtype=np.float64)
    if qpos_seq.ndim != 2 or qpos_seq.shape[1] != model.nq:
        raise ValueError(f"qpos_seq must be (T, {model.nq}), got {qpos_seq.shape}")
    n = qpos_seq.shape[0]
    for name, arr, shape in (("ref_positions", ref_positions, (n, 21, 3)), ("second_qpos", second_qpos, (n, model.nq))):
        if arr is not None and np.shape(arr) != shape:
            raise ValueError(f"{name} must be {shape} like qpos_seq, got {np.shape(arr)}")
    cam = _camera(model, camera)
    own = renderer is None
    renderer = make_renderer(model, width, height) if own else renderer
    option = mujoco.MjvOption()
    data = mujoco.MjData(model)
    data2 = mujoco.MjData(model) if second_qpos is not None else None
    frames = []
    try:
        for t in range(n):
            data.qpos[:] = qpos_seq[t]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=cam, scene_option=option)
            if data2 is not None:
                data2.qpos[:] = second_qpos[t]
                data2.qpos[:3] += np.asarray(second_offset_m, dtype=np.float64)
                mujoco.mj_kinematics(model, data2)
                add_humanoid(model, data2, renderer.scene, option, second_rgba)
            if ref_positions is not None:
                add_reference(renderer.scene, np.asarray(ref_positions[t], float) + np.asarray(ref_offset_m), ref_radius_m)
            frames.append(renderer.render().copy())
    finally:
        if own:
            renderer.close()
    return frames


def side_by_side(frames_a: list[np.ndarray], frames_b: list[np.ndarray]) -> list[np.ndarray]:
    """Frames joined left | right (same count and height)."""
    if len(frames_a) != len(frames_b):
        raise ValueError(f"need as many frames on both sides, got {len(frames_a)} and {len(frames_b)}")
    return [np.concatenate([a, b], axis=1) for a, b in zip(frames_a, frames_b)]


def write_video(path: Path, frames: list[np.ndarray], fps: float) -> Path:
    """Write .mp4 (H.264 via imageio-ffmpeg) or .gif atomically (temp file + rename)."""
    import imageio.v2 as imageio

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise RenderError(f"{path}: video must end in one of {VIDEO_SUFFIXES}")
    if not frames:
        raise RenderError("no frames to write")
    with atomic_path(path, suffix) as tmp:
        if suffix == ".mp4":
            with imageio.get_writer(tmp, format="FFMPEG", fps=fps, codec="libx264", macro_block_size=2,
                                    ffmpeg_log_level="error") as writer:
                for f in frames:
                    writer.append_data(f)
        else:
            imageio.mimsave(tmp, frames, format="GIF", duration=1000.0 / fps, loop=0)
    return path



def strip_indices(n_frames: int, count: int) -> np.ndarray:
    """`count` clip frames spread evenly from the first to the last (fewer for a shorter clip)."""
    return np.unique(np.round(np.linspace(0, n_frames - 1, min(count, n_frames))).astype(np.int64))


def write_strip(path: Path, frames: list[np.ndarray]) -> Path:
    """Write `frames` side by side, left to right, as one .png, atomically (temp file + rename)."""
    import imageio.v2 as imageio

    path = Path(path)
    if path.suffix.lower() != STRIP_SUFFIX:
        raise RenderError(f"{path}: a strip must end in {STRIP_SUFFIX}")
    if not frames:
        raise RenderError("no frames to write")
    with atomic_path(path, STRIP_SUFFIX) as tmp:
        imageio.imwrite(tmp, np.concatenate(frames, axis=1), format="PNG")
    return path


# -- clip helpers ------------------------------------------------------------------------------
def prepare(clip: Clip, model: mujoco.MjModel, ref: str) -> tuple[Clip, np.ndarray | None]:
    """(clip with qpos, retargeted on the fly if needed; reference points (T, 21, 3) or None)."""
    if clip.qpos is None:
        print("clip has no qpos: retargeting it first (sim.retarget defaults)", file=sys.stderr)
        clip = retarget_clip(clip, model=model).clip
    if clip.qpos.shape[1] != model.nq:
        raise RetargetError(f"clip qpos has {clip.qpos.shape[1]} columns, the humanoid nq = {model.nq}")
    if ref == "none":
        return clip, None
    if ref == "targets" and "retarget" in clip.meta and "targets" in clip.meta["retarget"]:
        frame = target_frame_from_meta(clip.meta["retarget"], clip.n_frames)
        return clip, make_targets(clip.positions, rest_body_positions(model), frame)
    return clip, np.asarray(clip.positions, dtype=np.float64)


def frame_indices(n_frames: int, clip_fps: float, out_fps: float, limit: int | None) -> np.ndarray:
    """Clip frames shown at `out_fps` in real time (nearest frame), at most `limit` of them."""
    idx = np.round(np.arange(0.0, n_frames, clip_fps / out_fps)).astype(np.int64)
    idx = idx[idx < n_frames]
    return idx[:limit] if limit is not None else idx


# -- interactive viewer ------------------------------------------------------------------------
@dataclass
class Playback:
    """Looping playback clock of the viewer: pause with space, speed with + / -."""

    n_frames: int
    fps: float
    speed: float = 1.0
    paused: bool = False
    time_s: float = 0.0

    def on_key(self, keycode: int) -> None:
        if keycode == KEY_SPACE:
            self.paused = not self.paused
        elif keycode in (KEY_EQUAL, KEY_KP_ADD):
            self.speed = min(self.speed * 1.25, 8.0)
        elif keycode in (KEY_MINUS, KEY_KP_SUBTRACT):
            self.speed = max(self.speed / 1.25, 1.0 / 16.0)

    def advance(self, wall_dt_s: float) -> int:
        """Move the clock by `wall_dt_s` of wall time; the frame to show (loops at the end)."""
        if not self.paused:
            self.time_s = (self.time_s + wall_dt_s * self.speed) % (self.n_frames / self.fps)
        return min(int(self.time_s * self.fps), self.n_frames - 1)


def view(model: mujoco.MjModel, clip: Clip, ref: np.ndarray | None, ref_offset_m) -> None:
    """Interactive, looping viewer (needs a display)."""
    import mujoco.viewer

    data = mujoco.MjData(model)
    clock = Playback(clip.n_frames, clip.fps)
    before = set(threading.enumerate())
    with mujoco.viewer.launch_passive(model, data, key_callback=clock.on_key) as viewer:
        ui_threads = [t for t in threading.enumerate() if t not in before]
        with viewer.lock():  # follow the character
            viewer.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            viewer.cam.trackbodyid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "pelvis")
            viewer.cam.distance, viewer.cam.azimuth, viewer.cam.elevation = 4.0, 135.0, -15.0
        last = time.perf_counter()
        while viewer.is_running():
            now = time.perf_counter()
            t = clock.advance(now - last)
            last = now
            with viewer.lock():
                data.qpos[:] = clip.qpos[t]
                mujoco.mj_forward(model, data)
                viewer.user_scn.ngeom = 0
                if ref is not None:
                    add_reference(viewer.user_scn, ref[t] + np.asarray(ref_offset_m))
            viewer.sync()
            time.sleep(max(0.0, 1.0 / 60.0 - (time.perf_counter() - now)))
    # the viewer's (daemon) UI thread tears GLFW down after close; let it finish before the
    # interpreter's exit handlers terminate GLFW under it (a crash at exit otherwise)
    for t in ui_threads:
        t.join(timeout=5.0)


# -- command line ------------------------------------------------------------------------------
def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m sim.play", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("clip", type=Path, help="clip file (.npz); retargeted on the fly if it has no qpos")
    p.add_argument("--video", type=Path, help="render offscreen to this .mp4 or .gif instead of opening the viewer; "
                   f"or to a {STRIP_SUFFIX}: a still of --frames frames spread over the clip, side by side")
    p.add_argument("--fps", type=float, help="video frame rate (default: the clip's; real-time playback)")
    p.add_argument("--video-width", type=int, default=640, help="video width in pixels (even)")
    p.add_argument("--video-height", type=int, default=480, help="video height in pixels (even)")
    p.add_argument("--frames", type=int, help=f"render at most this many video frames (a strip: this many, default {STRIP_FRAMES})")
    p.add_argument("--camera", choices=("track", "follow"), default="track",
                   help="track: the model's side-view camera on the centre of mass; follow: orbit camera on the pelvis")
    p.add_argument("--ref", choices=("targets", "positions", "none"), default="targets",
                   help="reference joints drawn: the IK targets, the clip's raw positions, or none")
    p.add_argument("--ref-offset-m", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("DX", "DY", "DZ"),
                   help="shift of the reference joints (m), e.g. 0.8 0 0 to draw them beside the humanoid")
    for old, new in RENAMED_OPTIONS.items():
        deprecated_alias(p, old, new)
    return p


#: Options renamed for one name per concept across the commands (imitation.evaluate's --video-width)
#: and a unit suffix; the old names still work, with a warning.
RENAMED_OPTIONS = {"--width": "--video-width", "--height": "--video-height", "--ref-offset": "--ref-offset-m"}


def _check_video_args(args: argparse.Namespace) -> None:
    if args.video.suffix.lower() not in (*VIDEO_SUFFIXES, STRIP_SUFFIX):
        raise RenderError(f"--video must end in one of {(*VIDEO_SUFFIXES, STRIP_SUFFIX)}, got {args.video}")
    if args.video_width < 16 or args.video_height < 16 or args.video_width % 2 or args.video_height % 2:
        raise RenderError(f"--video-width and --video-height must be even and >= 16, got {args.video_width}x{args.video_height}")
    if args.frames is not None and args.frames < 1:
        raise RenderError(f"--frames must be >= 1, got {args.frames}")
    if args.fps is not None and not args.fps > 0:
        raise RenderError(f"--fps must be > 0, got {args.fps}")


@cli_main
def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = _parser().parse_args(argv)
    if args.video is not None:
        _check_video_args(args)
    model = humanoid.load_model(scene=True)
    clip, ref = prepare(load_clip(args.clip), model, args.ref)
    if args.video is None:
        view(model, clip, ref, args.ref_offset_m)
        return 0
    fps = args.fps if args.fps is not None else clip.fps
    strip = args.video.suffix.lower() == STRIP_SUFFIX
    idx = (strip_indices(clip.n_frames, args.frames or STRIP_FRAMES) if strip else frame_indices(clip.n_frames, clip.fps, fps, args.frames))
    try:
        renderer = make_renderer(model, args.video_width, args.video_height)
    except RenderError as exc:
        if _GL_FROM_USER or os.environ.get("MUJOCO_GL") != "egl":
            raise
        print(f"sim.play: EGL offscreen rendering failed ({exc.__cause__}); retrying with MUJOCO_GL=osmesa",
              file=sys.stderr)
        env = dict(os.environ, MUJOCO_GL="osmesa", PYOPENGL_PLATFORM="osmesa")  # mujoco.egl set it to egl
        os.execve(sys.executable, [sys.executable, "-m", "sim.play", *argv], env)
    try:
        frames = render_frames(
            model, clip.qpos[idx], None if ref is None else ref[idx], width=args.video_width, height=args.video_height,
            camera=args.camera, ref_offset_m=args.ref_offset_m, renderer=renderer,
        )
    finally:
        renderer.close()
    if strip:
        write_strip(args.video, frames)
        print(f"wrote {args.video}: clip frames {idx.tolist()} side by side, each {args.video_width}x{args.video_height}")
        return 0
    write_video(args.video, frames, fps)
    print(f"wrote {args.video}: {len(frames)} frames at {fps:g} fps, {args.video_width}x{args.video_height}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
