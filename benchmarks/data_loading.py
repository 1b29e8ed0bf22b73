"""How fast is real motion capture loaded? (issue: Foundation)

Measures, in one run on this machine:
  1. BVH parsing throughput (MB/s) of our vectorised reader against a naive
     reference parser (a Python float() per value, per line), on the same files;
  2. the whole dataset build of a folder (parse + resample + FK + contacts +
     labels + split), with 1 worker and with one per core.

    python benchmarks/data_loading.py [--mocap ../shared/mocap] [--out benchmarks/results]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from benchmarks.lib.common import DEFAULT_MOCAP, RESULTS, cpu_label, header, made_by, publish
from cosmo.data.build import BuildOptions, build_dataset
from cosmo.data.bvh import parse_bvh


def naive_motion(text: str) -> np.ndarray:
    """Baseline doing the same work the straightforward way: a float() per value per
    line, then one Euler -> quaternion conversion per frame and joint."""
    n_joints = text.split("MOTION", 1)[0].count("CHANNELS")
    body = text.split("MOTION", 1)[1].splitlines()
    quats = []
    for line in body[3:]:
        if not line.strip():
            continue
        values = [float(v) for v in line.split()]
        frame = []
        for j in range(n_joints):  # every Bandai joint: 3 positions then Z X Y rotations
            z, x, y = values[6 * j + 3 : 6 * j + 6]
            frame.append(Rotation.from_euler("ZXY", [z, x, y], degrees=True).as_quat(scalar_first=True))
        quats.append(frame)
    return np.array(quats)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    folder = args.mocap / "bandai_namco_2"
    files = sorted(folder.glob("*.bvh"))
    texts = [f.read_text() for f in files]
    mb = sum(f.stat().st_size for f in files) / 1e6

    t0 = time.perf_counter()
    for f, t in zip(files, texts):
        parse_bvh(t, str(f))
    ours = time.perf_counter() - t0
    # the naive baseline is slow: time it and ours on the same every-10th file
    subset = texts[::10]
    sub_mb = sum(f.stat().st_size for f in files[::10]) / 1e6
    t0 = time.perf_counter()
    for t in subset:
        parse_bvh(t)
    ours_sub = time.perf_counter() - t0
    t0 = time.perf_counter()
    for t in subset:
        naive_motion(t)
    naive = time.perf_counter() - t0

    builds = {}
    for workers in (1, 0):
        t0 = time.perf_counter()
        ds = build_dataset([folder], BuildOptions(progress=False, workers=workers))
        builds["1 worker" if workers == 1 else "1 per core"] = time.perf_counter() - t0
    record = {
        **header(),
        "files": len(files),
        "megabytes": mb,
        "frames_30fps": int(ds.clip_lengths().sum()),
        "parse_seconds_all_files": ours,
        "parse_mb_per_s_all_files": mb / ours,
        "subset_files": len(subset),
        "subset_megabytes": sub_mb,
        "subset_parse_seconds": {"ours_vectorised": ours_sub, "naive_per_frame": naive},
        "parse_speedup_vs_naive": naive / ours_sub,
        "build_seconds": builds,
    }
    md = f"""# Data loading benchmark

{made_by(record)}
Machine: {cpu_label(record['machine'])}, {record['machine']['cores']} cores, {record['machine']['memory_gib']} GiB

Folder: `bandai_namco_2`, {len(files)} BVH files, {mb:.1f} MB, {record['frames_30fps']} frames at 30 fps.

| step | seconds | MB/s |
|---|---|---|
| BVH parse to quaternions, ours (vectorised), all {len(files)} files | {ours:.2f} | {mb / ours:.1f} |
| same, every 10th file ({len(subset)} files, {sub_mb:.1f} MB), ours | {ours_sub:.2f} | {sub_mb / ours_sub:.1f} |
| same files, naive per-value/per-frame baseline (same run) | {naive:.2f} | {sub_mb / naive:.1f} |
| **speed-up of ours vs naive** | {naive / ours_sub:.0f}x | |
""" + "\n".join(f"| full build ({k}) | {v:.2f} | {mb / v:.1f} |" for k, v in builds.items()) + """

Full build = parse + slerp resampling + forward kinematics + unit/axis/ground conversion +
contact labels + labels + split. Target: the whole folder in under 2 minutes.
"""
    publish("data_loading", record, md, args.out)


if __name__ == "__main__":
    main()
