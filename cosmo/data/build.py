"""Build a MotionDataset from folders and files of motion capture.

Every file found (`*.bvh`, `*.amc`, searched recursively in folders) is
loaded, converted and labelled in a process pool with a progress bar. A file
that fails is reported with its reason and recorded in the dataset's meta
(`failures`); with `strict=True` the first failure is fatal. Nothing is
skipped silently.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cosmo.data.contacts import foot_contacts
from cosmo.data.dataset import MotionDataset
from cosmo.data.errors import DatasetError, MotionDataError
from cosmo.data.labels import labels_for
from cosmo.data.loader import SUFFIXES, load_motion
from cosmo.data.skeletons import SkeletonMap
from cosmo.data.split import DEFAULT_REF_FRACTION, DEFAULT_SEED, assign_split, split_rule

DATASET_VERSION = 1


@dataclass(frozen=True)
class BuildOptions:
    """How to build a dataset."""

    skeleton_map: SkeletonMap | None = None
    """User map for every file; None = detect a built-in map per file."""
    unit_m: float | None = None
    """Metres per source unit for every file; None = per-source default."""
    ref_fraction: float = DEFAULT_REF_FRACTION
    """Fraction of each (content, style) group held out as the reference bank D_R."""
    seed: int = DEFAULT_SEED
    """Seed of the split's hash ordering."""
    strict: bool = False
    """Stop at the first file that fails instead of reporting and going on."""
    workers: int = 0
    """Worker processes; 0 = one per core (at most 8)."""
    progress: bool = True
    """Show a progress bar."""


def discover(paths: list[str | Path]) -> list[Path]:
    """Motion files named directly or found under folders, sorted, de-duplicated."""
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            files.extend(sorted(f for f in p.rglob("*") if f.suffix.lower() in SUFFIXES and f.is_file()))
        elif p.is_file():
            if p.suffix.lower() not in SUFFIXES:
                raise DatasetError(f"{p}: not a motion file; supported: {list(SUFFIXES)}")
            files.append(p)
        else:
            raise FileNotFoundError(f"no such file or folder: {p}")
    seen, out = set(), []
    for f in files:
        key = f.resolve()
        if key not in seen:
            seen.add(key)
            out.append(f)
    return out


def _load_one(args: tuple[Path, SkeletonMap | None, float | None]):
    path, mapping, unit_m = args
    try:
        motion = load_motion(path, mapping, unit_m)
        content, style = labels_for(path)
        pos = motion.positions.astype(np.float32)
        return path, pos, foot_contacts(motion.positions, motion.fps), content, style, motion.info, None
    except (MotionDataError, FileNotFoundError, OSError) as exc:
        return path, None, None, None, None, None, f"{type(exc).__name__}: {exc}"


def _unique_names(paths: list[Path]) -> list[str]:
    stems = [p.stem for p in paths]
    return [s if stems.count(s) == 1 else f"{s}_{p.suffix.lstrip('.').lower()}" for s, p in zip(stems, paths)]


def build_dataset(paths: list[str | Path], options: BuildOptions = BuildOptions()) -> MotionDataset:
    files = discover(paths)
    if not files:
        raise DatasetError(f"no motion files ({', '.join(SUFFIXES)}) found in {[str(p) for p in paths]}")
    workers = options.workers or min(8, os.cpu_count() or 1)
    jobs = [(f, options.skeleton_map, options.unit_m) for f in files]
    results = []
    bar = tqdm(total=len(jobs), desc="building dataset", unit="file", disable=not options.progress)
    pool = ProcessPoolExecutor(workers) if workers > 1 else None
    try:
        stream = pool.map(_load_one, jobs, chunksize=4) if pool else map(_load_one, jobs)
        seen: dict[str, Path] = {}  # a failure's reason without its path -> the first file that had it
        for result in stream:
            if result[-1] is not None:
                key = result[-1].replace(str(result[0]), "<file>")
                if key in seen:  # the same skeleton (or problem) again: one line, not the whole story
                    tqdm.write(f"FAILED {result[0]}: the same as {seen[key].name}", file=sys.stderr)
                else:
                    seen[key] = result[0]
                    tqdm.write(f"FAILED {result[0]}: {result[-1]}", file=sys.stderr)
                if options.strict:
                    raise DatasetError(f"--strict: {result[0]} failed: {result[-1]}")
            results.append(result)
            bar.update()
    finally:
        bar.close()
        if pool:
            pool.shutdown(cancel_futures=True)
    ok = [r for r in results if r[-1] is None]
    failures = [{"file": str(r[0]), "reason": r[-1]} for r in results if r[-1] is not None]
    if not ok:
        raise DatasetError(f"every file failed to load; first: {failures[0]['file']}: {failures[0]['reason']}")
    names = _unique_names([r[0] for r in ok])
    content = [r[3] for r in ok]
    style = [r[4] for r in ok]
    lengths = [len(r[1]) for r in ok]
    meta = {
        "version": DATASET_VERSION,
        "built": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "command": " ".join(sys.argv),
        "machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cpus",
        "inputs": [str(p) for p in paths],
        "split_rule": split_rule(options.ref_fraction, options.seed),
        "ref_fraction": options.ref_fraction,
        "split_seed": options.seed,
        "clips": [r[5] for r in ok],
        "failures": failures,
    }
    return MotionDataset(
        positions=np.concatenate([r[1] for r in ok]),
        contacts=np.concatenate([r[2] for r in ok]),
        clip_starts=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        names=np.array(names),
        content=np.array(content),
        style=np.array(style),
        split=assign_split(names, content, style, options.ref_fraction, options.seed),
        fps=30.0,
        meta=meta,
    )


def ensure_dataset(data: Path, mocap: Path) -> Path:
    """The dataset file, built from the Bandai mocap under `mocap` when it is not there yet."""
    if data.is_file():
        return data
    source = mocap / "bandai_namco_2"
    if not source.is_dir():
        raise FileNotFoundError(f"{data} does not exist and there is no mocap at {source} to build it from (--mocap)")
    print(f"[data] building {data} from {source}")
    data.parent.mkdir(parents=True, exist_ok=True)
    return build_dataset([source], BuildOptions(progress=False)).save(data)
