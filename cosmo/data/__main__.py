"""`python -m cosmo.data build | info | export` (see --help of each)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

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

    i = sub.add_parser("info", help="print a dataset's summary")
    i.add_argument("dataset", type=Path)

    e = sub.add_parser("export", help="write one clip of a dataset in the clip format")
    e.add_argument("dataset", type=Path)
    e.add_argument("--clip", required=True, help="clip name (the source file's stem)")
    e.add_argument("--out", required=True, type=Path, help="clip file to write (.npz)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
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
        elif args.command == "info":
            print(format_summary(load_dataset(args.dataset)))
        elif args.command == "export":
            ds = load_dataset(args.dataset)
            clip = ds.to_clip(ds.clip_index(args.clip), str(args.dataset))
            save_clip(args.out, clip)
            print(f"wrote {args.out}: {clip.n_frames} frames at {clip.fps:g} fps ({ds.content[ds.clip_index(args.clip)]}, split {clip.meta['split']})")
    except (MotionDataError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
