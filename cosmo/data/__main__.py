"""`python -m cosmo.data build | info | export` (see --help of each)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from cosmo.cli import cli_main
from cosmo.data.build import BuildOptions, build_dataset
from cosmo.data.clip import save_clip
from cosmo.data.dataset import load_dataset
from cosmo.data.errors import MotionDataError
from cosmo.data.skeletons import UNITS, load_map, parse_unit
from cosmo.data.split import DEFAULT_REF_FRACTION, DEFAULT_SEED
from cosmo.data.summary import format_summary


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m cosmo.data", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    b = sub.add_parser("build", help="build a dataset from BVH / ASF+AMC files and folders")
    b.add_argument("inputs", nargs="+", help="motion files or folders (searched recursively)")
    b.add_argument("--out", required=True, type=Path, help="dataset file to write (.npz)")
    b.add_argument("--map", type=Path, help="user skeleton map (.json or .toml) for every input")
    b.add_argument("--unit", help=f"length unit of every input: one of {list(UNITS)}, or metres per unit")
    b.add_argument("--ref-fraction", type=float, default=DEFAULT_REF_FRACTION, help="held-out share per group")
    b.add_argument("--seed", type=int, default=DEFAULT_SEED, help="seed of the split")
    b.add_argument("--strict", action="store_true", help="fail on the first file that cannot be loaded")
    b.add_argument("--workers", type=int, default=0, help="worker processes (0 = one per core)")

    k = sub.add_parser("bank", help="write a dataset's held-out bank D_R as a small file to ship beside the weights")
    k.add_argument("dataset", type=Path)
    k.add_argument("--out", required=True, type=Path, help="bank file to write (.npz), e.g. models/bank/bank.npz")

    mp = sub.add_parser("map", help="print the skeleton map a motion file gets (built-in or inferred), to review or edit")
    mp.add_argument("file", type=Path, help="a motion file (.bvh, .amc)")
    mp.add_argument("--out", type=Path, help="write the map as a user-map file (.json) to edit and pass with --map")

    i = sub.add_parser("info", help="print a dataset's summary")
    i.add_argument("dataset", type=Path)

    e = sub.add_parser(
        "export",
        help="write a clip (of a dataset, or a clip file) as BVH or in the clip format",
        description="SOURCE is a dataset (with --clip NAME) or a clip file (.npz: generated, mocap, retargeted). "
        "--out FILE.bvh writes BVH (canonical joint names, centimetres, Y up, the clip's frame rate, rotations solved "
        "from the positions); --out FILE.npz writes the clip format (a dataset clip). For the humanoid's own motion "
        "(a retargeted clip's qpos) see python -m sim.export.",
    )
    e.add_argument("source", type=Path, help="dataset file (with --clip) or clip file")
    e.add_argument("--clip", help="clip name in the dataset (the source file's stem)")
    e.add_argument("--out", required=True, type=Path, help="file to write: .bvh or .npz")
    return p


def show_map(path: Path, out: Path | None) -> str:
    """The map a file's skeleton gets, as text (and as a user-map file at `out`)."""
    import json

    from cosmo.data.atomic import atomic_path
    from cosmo.data.loader import find_map, map_record, read_source

    source = read_source(path)
    mapping = find_map(source)
    record = map_record(mapping)
    lines = [f"{path}: {len(source.joint_names)} joints; map {mapping.name!r}, up axis {mapping.up}, "
             f"unit {'inferred from the body height' if mapping.unit_m is None else f'{mapping.unit_m:g} m'}"]
    for c, v in record["joints"].items():
        if isinstance(v, dict):  # a toe made from the foot (cosmo.data.toes)
            foot = record["joints"][f"{c[0]}_ankle"]
            v = f"{foot}'s End Site" if v["synthesized"] == "end_site" else f"estimated ahead of {foot} (no End Site)"
        lines.append(f"  {c:12s} <- {' + '.join(v) + ' (halfway)' if isinstance(v, list) else v}")
    if out is not None:
        with atomic_path(out) as tmp:
            tmp.write_text(json.dumps(record, indent=2) + "\n")
        lines.append(f"wrote {out} (edit it, then pass --map {out})")
    return "\n".join(lines)


def write_bank(dataset: Path, out: Path) -> str:
    """The dataset's D_R clips alone (compressed), with where they came from in the meta."""
    import hashlib

    ds = load_dataset(dataset)
    ref = ds.indices("ref")
    meta = {
        "bank_of": str(dataset),
        "bank_of_sha256": hashlib.sha256(Path(dataset).read_bytes()).hexdigest(),
        "built": ds.meta.get("built"),
        "split_rule": ds.meta.get("split_rule"),
        "inputs": ds.meta.get("inputs"),
        "note": "the held-out reference bank D_R of the dataset (every clip here is split 'ref')",
    }
    bank = ds.subset(ref, meta)
    bank.save(out, compressed=True)
    return f"wrote {out}: {bank.n_clips} D_R clips, {len(bank.positions)} frames, {out.stat().st_size / 1e6:.1f} MB"


def export(source: Path, clip_name: str | None, out: Path) -> str:
    """Write a dataset clip or a clip file as BVH (.bvh) or a clip file (.npz); a line saying what."""
    from cosmo.data.bvh_export import write_bvh
    from cosmo.data.clip import load_clip

    suffix = out.suffix.lower()
    if suffix not in (".bvh", ".npz"):
        raise MotionDataError(f"--out {out}: the format comes from the suffix, one of ['.bvh', '.npz']")
    if clip_name is not None:
        ds = load_dataset(source)
        clip = ds.to_clip(ds.clip_index(clip_name), str(source))
        what = f"{clip.n_frames} frames at {clip.fps:g} fps ({ds.content[ds.clip_index(clip_name)]}, split {clip.meta['split']})"
    else:
        clip = load_clip(source)
        if suffix == ".npz":
            raise MotionDataError(f"{source} is already a clip file; export it with --out FILE.bvh (or pass a dataset and --clip)")
        what = f"{clip.n_frames} frames at {clip.fps:g} fps (method {clip.method})"
    if suffix == ".bvh":
        write_bvh(out, clip.positions.astype(np.float64), clip.fps)
    else:
        save_clip(out, clip)
    return f"wrote {out}: {what}"


@cli_main
def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "build":
        options = BuildOptions(
            skeleton_map=load_map(args.map) if args.map else None,
            unit_m=parse_unit(args.unit, "--unit") if args.unit else None,
            ref_fraction=args.ref_fraction,
            seed=args.seed,
            strict=args.strict,
            workers=args.workers,
        )
        t0 = time.perf_counter()
        ds = build_dataset(args.inputs, options)
        ds.save(args.out)
        print(f"wrote {args.out} in {time.perf_counter() - t0:.1f} s")
        print(format_summary(ds))
        if ds.meta["failures"]:
            print(f"{len(ds.meta['failures'])} file(s) failed (listed above and in the dataset meta)")
    elif args.command == "bank":
        print(write_bank(args.dataset, args.out))
    elif args.command == "map":
        print(show_map(args.file, args.out))
    elif args.command == "info":
        print(format_summary(load_dataset(args.dataset)))
    elif args.command == "export":
        print(export(args.source, args.clip, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
