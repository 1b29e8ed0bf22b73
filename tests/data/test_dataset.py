"""The dataset built from every real file in ../shared/mocap."""


import numpy as np
import pytest

from cosmo.data.__main__ import main
from cosmo.data.build import BuildOptions, build_dataset, discover
from cosmo.data.clip import load_clip
from cosmo.data.dataset import load_dataset
from cosmo.data.errors import DatasetError
from cosmo.data.fk import bone_lengths
from cosmo.data.skeletons import CANONICAL_JOINTS, CANONICAL_PARENTS, FOOT_JOINTS, JOINT_INDEX

FEET = [j for pair in FOOT_JOINTS.values() for j in pair]


@pytest.fixture(scope="module")
def ds(bandai_dir, cmu_dir):
    return build_dataset([bandai_dir, cmu_dir], BuildOptions(progress=False, workers=2))


@pytest.mark.slow
def test_every_real_file_parses(ds, bandai_dir, cmu_dir):
    n_bandai = len(list(bandai_dir.glob("*.bvh")))
    assert n_bandai == 532
    assert ds.meta["failures"] == []
    assert ds.n_clips == len(discover([bandai_dir, cmu_dir])) == 532 + 5 + 1
    assert ds.fps == 30.0 and ds.positions.dtype == np.float32
    maps = {c["skeleton_map"] for c in ds.meta["clips"]}
    assert maps == {"bandai_namco", "cmu_bvh", "cmu_131", "cmu_asf"}
    # names are source stems; the BVH and AMC of 01_01 get unique names
    assert "dataset-2_walk_normal_001" in set(ds.names)
    assert {"01_01_bvh", "01_01_amc"} <= set(ds.names)


def single_segment_bones(clip_map: str) -> list[int]:
    """Canonical bones (child index) that are one source bone in this skeleton: the
    ASF's neck-head spans two bones (lowerneck, upperneck), everything else is one."""
    bones = list(range(1, 21))
    if clip_map == "cmu_asf":
        bones.remove(JOINT_INDEX["head"])
    return bones


@pytest.mark.slow
def test_bone_lengths_are_constant_within_a_millimetre(ds):
    for i in range(ds.n_clips):
        bl = bone_lengths(ds.clip_positions(i).astype(np.float64), CANONICAL_PARENTS)
        keep = [b - 1 for b in single_segment_bones(ds.meta["clips"][i]["skeleton_map"])]
        spread = bl[:, keep].max(axis=0) - bl[:, keep].min(axis=0)
        assert spread.max() < 1e-3, (ds.names[i], CANONICAL_JOINTS[keep[int(spread.argmax())] + 1], spread.max())


@pytest.mark.slow
def test_feet_on_the_ground_and_adult_pelvis_height(ds):
    for i in range(ds.n_clips):
        p = ds.clip_positions(i)
        lowest = p[:, FEET, 2].min(axis=1)
        contact = ds.clip_contacts(i)
        # on frames with a planted foot, the lowest foot point is on the ground (not only
        # the percentile that defines the ground)
        planted = np.median(lowest[contact.any(axis=1)])
        assert -0.005 < planted < 0.035, (ds.names[i], planted)
        assert np.mean(lowest < -0.02) < 0.05, ds.names[i]  # real toe dips are rare (CMU 131_02 dips 5 cm)
        # a standing frame: both feet planted
        both = contact.all(axis=1)
        if both.any():
            pelvis = np.median(p[both, JOINT_INDEX["pelvis"], 2])
            assert 0.75 < pelvis < 1.15, (ds.names[i], pelvis)
        head = np.median(p[:, JOINT_INDEX["head"], 2] - lowest)
        assert 1.2 < head < 1.8, (ds.names[i], head)


def test_labels_from_bandai_json(ds):
    i = ds.clip_index("dataset-2_walk-turn-left_elderly_003")
    assert (ds.content[i], ds.style[i]) == ("walk-turn-left", "elderly")
    assert set(ds.style[ds.content == "run"]) == {"active", "elderly", "exhausted", "feminine", "masculine", "normal", "youthful"}
    j = ds.clip_index("12_01_walk")
    assert ds.content[j] == "walk"


