"""Which generator's motion can a simulated body perform? (issue: physical plausibility)

    python benchmarks/physical_plausibility.py [--quick] [--methods ...] [--clips N] [--timesteps N]
        [--workers K] [--out benchmarks/results]

For every method (and held-out real mocap): N clips between the same held-out s_0 and s_L
(480 frames, 3 references, seeds 0..N-1), each retargeted (sim.retarget), measured
(sim.metrics: IK residual, joint limits, skate, skating ratio, penetration, float, residual
root force) and tracked by a PPO policy trained with imitation.train under one fixed sample
budget (normalized return, length, success, G-MPJPE). One job per clip runs in a process pool
(--workers); every step's output is cached under runs/physical_plausibility/ by the content
hash of its inputs, so a rerun recomputes only what changed and an interrupted run resumes.
Not yet: the Ray backend of the issue.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from benchmarks.common import REPO, RESULTS, header, write_results
from cosmo.data.atomic import atomic_path

CACHE = REPO / "runs" / "physical_plausibility"
START = "dataset-2_walk_normal_004:30"
END = "dataset-2_walk_active_004:60"
METHODS = ("cosmo", "vae", "gan", "baseline1", "baseline2", "baseline3", "copy-paste", "linear", "slerp")
KINEMATIC = ("ik_residual_mm", "limit_violation_fraction", "skate_mm_per_frame", "skating_ratio", "penetration_mm", "float_mm", "root_force_ratio")
TRACKING = ("normalized_return", "normalized_length", "success_rate", "g_mpjpe_mm")


def sha(*parts: object) -> str:
    h = hashlib.sha256()
    for p in parts:
        h.update(Path(p).read_bytes() if isinstance(p, Path) else json.dumps(p, sort_keys=True, default=str).encode())
    return h.hexdigest()[:16]


def atomic_json(path: Path, record: dict) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(record, indent=1, default=float))


def clip_job(spec: dict) -> dict:
    """Retarget + metrics + train + evaluate one clip; each step cached by content hash."""
    import torch

    torch.set_num_threads(1)
    from cosmo.data.clip import load_clip, save_clip
    from imitation.evaluate import main as evaluate_main
    from imitation.train import main as train_main
    from sim.metrics.report import clip_metrics
    from sim.retarget.config import RetargetConfig
    from sim.retarget.pipeline import retarget_clip

    clip_path = Path(spec["clip"])
    key = sha(clip_path, spec["timesteps"])
    work = CACHE / "jobs" / key
    work.mkdir(parents=True, exist_ok=True)
    done = work / "result.json"
    if done.is_file():
        return json.loads(done.read_text())
    retargeted = work / "retargeted.npz"
    if not retargeted.is_file():
        save_clip(retargeted, retarget_clip(load_clip(clip_path), RetargetConfig()).clip)
    metrics = clip_metrics(load_clip(retargeted))["humanoid"]
    run = work / "policy"
    if not (run / "final_model.zip").is_file():
        assert train_main(["--clip", str(retargeted), "--timesteps", str(spec["timesteps"]), "--out", str(run), "--envs", "1",
                           "--seed", "0", "--no-progress-bar", "--no-tensorboard", "--torch-threads", "1"]) == 0  # fmt: skip
    ev = work / "eval.json"
    if not ev.is_file():
        assert evaluate_main([str(run), "--episodes", "3", "--json", str(ev)]) == 0
    tracking = json.loads(ev.read_text())["summary"]
    result = {"method": spec["method"], "seed": spec["seed"], "clip": str(clip_path), "kinematic": metrics,
              "tracking": {k: tracking[k] for k in TRACKING}}  # fmt: skip
    atomic_json(done, result)
    return result


def make_clips(methods: list[str], n: int, data: Path, models: Path) -> list[dict]:
    from cosmo.data.clip import save_clip
    from cosmo.data.dataset import load_dataset
    from cosmo.generate import main as generate_main

    specs = []
    out = CACHE / "clips"
    out.mkdir(parents=True, exist_ok=True)
    for method in methods:
        for seed in range(n):
            path = out / f"{method}_{seed}.npz"
            if not path.is_file():
                assert generate_main(["--data", str(data), "--models", str(models), "--start", START, "--end", END,
                                      "--method", method, "--seed", str(seed), "--out", str(path)]) == 0  # fmt: skip
            specs.append({"method": method, "seed": seed, "clip": str(path)})
    ds = load_dataset(data)
    ref = [i for i in ds.indices("ref") if ds.content[i] == "walk"][:n]
    for k, i in enumerate(ref):
        path = out / f"mocap_{k}.npz"
        if not path.is_file():
            save_clip(path, ds.to_clip(int(i), str(data)))
        specs.append({"method": "mocap", "seed": k, "clip": str(path)})
    return specs


def table(results: list[dict]) -> dict:
    rows: dict[str, dict] = {}
    for method in dict.fromkeys(r["method"] for r in results):
        rs = [r for r in results if r["method"] == method]
        row = {}
        for group, keys in (("kinematic", KINEMATIC), ("tracking", TRACKING)):
            for k in keys:
                v = np.array([r[group][k] for r in rs], dtype=float)
                row[k] = (float(np.nanmean(v)), float(np.nanstd(v)))
        row["clips"] = len(rs)
        rows[method] = row
    return rows


def markdown(record: dict) -> str:
    rows = record["table"]
    lines = [
        "# Physical plausibility: can a simulated humanoid perform it?" + (" (quick run)" if record["quick"] else ""),
        "",
        f"`{record['command']}` — {record['date']}, commit {record['commit']}, {record['machine']['cpu']}, "
        f"{record['machine']['cores']} cores, wall time {record['wall_seconds'] / 60:.1f} min; PPO budget "
        f"{record['timesteps']} samples per clip; mean ± std over clips.",
        "",
        "| method | clips | IK residual (mm) | limit viol. | skate (mm/frame) | skating ratio | penetration (mm) | float (mm) | root force (m·g) | norm. return | norm. length | success | G-MPJPE (mm) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for m, r in rows.items():
        cells = [f"{r[k][0]:.2f} ± {r[k][1]:.2f}" for k in KINEMATIC + TRACKING]
        lines.append(f"| {m} | {r['clips']} | " + " | ".join(cells) + " |")
    lines += ["", "Kinematic columns on the humanoid's foot geoms after retargeting (sim.metrics); tracking from 3 deterministic",
              "episodes of the clip's policy from frame 0 (imitation.evaluate)."]  # fmt: skip
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="1 clip per method and a short PPO budget (CI)")
    ap.add_argument("--methods", nargs="+", default=list(METHODS), choices=list(METHODS))
    ap.add_argument("--clips", type=int, default=3)
    ap.add_argument("--timesteps", type=int, default=200_000)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--models", type=Path, default=REPO / "runs" / "generation_quality" / "models" / "full",
                    help="a --models folder with every method's weights (generation_quality.py builds it)")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    if args.quick:
        args.clips, args.timesteps = 1, 2048
    t0 = time.perf_counter()
    specs = make_clips(args.methods, args.clips, args.data, args.models)
    for s in specs:
        s["timesteps"] = args.timesteps
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        results = list(pool.map(clip_job, specs))
    record = {**header(), "quick": args.quick, "timesteps": args.timesteps, "start": START, "end": END,
              "results": results, "table": table(results), "wall_seconds": time.perf_counter() - t0}  # fmt: skip
    name = "physical_plausibility" + ("_quick" if args.quick else "")
    write_results(name, record, markdown(record), args.out)
    print(markdown(record))


if __name__ == "__main__":
    main()
