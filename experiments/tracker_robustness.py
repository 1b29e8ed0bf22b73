"""How much of a tracker's held-out success is one draw? The D_R walks from frame 0, exact and perturbed.

    python experiments/tracker_robustness.py [--tracker models/tracker ...] [--noise-radps 0.02]
        [--episodes 10] [--every N] [--data data/bandai2.npz] [--work runs/tracker_robustness]
        [--name tracker_robustness]

Item 3's figures (benchmarks/tracker.py) are one deterministic episode per held-out walk from the
reference's exact frame-0 state. Whether the humanoid finishes a walk can turn on less than any
measurement resolves, so each tracker also tracks every walk `--episodes` times from frame 0 with
every hinge's starting velocity perturbed by Gaussian noise of `--noise-radps` (imitation.evaluate
--start-noise-radps; 0.02 rad/s is about 1 % of a walking hinge's typical speed, and moves a joint
by under 0.001 rad in one frame). Per walk that gives the rate at which the tracker finishes it; over
the walks, the tracker's expected success, and the chance that one exact draw of all the walks meets
the 80 % target if each walk's outcome were a coin of that rate (a Poisson-binomial tail). All the
trackers run in one run, on the same walks and the same perturbations (the same seed).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from benchmarks.lib.common import add_tracker_study_arguments, header, provenance, publish, require_trackers, tracker_label
from benchmarks.tracker import GROUPS, HELD_OUT_WALKS, TARGET_RETURN, TARGET_SUCCESS
from cosmo.data.build import ensure_dataset
from experiments import RESULTS
from imitation.config import EvalConfig
from imitation.evaluate import evaluate
from imitation.library import gather_clips, retarget_all, save_library


def at_least(probabilities: list[float], k: int) -> float:
    """P(at least k successes) for independent trials of the given success probabilities (the
    Poisson-binomial tail, by dynamic programming over the trials)."""
    dist = np.zeros(len(probabilities) + 1)
    dist[0] = 1.0
    for p in probabilities:
        dist[1:] = dist[1:] * (1.0 - p) + dist[:-1] * p
        dist[0] *= 1.0 - p
    return float(dist[k:].sum())


def score(tracker: Path, library: Path, noise_radps: float, episodes: int, seed: int) -> dict:
    """The exact frame-0 episode and `episodes` perturbed ones per clip of `library`."""
    t0 = time.perf_counter()
    exact = evaluate(tracker, EvalConfig(clip=library, episodes=1))
    t1 = time.perf_counter()
    noisy = evaluate(tracker, EvalConfig(clip=library, episodes=episodes, start_noise_radps=noise_radps, seed=seed))
    t2 = time.perf_counter()
    names = list(exact["per_clip"]) or [exact["episodes"][0]["clip"]]
    per_clip = {}
    for name in names:
        mine = [e for e in noisy["episodes"] if e["clip"] == name]
        first = next(e for e in exact["episodes"] if e["clip"] == name)
        per_clip[name] = {
            "exact_success": bool(first["success"]), "exact_normalized_return": first["normalized_return"],
            "perturbed_successes": int(sum(e["success"] for e in mine)), "perturbed_episodes": len(mine),
            "perturbed_normalized_return": float(np.mean([e["normalized_return"] for e in mine])),
        }
    rates = [c["perturbed_successes"] / c["perturbed_episodes"] for c in per_clip.values()]
    need = math.ceil(TARGET_SUCCESS * len(rates) - 1e-9)
    return {
        "exact": {"success_rate": exact["summary"]["success_rate"], "normalized_return": exact["summary"]["normalized_return"],
                  "seconds": t1 - t0},
        "perturbed": {"success_rate": float(np.mean(rates)), "normalized_return": noisy["summary"]["normalized_return"],
                      "episodes": len(noisy["episodes"]), "seconds": t2 - t1},
        "clips_always": sum(r == 1.0 for r in rates), "clips_never": sum(r == 0.0 for r in rates),
        "clips_sometimes": sum(0.0 < r < 1.0 for r in rates),
        "success_target_clips": need,
        "p_exact_draw_meets_success": at_least(rates, need),
        "per_clip": per_clip,
    }


def markdown(record: dict) -> str:
    cfg = record["config"]
    n = record["clips"]
    lines = [
        "# Held-out success: one exact draw against perturbed starts",
        "",
        provenance(record["header"]),
        "",
        f"The {n} held-out D_R walks from frame 0: once from the reference's exact state (item 3's figure, "
        f"benchmarks/tracker.py), and {cfg['episodes']} times each with every hinge's starting velocity perturbed by "
        f"Gaussian noise of {cfg['noise_radps']:g} rad/s (seed {cfg['seed']}, the same perturbations for every tracker). "
        f"The last column is the chance that one exact draw of all {n} walks finishes at least "
        f"{next(iter(record['trackers'].values()))['success_target_clips']} of them (the {TARGET_SUCCESS:.0%} target) if each walk "
        "were a coin of its perturbed rate.",
        "",
        "| tracker | exact success | exact return | perturbed success | perturbed return | walks always / sometimes / never finished | P(one draw meets 80 %) |",
        "|---|---:|---:|---:|---:|---|---:|",
    ]
    for label, r in record["trackers"].items():
        lines.append(f"| `{label}` | {r['exact']['success_rate']:.0%} | {r['exact']['normalized_return']:.3f} | "
                     f"{r['perturbed']['success_rate']:.0%} | {r['perturbed']['normalized_return']:.3f} | "
                     f"{r['clips_always']} / {r['clips_sometimes']} / {r['clips_never']} | {r['p_exact_draw_meets_success']:.2f} |")
    lines += ["", f"Targets on the exact draw: success >= {TARGET_SUCCESS:.0%}, normalized return >= {TARGET_RETURN}.", "",
              "Per walk: the exact episode (o finished, x fell) and the perturbed episodes finished.", ""]
    labels = list(record["trackers"])
    lines += ["| walk | " + " | ".join(f"`{lab}`" for lab in labels) + " |", "|---|" + "---:|" * len(labels)]
    for name in next(iter(record["trackers"].values()))["per_clip"]:
        cells = []
        for lab in labels:
            c = record["trackers"][lab]["per_clip"][name]
            cells.append(f"{'o' if c['exact_success'] else 'x'} {c['perturbed_successes']}/{c['perturbed_episodes']}")
        lines.append(f"| {name.replace('dataset-2_walk_', '')} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_tracker_study_arguments(ap, "tracker_robustness", "the retargeted walks", out=RESULTS)
    ap.add_argument("--noise-radps", type=float, default=0.02, help="std of the noise on each hinge's starting velocity (rad/s)")
    ap.add_argument("--episodes", type=int, default=10, help="perturbed episodes per walk")
    ap.add_argument("--seed", type=int, default=0, help="seed of the perturbations")
    args = ap.parse_args(argv)
    if args.episodes < 1 or args.every < 1:
        raise SystemExit(f"--episodes and --every must be >= 1, got {args.episodes} and {args.every}")
    if not (math.isfinite(args.noise_radps) and args.noise_radps > 0):
        raise SystemExit(f"--noise-radps must be > 0, got {args.noise_radps}")
    require_trackers(args.tracker)
    ensure_dataset(args.data, args.mocap)
    record = {"header": header(), "config": {"noise_radps": args.noise_radps, "episodes": args.episodes, "seed": args.seed, "every": args.every}}
    walks = gather_clips([args.data], GROUPS[HELD_OUT_WALKS])[:: args.every]
    args.work.mkdir(parents=True, exist_ok=True)
    library = save_library(args.work / "walks.npz", retarget_all(walks, workers=2))
    record["clips"] = len(walks)
    record["trackers"] = {}
    for t in args.tracker:
        label = tracker_label(t)
        r = record["trackers"][label] = score(t, library, args.noise_radps, args.episodes, args.seed)
        print(f"{label}: exact {r['exact']['success_rate']:.0%} / {r['exact']['normalized_return']:.3f}, perturbed "
              f"{r['perturbed']['success_rate']:.0%} / {r['perturbed']['normalized_return']:.3f}, "
              f"P(one draw >= {TARGET_SUCCESS:.0%}) {r['p_exact_draw_meets_success']:.2f}", flush=True)
    publish(args.name, record, markdown(record), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
