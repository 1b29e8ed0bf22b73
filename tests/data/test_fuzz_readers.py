"""Fuzzing the readers (hypothesis): truncated, bit-flipped, non-finite, huge, deeply nested and
lying inputs made from real files give only this project's named errors (MotionDataError and
its subclasses), each within a time bound, and never a result with NaN in it."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cosmo.data.clip import load_clip, save_clip
from cosmo.data.errors import ClipFormatError, MotionDataError
from cosmo.data.loader import load_motion
from cosmo.data.skeletons import load_map

FUZZ = settings(max_examples=40, deadline=5000, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
NUMBER = re.compile(rb"-?\d+\.\d+")


def first_frames(bvh: bytes, n: int) -> bytes:
    """A real BVH cut to its first n frames (small enough to fuzz quickly)."""
    head, motion = bvh.split(b"MOTION", 1)
    lines = motion.strip().splitlines()
    frames = [ln for ln in lines if ln and (ln[:1].isdigit() or ln[:1] in b"-.")]
    return head + b"MOTION\nFrames: %d\nFrame Time: 0.0333333\n" % n + b"\n".join(frames[:n]) + b"\n"


@pytest.fixture(scope="module")
def seeds(mocap: Path, tmp_path_factory) -> dict[str, bytes]:
    bandai = sorted((mocap / "bandai_namco_2").glob("dataset-2_walk_normal_00*.bvh"))[0]
    return {"bvh": first_frames(bandai.read_bytes(), 12)}


mutation = st.one_of(
    st.tuples(st.just("truncate"), st.floats(0.0, 1.0)),
    st.tuples(st.just("flip"), st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 255)), min_size=1, max_size=8)),
    st.tuples(st.just("number"), st.tuples(st.floats(0.0, 1.0), st.sampled_from([b"nan", b"inf", b"-inf", b"1e308", b"-1e308", b"1e-320", b"99999999999999999999"]))),
    st.tuples(st.just("frames"), st.sampled_from([0, 1, 2, 11, 13, 1000, -5, 10**12])),
    st.tuples(st.just("nest"), st.integers(50, 2000)),
)


def mutate(data: bytes, m) -> bytes:
    kind, arg = m
    if kind == "truncate":
        return data[: int(arg * len(data))]
    if kind == "flip":
        b = bytearray(data)
        for where, value in arg:
            b[min(int(where * len(b)), len(b) - 1)] = value
        return bytes(b)
    if kind == "number":
        where, token = arg
        hits = list(NUMBER.finditer(data))
        hit = hits[min(int(where * len(hits)), len(hits) - 1)]
        return data[: hit.start()] + token + data[hit.end() :]
    if kind == "frames":
        return re.sub(rb"Frames: \d+", b"Frames: %d" % arg, data)
    # deep nesting: a chain of joints far deeper than any skeleton, spliced in after the root's channels
    chain = b"".join(b"JOINT j%d\n{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n" % k for k in range(arg))
    chain += b"End Site\n{\nOFFSET 0 1 0\n}\n" + b"}\n" * arg
    at = data.index(b"CHANNELS 6")
    at = data.index(b"\n", at) + 1
    return data[:at] + chain + data[at:]


def only_named_errors(call, folder: Path) -> None:
    """The call gives a named error or a finite result, and leaves `folder` as it was."""
    before = sorted(p.name for p in folder.iterdir())
    try:
        result = call()
    except MotionDataError:
        result = None
    positions = getattr(result, "positions", None)
    if positions is not None:
        assert np.all(np.isfinite(positions)), "a reader returned non-finite positions"
    assert sorted(p.name for p in folder.iterdir()) == before, "a reader left files behind"


@pytest.mark.slow
@FUZZ
@given(m=mutation)
def test_bvh_reader_fuzz(seeds, tmp_path_factory, m) -> None:
    path = tmp_path_factory.mktemp("fuzz") / "x.bvh"
    path.write_bytes(mutate(seeds["bvh"], m))
    only_named_errors(lambda: load_motion(path), path.parent)


@pytest.mark.slow
@FUZZ
@given(m=mutation.filter(lambda m: m[0] in ("truncate", "flip", "number")), target=st.sampled_from(["asf", "amc"]))
def test_asf_amc_reader_fuzz(mocap: Path, tmp_path_factory, m, target) -> None:
    amc = sorted((mocap / "cmu" / "asf_amc").rglob("*.amc"))[0]
    asf = sorted(amc.parent.glob("*.asf"))[0]
    folder = tmp_path_factory.mktemp("fuzz_amc")
    short_amc = b"".join(amc.read_bytes().splitlines(keepends=True)[: 3 + 30 * 30])  # the header and ~30 frames
    (folder / asf.name).write_bytes(mutate(asf.read_bytes(), m) if target == "asf" else asf.read_bytes())
    (folder / amc.name).write_bytes(mutate(short_amc, m) if target == "amc" else short_amc)
    only_named_errors(lambda: load_motion(folder / amc.name), folder)


@pytest.mark.slow
@FUZZ
@given(m=st.tuples(st.just("flip"), st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 255)), min_size=1, max_size=6)) | st.tuples(st.just("truncate"), st.floats(0.0, 1.0)))
def test_clip_reader_fuzz(small_dataset_path: Path, tmp_path_factory, m) -> None:
    from cosmo.data.dataset import load_dataset

    folder = tmp_path_factory.mktemp("fuzz_clip")
    ds = load_dataset(small_dataset_path)
    good = save_clip(folder / "good.npz", ds.to_clip(0))
    bad = folder / "bad.npz"
    bad.write_bytes(mutate(good.read_bytes(), m))
    only_named_errors(lambda: load_clip(bad), folder)


@FUZZ
@given(doc=st.recursive(st.none() | st.booleans() | st.floats(allow_nan=True) | st.text(max_size=8),
                        lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=30))
@pytest.mark.slow
def test_map_reader_fuzz(tmp_path_factory, doc) -> None:
    path = tmp_path_factory.mktemp("fuzz_map") / "m.json"
    path.write_text(json.dumps({"name": "x", "joints": doc}))
    only_named_errors(lambda: load_map(path), path.parent)


@pytest.mark.slow
@pytest.mark.parametrize("method_field", [256, 8, 99])  # unknown, deflate on stored bytes, unsupported
def test_a_clip_archive_with_a_flipped_compression_method_is_a_named_error(small_dataset_path: Path, tmp_path: Path,
                                                                          method_field: int) -> None:
    """Found by the fuzzer on a fresh clone: zipfile raised NotImplementedError for an unknown
    compression method (and zlib.error for a stored member declared deflated)."""
    import struct

    from cosmo.data.dataset import load_dataset
    from cosmo.data.errors import DatasetError

    good = save_clip(tmp_path / "good.npz", load_dataset(small_dataset_path).to_clip(0))
    data = bytearray(good.read_bytes())
    at = data.find(b"PK\x01\x02")  # the first central-directory entry: its compression method at +10
    data[at + 10 : at + 12] = struct.pack("<H", method_field)
    bad = tmp_path / "bad.npz"
    bad.write_bytes(bytes(data))
    with pytest.raises(ClipFormatError, match="bad.npz: not a readable .npz clip file"):
        load_clip(bad)
    bad_ds = tmp_path / "bad_ds.npz"
    bad_ds.write_bytes(bytes(data))
    with pytest.raises(DatasetError, match="not a readable dataset file"):
        load_dataset(bad_ds)


def test_a_channel_value_that_overflows_in_conversion_is_a_named_error(seeds, tmp_path: Path) -> None:
    """1e308 is a finite number, so the reader takes it, but the unit scaling and the forward
    kinematics turn it into inf: the loader names the joint and frame (Hypothesis found this)."""
    data = seeds["bvh"]
    lines = data.split(b"\n")
    first = lines.index(next(line for line in lines if line.startswith(b"Frame Time"))) + 1
    values = lines[first].split()
    values[7] = b"1e308"  # the hips' Y position channel of frame 0
    lines[first] = b" ".join(values)
    path = tmp_path / "overflow.bvh"
    path.write_bytes(b"\n".join(lines))
    with pytest.raises(MotionDataError, match=r"at frame \d+ is .* after conversion \(not finite or beyond 10000 m\)"):
        load_motion(path)