@pytest.mark.slow
def test_split_is_by_take_deterministic_and_recorded(ds, bandai_dir):
    ref, train = set(ds.names[ds.indices("ref")]), set(ds.names[ds.indices("train")])
    assert ref and train and not (ref & train) and len(ref) + len(train) == ds.n_clips
    # every Bandai (content, style) group keeps training data and gives the bank some
    for content in ("walk", "run", "wave-both-hands"):
        for style in ("normal", "elderly"):
            group = (ds.content == content) & (ds.style == style)
            assert 0 < np.sum(group & (ds.split == "ref")) < group.sum()
    assert "sha256" in ds.meta["split_rule"]
    again = build_dataset([bandai_dir], BuildOptions(progress=False, workers=1))
    same = {n: s for n, s in zip(ds.names, ds.split)}
    assert all(same[n] == s for n, s in zip(again.names, again.split))


def test_windows_never_cross_clips(ds):
    idx = ds.window_index("train", length=120, stride=40)
    w = ds.windows(idx)
    assert w.shape == (len(idx), 120, 21, 3)
    lengths = ds.clip_lengths()
    assert np.all(idx[:, 1] + 120 <= lengths[idx[:, 0]])
    assert set(idx[:, 0]) <= set(ds.indices("train"))
    c, s = idx[7]
    np.testing.assert_array_equal(w[7], ds.clip_positions(c)[s : s + 120])
    with pytest.raises(DatasetError, match="past the end"):
        ds.windows(np.array([[c, lengths[c] - 10]]))
    with pytest.raises(DatasetError, match="unknown split"):
        ds.indices("test")


@pytest.mark.slow
def test_save_load_and_clip_lookup(ds, tmp_path):
    path = ds.save(tmp_path / "d.npz")
    back = load_dataset(path)
    np.testing.assert_array_equal(back.positions, ds.positions)
    assert list(back.names) == list(ds.names) and back.meta["split_rule"] == ds.meta["split_rule"]
    with pytest.raises(DatasetError, match=r"close names: \[.*'dataset-2_walk_normal_01"):
        back.clip_index("dataset-2_walk_normal_01")


def test_bad_dataset_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="cosmo.data build"):
        load_dataset(tmp_path / "none.npz")
    np.savez(tmp_path / "bad.npz", positions=np.zeros((3, 21, 3)))
    with pytest.raises(DatasetError, match="missing key"):
        load_dataset(tmp_path / "bad.npz")


@pytest.mark.slow
def test_cli_build_info_export(bandai_dir, cmu_dir, tmp_path, capsys):
    broken = tmp_path / "in" / "broken.bvh"
    broken.parent.mkdir()
    broken.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n")
    out = tmp_path / "d.npz"
    files = [str(p) for p in sorted(bandai_dir.glob("dataset-2_walk_normal_00*.bvh"))]
    assert main(["build", *files, str(cmu_dir / "02_01.bvh"), str(broken.parent), "--out", str(out), "--workers", "1"]) == 0
    text = capsys.readouterr()
    assert "FAILED" in text.err and "broken.bvh" in text.err and "no MOTION section" in text.err
    assert "1 file(s) failed" in text.out
    meta = load_dataset(out).meta
    assert meta["failures"][0]["file"].endswith("broken.bvh")
    # --strict makes it fatal and writes nothing
    strict_out = tmp_path / "strict.npz"
    assert main(["build", str(broken.parent), *files, "--out", str(strict_out), "--strict", "--workers", "1"]) == 2
    assert not strict_out.exists()
    assert main(["info", str(out)]) == 0
    info = capsys.readouterr().out
    assert "clips: 10" in info and "hours:" in info and "split train" in info and "l_knee" in info
    clip_path = tmp_path / "walk.npz"
    assert main(["export", str(out), "--clip", "dataset-2_walk_normal_003", "--out", str(clip_path)]) == 0
    clip = load_clip(clip_path)
    assert clip.method == "mocap" and clip.meta["clip"] == "dataset-2_walk_normal_003" and clip.contacts is not None
    assert main(["export", str(out), "--clip", "nope", "--out", str(tmp_path / "x.npz")]) == 2
    assert "no clip named 'nope'" in capsys.readouterr().err
    assert main(["build", str(tmp_path / "missing"), "--out", str(tmp_path / "y.npz")]) == 2
