"""BVH out: written clips read back by this project's reader and by an independent BVH library."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bvh import Bvh
from scipy.spatial.transform import Rotation

from cosmo.data.__main__ import main
from cosmo.data.bvh_export import bvh_text, write_bvh
from cosmo.data.clip import Clip, load_clip, save_clip
from cosmo.data.dataset import load_dataset
from cosmo.data.errors import MotionDataError
from cosmo.data.loader import load_motion
from cosmo.data.skeletons import CANONICAL_JOINTS

WALK = "dataset-2_walk_normal_003"


def independent_fk(path: Path) -> np.ndarray:
    """(T, 21, 3) Z-up metre positions of a BVH file by the `bvh` package's parse and our own
    forward kinematics written here from the file's channels (not cosmo.data's reader)."""
    mocap = Bvh(path.read_text())
    names = mocap.get_joints_names()
    parents = {n: (mocap.joint_parent(n).name if mocap.joint_parent(n) is not None else None) for n in names}
    frames = np.array(mocap.frames, dtype=np.float64)
    T = mocap.nframes
    world_rot, world_pos = {}, {}
    column = 0
    for n in names:
        channels = mocap.joint_channels(n)
        values = frames[:, column : column + len(channels)]
        column += len(channels)
        rot_axes = "".join(c[0] for c in channels if c.endswith("rotation"))
        rot_values = values[:, [i for i, c in enumerate(channels) if c.endswith("rotation")]]
        local = Rotation.from_euler(rot_axes.upper(), rot_values, degrees=True).as_matrix()
        offset = np.array(mocap.joint_offset(n))
        if parents[n] is None:
            world_pos[n] = values[:, :3] + offset
            world_rot[n] = local
        else:
            p = parents[n]
            world_pos[n] = world_pos[p] + np.einsum("tij,j->ti", world_rot[p], offset)
            world_rot[n] = world_rot[p] @ local
    y_up_cm = np.stack([world_pos[n] for n in CANONICAL_JOINTS], axis=1)
    assert y_up_cm.shape == (T, 21, 3)
    return np.stack([y_up_cm[..., 0], -y_up_cm[..., 2], y_up_cm[..., 1]], axis=-1) / 100.0


@pytest.fixture(scope="module")
def mocap_clip(small_dataset_path) -> Clip:
    ds = load_dataset(small_dataset_path)
    return ds.to_clip(ds.clip_index(WALK), str(small_dataset_path))


@pytest.mark.slow
def test_mocap_round_trip_within_a_millimetre(mocap_clip: Clip, tmp_path: Path) -> None:
    clip_path = save_clip(tmp_path / "walk.npz", mocap_clip)
    out = tmp_path / "walk.bvh"
    assert main(["export", str(clip_path), "--out", str(out)]) == 0
    truth = mocap_clip.positions.astype(np.float64)
    ours = load_motion(out)  # this project's reader: the canonical names are a built-in map
    assert ours.info["skeleton_map"] == "canonical" and ours.info["up_axis"] == "y" and ours.info["unit_m"] == 0.01
    assert ours.fps == mocap_clip.fps and ours.positions.shape == truth.shape
    assert np.abs(ours.positions - truth).max() < 1e-3
    theirs = independent_fk(out)
    assert np.abs(theirs - truth).max() < 1e-3
    text = out.read_text()
    assert "ROOT pelvis" in text and "JOINT r_toe" in text and f"Frames: {len(truth)}" in text


@pytest.mark.slow
def test_a_dataset_clip_exports_directly(small_dataset_path, tmp_path: Path) -> None:
    out = tmp_path / "d.bvh"
    assert main(["export", str(small_dataset_path), "--clip", WALK, "--out", str(out)]) == 0
    assert Bvh(out.read_text()).nframes > 100


@pytest.mark.slow
def test_generated_motion_exports_and_reads_back(mocap_clip: Clip, tmp_path: Path) -> None:
    """Constant bones (as the improved COSMO variant writes them): exact except the pelvis and chest,
    whose children a rigid BVH joint fits in the least-squares sense."""
    rng = np.random.default_rng(0)
    p = mocap_clip.positions.astype(np.float64).copy()
    p[1:] += rng.normal(0.0, 0.002, p[1:].shape).cumsum(axis=0) * 0.01  # a drift no mocap has
    path = write_bvh(tmp_path / "g.bvh", p, 30.0)
    back = independent_fk(path)
    assert np.isfinite(back).all() and np.abs(back[0] - p[0]).max() < 1e-6  # the rest frame is exact
    assert np.abs(back - p).max() < 0.05


def test_bad_export_input_is_a_clear_error_and_writes_nothing(mocap_clip: Clip, tmp_path: Path, capsys) -> None:
    p = mocap_clip.positions.astype(np.float64).copy()
    p[5, 3] = np.nan
    with pytest.raises(MotionDataError, match="NaN"):
        write_bvh(tmp_path / "nan.bvh", p, 30.0)
    with pytest.raises(MotionDataError, match=r"\(T, 21, 3\)"):
        bvh_text(p[:, :20], 30.0)
    clip_path = save_clip(tmp_path / "walk.npz", mocap_clip)
    assert main(["export", str(clip_path), "--out", str(tmp_path / "x.fbx")]) == 2
    assert "one of ['.bvh', '.npz']" in capsys.readouterr().err
    assert main(["export", str(clip_path), "--out", str(tmp_path / "again.npz")]) == 2
    assert "already a clip file" in capsys.readouterr().err
    assert main(["export", str(tmp_path / "missing.npz"), "--out", str(tmp_path / "m.bvh")]) == 2
    assert sorted(f.name for f in tmp_path.iterdir()) == ["walk.npz"]


@pytest.mark.slow
def test_the_humanoid_motion_exports_as_bvh_and_qpos(mocap_clip: Clip, tmp_path: Path, capsys) -> None:
    from sim.export import main as sim_export
    from sim.retarget import retarget_clip

    short = Clip(mocap_clip.positions[:40], mocap_clip.fps, "mocap", dict(mocap_clip.meta))
    retargeted = save_clip(tmp_path / "r.npz", retarget_clip(short).clip)
    assert sim_export([str(retargeted), "--out", str(tmp_path / "h.bvh")]) == 0
    assert Bvh((tmp_path / "h.bvh").read_text()).nframes == 40
    assert sim_export([str(retargeted), "--out", str(tmp_path / "h.npz")]) == 0
    q = np.load(tmp_path / "h.npz")
    clip = load_clip(retargeted)
    np.testing.assert_array_equal(q["qpos"], clip.qpos)
    assert len(q["qpos_names"]) == clip.qpos.shape[1] and len(q["qvel_names"]) == clip.qvel.shape[1] and float(q["fps"]) == 30.0
    raw = save_clip(tmp_path / "raw.npz", short)
    assert sim_export([str(raw), "--out", str(tmp_path / "no.bvh")]) == 2
    assert "retarget it first" in capsys.readouterr().err
    assert not (tmp_path / "no.bvh").exists()
