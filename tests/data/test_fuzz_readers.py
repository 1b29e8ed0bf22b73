"""Fuzzing the readers (hypothesis): truncated, bit-flipped, non-finite, huge, deeply nested and
lying inputs made from real files give only this project's named errors (MotionDataError and
its subclasses), each within a time bound, and never a result with NaN in it.

Where the damage is one a reader can see, it must see it: a BVH whose "Frames:" line disagrees
with its data, and a file cut so that a value is lost, are the reader's named error; a cut that
loses only whitespace reads. A cut is unseen only where the text left is itself a whole file: cut
inside the last value of the file, or for AMC, which has no frame count, inside or just after the
last value of a frame. The examples are fixed (derandomize, no example database) and every case
the fuzzer has found is kept as an @example."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from cosmo.data.clip import load_clip, save_clip
from cosmo.data.errors import AsfAmcParseError, BVHParseError, ClipFormatError, MotionDataError
from cosmo.data.loader import load_motion
from cosmo.data.skeletons import load_map

FUZZ = settings(max_examples=40, deadline=5000, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
NUMBER = re.compile(rb"-?\d+\.\d+")
TOKEN = re.compile(rb"\S+")


def first_frames(bvh: bytes, n: int, header: int | None = None) -> bytes:
    """A real BVH cut to its first n frames (small enough to fuzz quickly), its header saying
    `header` frames (default n)."""
    head, motion = bvh.split(b"MOTION", 1)
    lines = motion.strip().splitlines()
    frames = [ln for ln in lines if ln and (ln[:1].isdigit() or ln[:1] in b"-.")]
    assert len(frames) >= n
    return head + b"MOTION\nFrames: %d\nFrame Time: 0.0333333\n" % (n if header is None else header) + b"\n".join(frames[:n]) + b"\n"


class Seeds(dict):
    """The seed files by name (a short repr, so that a failing example prints readably)."""

    def __repr__(self) -> str:
        return f"Seeds({sorted(self)})"


@pytest.fixture(scope="module")
def seeds(mocap: Path) -> Seeds:
    bandai = sorted((mocap / "bandai_namco_2").glob("dataset-2_walk_normal_00*.bvh"))[0].read_bytes()
    amc = sorted((mocap / "cmu" / "asf_amc").rglob("*.amc"))[0]
    asf = sorted(amc.parent.glob("*.asf"))[0]
    whole = amc.read_bytes()
    frame_31 = re.search(rb"(?m)^31\s*$", whole)
    assert frame_31 is not None
    return Seeds(bandai=bandai, bvh=first_frames(bandai, 12), asf=asf.read_bytes(), amc=whole[: frame_31.start()],
                 asf_name=asf.name.encode(), amc_name=amc.name.encode())


mutation = st.one_of(
    st.tuples(st.just("flip"), st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 255)), min_size=1, max_size=8)),
    st.tuples(st.just("number"), st.tuples(st.floats(0.0, 1.0), st.sampled_from([b"nan", b"inf", b"-inf", b"1e308", b"-1e308", b"1e-320", b"99999999999999999999"]))),
    st.tuples(st.just("nest"), st.integers(50, 2000)),
)
#: Where to cut: a fraction of the file, or bytes from the start of its last token or last line.
CUT = st.floats(0.0, 1.0) | st.tuples(st.sampled_from(["token", "line"]), st.integers(-40, 40))


def mutate(data: bytes, m) -> bytes:
    kind, arg = m
    if kind == "truncate":
        return data[: int(arg * len(data))]
    if kind == "flip":
        b = bytearray(data)
        for where, value in arg:
            b[min(int(where * len(b)), len(b) - 1)] = value
        return bytes(b)
    if kind == "field":  # bytes written at an offset from the first occurrence of a marker
        marker, offset, value = arg
        at = data.index(marker) + offset
        return data[:at] + value + data[at + len(value) :]
    if kind == "number":
        where, token = arg
        hits = list(NUMBER.finditer(data))
        hit = hits[min(int(where * len(hits)), len(hits) - 1)]
        return data[: hit.start()] + token + data[hit.end() :]
    # deep nesting: a chain of joints far deeper than any skeleton, spliced in after the root's channels
    chain = b"".join(b"JOINT j%d\n{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n" % k for k in range(arg))
    chain += b"End Site\n{\nOFFSET 0 1 0\n}\n" + b"}\n" * arg
    at = data.index(b"CHANNELS 6")
    at = data.index(b"\n", at) + 1
    return data[:at] + chain + data[at:]


def cut_at(data: bytes, where) -> int:
    """The byte a CUT draw points at."""
    if isinstance(where, float):
        return int(where * len(data))
    anchor, shift = where
    base = list(TOKEN.finditer(data))[-1].start() if anchor == "token" else data.rstrip().rfind(b"\n") + 1
    return min(max(base + shift, 0), len(data))


def what_a_cut_loses(data: bytes, cut: int, silent_ends: set[int]) -> str:
    """"nothing" when the cut drops whitespace only; "unseen" when the last token it keeps (whole
    or cut short) starts at one of `silent_ends`, the last value of the file or of a frame where
    the format cannot tell that what follows is missing; else "values"."""
    tokens = list(TOKEN.finditer(data))
    if cut >= tokens[-1].end():
        return "nothing"
    kept = [t.start() for t in tokens if t.start() < cut]
    return "unseen" if kept and kept[-1] in silent_ends else "values"


def amc_frame_ends(amc: bytes) -> set[int]:
    """Where the last value of each frame of an AMC text starts (its last token, and each token
    just before a frame number but the first)."""
    starts = [m.start() for m in TOKEN.finditer(amc)]
    frames = [m.start() for m in re.finditer(rb"(?m)^\d+[ \t]*\r?$", amc)][1:]
    ends = {max(s for s in starts if s < f) for f in frames}
    return ends | {starts[-1]}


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


def demand(loss: str, call, error: type[MotionDataError], path: Path) -> None:
    """A cut that loses values is `error`, naming the file; one that loses nothing reads; an unseen
    one may do either."""
    if loss == "values":
        with pytest.raises(error, match=re.escape(path.name)):
            call()
    elif loss == "nothing":
        assert np.all(np.isfinite(call().positions))
    else:
        only_named_errors(call, path.parent)


@pytest.mark.slow
@FUZZ
@given(m=mutation)
@example(m=("number", (0.5, b"1e308")))  # found: finite in the file, inf after the unit scaling and FK
@example(m=("number", (0.0, b"1e308")))
@example(m=("nest", 2000))
def test_bvh_reader_fuzz(seeds, tmp_path_factory, m) -> None:
    path = tmp_path_factory.mktemp("fuzz") / "x.bvh"
    path.write_bytes(mutate(seeds["bvh"], m))
    only_named_errors(lambda: load_motion(path), path.parent)


@pytest.mark.slow
@FUZZ
@given(header=st.integers(-5, 10**13), frames=st.integers(1, 24))
@example(header=0, frames=12)
@example(header=1, frames=12)
@example(header=2, frames=12)
@example(header=11, frames=12)
@example(header=13, frames=12)
@example(header=1000, frames=12)
@example(header=-5, frames=12)
@example(header=10**12, frames=12)
@example(header=12, frames=11)
@example(header=12, frames=13)
def test_a_bvh_whose_frame_count_lies_is_a_named_error(seeds, tmp_path_factory, header: int, frames: int) -> None:
    assume(header != frames)
    path = tmp_path_factory.mktemp("fuzz") / "x.bvh"
    path.write_bytes(first_frames(seeds["bandai"], frames, header))
    with pytest.raises(BVHParseError, match=rf"x\.bvh: (header says Frames: {header} but the motion block has {frames} data"
                                            rf"|Frames must be at least 1, got {header})"):
        load_motion(path)


@pytest.mark.slow
@FUZZ
@given(where=CUT)
@example(where=0.0)
@example(where=0.5)
@example(where=1.0)
@example(where=("token", -1))  # the last value gone, the whitespace before it kept
@example(where=("token", 0))
@example(where=("token", 1))  # inside the last value: unseen
@example(where=("token", 40))
@example(where=("line", 0))  # the last frame gone, the header still says 12
@example(where=("line", -1))
def test_a_cut_bvh_is_a_named_error_unless_the_cut_is_unseen(seeds, tmp_path_factory, where) -> None:
    data = seeds["bvh"]
    cut = cut_at(data, where)
    path = tmp_path_factory.mktemp("fuzz") / "x.bvh"
    path.write_bytes(data[:cut])
    demand(what_a_cut_loses(data, cut, {list(TOKEN.finditer(data))[-1].start()}), lambda: load_motion(path), BVHParseError, path)


def asf_amc_pair(seeds, folder: Path, asf: bytes | None = None, amc: bytes | None = None) -> Path:
    (folder / seeds["asf_name"].decode()).write_bytes(seeds["asf"] if asf is None else asf)
    (folder / seeds["amc_name"].decode()).write_bytes(seeds["amc"] if amc is None else amc)
    return folder / seeds["amc_name"].decode()


@pytest.mark.slow
@FUZZ
@given(m=mutation.filter(lambda m: m[0] in ("flip", "number")), target=st.sampled_from(["asf", "amc"]))
@example(m=("flip", [(0.4918318363868236, 10)]), target="asf")  # a bone's `name` left without its value (IndexError)
@example(m=("flip", [(0.880859375, 10)]), target="asf")  # an `axis` left without its angles (scipy's ValueError)
def test_asf_amc_reader_fuzz(seeds, tmp_path_factory, m, target) -> None:
    folder = tmp_path_factory.mktemp("fuzz_amc")
    amc = asf_amc_pair(seeds, folder, **{target: mutate(seeds[target], m)})
    only_named_errors(lambda: load_motion(amc), folder)


@pytest.mark.slow
@FUZZ
@given(where=CUT, target=st.sampled_from(["asf", "amc"]))
@example(where=1.0, target="amc")  # the seed itself reads
@example(where=("token", -1), target="asf")  # the hierarchy's closing `end` gone
@example(where=("token", 1), target="asf")
@example(where=("line", 0), target="asf")
@example(where=("token", -1), target="amc")
@example(where=("token", 1), target="amc")  # inside the last value: unseen
@example(where=("line", 0), target="amc")  # the last bone line of the last frame gone
@example(where=("line", -1), target="amc")
@example(where=0.5, target="amc")
@example(where=0.5, target="asf")
def test_a_cut_asf_or_amc_is_a_named_error_unless_the_cut_is_unseen(seeds, tmp_path_factory, where, target: str) -> None:
    data = seeds[target]
    cut = cut_at(data, where)
    folder = tmp_path_factory.mktemp("fuzz_amc")
    amc = asf_amc_pair(seeds, folder, **{target: data[:cut]})
    silent = amc_frame_ends(data) if target == "amc" else {list(TOKEN.finditer(data))[-1].start()}
    demand(what_a_cut_loses(data, cut, silent), lambda: load_motion(amc), AsfAmcParseError, folder / seeds[f"{target}_name"].decode())


@pytest.mark.slow
@FUZZ
@given(m=st.tuples(st.just("flip"), st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 255)), min_size=1, max_size=6)) | st.tuples(st.just("truncate"), st.floats(0.0, 1.0)))
@example(m=("truncate", 0.5))  # found: zipfile.BadZipFile
@example(m=("field", (b"PK\x01\x02", 10, b"\x00\x01")))  # found: an unknown compression method (NotImplementedError)
@example(m=("field", (b"PK\x01\x02", 10, b"\x08\x00")))  # found: stored bytes declared deflated
@example(m=("field", (b"PK\x01\x02", 10, b"\x63\x00")))  # found: an unsupported method
@example(m=("field", (b"PK\x01\x02", 8, b"\x01\x00")))  # found: the encryption flag (RuntimeError)
@example(m=("field", (b"PK\x01\x02", 46, b"\xff")))  # found: a mangled member name
@example(m=("field", (b"PK\x03\x04", 28, b"\xff\xff")))  # found: a bad header field (here the extra-field length)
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
