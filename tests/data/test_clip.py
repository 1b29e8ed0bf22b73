
import numpy as np
import pytest

from cosmo.data.clip import Clip, load_clip, save_clip
from cosmo.data.errors import ClipFormatError
from cosmo.data.skeletons import CANONICAL_JOINTS, CANONICAL_PARENTS


def make_clip(n=10, **kw):
    rng = np.random.default_rng(0)
    return Clip(rng.normal(size=(n, 21, 3)).astype(np.float32), 30.0, "mocap", {"seed": 1}, **kw)


def write_raw(path, **arrays):
    base = {
        "positions": np.zeros((5, 21, 3), np.float32),
        "fps": np.asarray(30.0),
        "joint_names": np.array(CANONICAL_JOINTS),
        "parents": CANONICAL_PARENTS,
        "method": np.asarray("cosmo"),
        "meta": np.asarray("{}"),
    }
    base.update(arrays)
    base = {k: v for k, v in base.items() if v is not None}
    np.savez(path, **base)
    return path


def test_round_trip_with_optional_keys(tmp_path):
    clip = make_clip(contacts=np.zeros((10, 2), bool), qpos=np.zeros((10, 55)), qvel=np.zeros((10, 54)))
    out = save_clip(tmp_path / "c.npz", clip)
    back = load_clip(out)
    np.testing.assert_array_equal(back.positions, clip.positions)
    assert back.fps == 30.0 and back.method == "mocap" and back.meta == {"seed": 1}
    assert back.qpos.shape == (10, 55) and back.contacts.dtype == bool
    assert [p.name for p in tmp_path.iterdir()] == ["c.npz"]  # no temporary left behind


@pytest.mark.parametrize(
    "arrays, match",
    [
        ({"positions": np.zeros((5, 20, 3), np.float32)}, r"'positions' must have shape \[T, 21, 3\], got \[5, 20, 3\]"),
        ({"positions": np.full((5, 21, 3), np.nan, np.float32)}, r"'positions' has NaN/inf \(first at frame 0, joint pelvis\)"),
        ({"fps": None}, r"missing key\(s\) \['fps'\]"),
        ({"joint_names": np.array(["hips"] + list(CANONICAL_JOINTS[1:]))}, r"'joint_names'.*unknown: \['hips'\]"),
        ({"parents": np.zeros(21, int)}, r"'parents' must be"),
        ({"meta": np.asarray("{not json")}, r"'meta' is not valid JSON"),
        ({"fps": np.asarray(-1.0)}, r"'fps' must be a positive scalar"),
        ({"qpos": np.zeros((5, 3))}, r"'qpos' and 'qvel' come together"),
        ({"qpos": np.zeros((4, 3)), "qvel": np.zeros((4, 3))}, r"'qpos' must be float \[T=5, n\]"),
        ({"contacts": np.zeros((5, 3), bool)}, r"'contacts' must be bool \[T=5, 2\]"),
        ({"velocity": np.zeros(3)}, r"unknown key\(s\) \['velocity'\]"),
    ],
)
def test_load_names_the_bad_key(tmp_path, arrays, match):
    with pytest.raises(ClipFormatError, match=match):
        load_clip(write_raw(tmp_path / "bad.npz", **arrays))


def test_not_an_npz_and_missing(tmp_path):
    f = tmp_path / "junk.npz"
    f.write_text("hello")
    with pytest.raises(ClipFormatError, match="not a readable"):
        load_clip(f)
    with pytest.raises(FileNotFoundError, match="missing.npz"):
        load_clip(tmp_path / "missing.npz")


def test_bad_clip_is_refused_before_writing_and_old_file_survives(tmp_path):
    out = save_clip(tmp_path / "c.npz", make_clip())
    before = out.read_bytes()
    with pytest.raises(ClipFormatError, match=r"'positions' has NaN/inf \(first at frame 0, joint pelvis\)"):
        Clip(np.full((3, 21, 3), np.nan, np.float32), 30.0, "cosmo")
    clip = make_clip()
    clip.positions = np.zeros((3, 7, 3), np.float32)  # corrupted after construction
    with pytest.raises(ClipFormatError, match=r"'positions' must have shape \[T, 21, 3\], got \[3, 7, 3\]"):
        save_clip(out, clip)
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.npz"]
