"""WiSE-FT's mixing coefficient, chosen on validation motion: neither the training clips nor the test.

A fine-tune of the shipped tracker fits its training walks better and falls on held-out ones
(the superseded page tracker_retrain_continued.md: `git show 5db27c9:benchmarks/results/tracker_retrain_continued.md`); the mix theta = (1 - alpha) theta_start +
alpha theta_tuned (imitation.interpolate) trades the two. The training clips always favour the
fine-tune (alpha 1), and the held-out D_R clips are the test that item 3's targets are on, so
neither may pick alpha. This benchmark scores every alpha of a grid on validation motion files
(default: the CMU walks of ../shared/mocap/cmu, another lab's subjects and rig, never trained on
and in no reported tracker figure), side by side in one run:

    score of a clip = mean of (its frame-0 episode's normalized return) and (the mean normalized
                      return of --random-starts episodes from random frames, seed --seed);
    score of an alpha = the mean over the clips; the highest wins (ties: the smaller alpha).

Every episode is deterministic (the policy's mean action; imitation.evaluate). The random starts
weigh robustness: a policy that recovers from wherever the clip puts it scores there.

    python experiments/wise_alpha.py --start models/tracker --tuned runs/tracker10 \\
        [--alphas 0,0.1,...,1] [--validation A.bvh B.bvh ...] [--random-starts 10] [--name wise_alpha]
"""

from __future__ import annotations

import argparse
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from benchmarks.lib.common import DEFAULT_MOCAP, REPO, header, provenance, publish
from benchmarks.plausibility.stages import digest
from experiments import RESULTS
from imitation.clip_source import clip_from_motion_file
from imitation.config import EvalConfig
from imitation.evaluate import evaluate
from imitation.interpolate import interpolate_policies
from imitation.library import load_library, retarget_all, save_library
from sim.retarget.config import RetargetConfig
from sim.retarget.pipeline import RETARGET_VERSION

#: The walking clips of the shared CMU folder (its README: two walks and two start-walk-stop trials).
CMU_WALKS = ("12_01_walk.bvh", "02_01.bvh", "131_01.bvh", "131_02.bvh")
DEFAULT_ALPHAS = tuple(round(0.1 * i, 1) for i in range(11))


def validation_library(files: list[Path], work: Path) -> Path:
    """The motion files loaded (canonical skeleton, 30 fps), retargeted by today's recipe, as one
    library in `work`; reused when one of exactly these files and recipe is there already."""
    names = [f.stem for f in files]
    recipe = digest(RETARGET_VERSION, RetargetConfig().to_dict(), *files)
    path = work / f"validation_{recipe}.npz"
    if path.is_file() and [n for n, _ in load_library(path)] == names:
        return path
    work.mkdir(parents=True, exist_ok=True)
    return save_library(path, retarget_all([(f.stem, clip_from_motion_file(f)) for f in files], workers=2))


def score_policy(run: Path, library: Path, random_starts: int, seed: int) -> dict:
    """Frame-0 and random-start episodes of `run` on every clip of `library`, and the score."""
    import torch

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    frame0 = evaluate(run, EvalConfig(clip=library, episodes=1))
    starts = evaluate(run, EvalConfig(clip=library, episodes=random_starts, random_start=True, seed=seed))
    names = [n for n, _ in load_library(library)]
    by_clip = [result["per_clip"] or {names[0]: result["summary"]} for result in (frame0, starts)]  # one clip: no per_clip
    per_clip = {}
    for name in names:
        f, r = by_clip[0][name], by_clip[1][name]
        per_clip[name] = {"frame0_return": f["normalized_return"], "frame0_success": f["success_rate"],
                          "random_start_return": r["normalized_return"], "random_start_success": r["success_rate"],
                          "score": 0.5 * (f["normalized_return"] + r["normalized_return"])}
    mean = {k: float(np.mean([c[k] for c in per_clip.values()])) for k in next(iter(per_clip.values()))}
    return {"run": str(run), "seconds": time.perf_counter() - t0, "per_clip": per_clip, **mean}


def _mix_and_score(job: tuple[Path, Path, float, Path, Path, int, int]) -> tuple[float, dict]:
    start, tuned, alpha, work, library, random_starts, seed = job
    mix = interpolate_policies(start, tuned, alpha, work / f"alpha_{alpha:.2f}")
    return alpha, score_policy(mix, library, random_starts, seed)


def winner(rows: dict[float, dict]) -> float:
    """The alpha of the highest score; among equal scores the smallest alpha."""
    best = max(r["score"] for r in rows.values())
    return min(a for a, r in rows.items() if r["score"] == best)


def markdown(record: dict) -> str:
    rows = record["alphas"]
    lines = [
        "# WiSE-FT: the mixing coefficient chosen on validation motion",
        "",
        provenance(record),
        "",
        f"Mix of `{record['start']}` (alpha 0) and its fine-tune `{record['tuned']}` (alpha 1). Validation clips "
        f"({len(record['validation'])}): {', '.join(Path(v).name for v in record['validation'])}; per clip the frame-0 episode "
        f"and {record['random_starts']} from random frames (seed {record['seed']}), all deterministic. Score: per clip the mean of "
        "the frame-0 return and the random-start return, averaged over the clips.",
        "",
        "| alpha | frame-0 return | frame-0 success | random-start return | random-start success | score |",
        "|---:|---:|---:|---:|---:|---:|",
    ]
    for alpha, r in sorted(rows.items(), key=lambda kv: float(kv[0])):
        mark = "**" if float(alpha) == record["winner"] else ""
        lines.append(f"| {mark}{float(alpha):.2f}{mark} | {r['frame0_return']:.3f} | {r['frame0_success']:.0%} | "
                     f"{r['random_start_return']:.3f} | {r['random_start_success']:.0%} | {mark}{r['score']:.3f}{mark} |")
    lines += ["", f"Highest score: **alpha {record['winner']:.2f}**.", "", "Per clip (score):", "",
              "| alpha | " + " | ".join(record["clip_names"]) + " |", "|---:|" + "---:|" * len(record["clip_names"])]
    for alpha, r in sorted(rows.items(), key=lambda kv: float(kv[0])):
        lines.append(f"| {float(alpha):.2f} | " + " | ".join(f"{r['per_clip'][n]['score']:.3f}" for n in record["clip_names"]) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--start", type=Path, default=REPO / "models" / "tracker", help="the policy the fine-tune started from")
    ap.add_argument("--tuned", type=Path, required=True, help="its fine-tune (a run trained with --init START)")
    ap.add_argument("--alphas", default=",".join(f"{a:g}" for a in DEFAULT_ALPHAS), help="comma-separated mixing coefficients")
    ap.add_argument("--validation", type=Path, nargs="+", default=None,
                    help="motion files to score on (BVH, ASF+AMC, clips); default: the CMU walks of --mocap")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--random-starts", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--work", type=Path, default=REPO / "runs" / "wise_alpha")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--name", default="wise_alpha", help="results file stem")
    args = ap.parse_args(argv)
    try:
        alphas = sorted({float(a) for a in args.alphas.split(",")})
    except ValueError as exc:
        raise SystemExit(f"--alphas must be comma-separated numbers in [0, 1], got {args.alphas!r}") from exc
    if not alphas or min(alphas) < 0 or max(alphas) > 1:
        raise SystemExit(f"--alphas must be numbers in [0, 1], got {args.alphas!r}")
    if args.random_starts < 1:
        raise SystemExit(f"--random-starts must be >= 1, got {args.random_starts}")
    files = args.validation or [args.mocap / "cmu" / f for f in CMU_WALKS]
    missing = [str(f) for f in files if not Path(f).is_file()]
    if missing:
        raise SystemExit(f"validation file(s) not found: {missing}")
    library = validation_library([Path(f) for f in files], args.work)
    jobs = [(args.start, args.tuned, a, args.work, library, args.random_starts, args.seed) for a in alphas]
    if args.workers <= 1:
        rows = dict(map(_mix_and_score, jobs))
    else:  # spawned, not forked: a fork of a process that has run torch can deadlock in the child
        with ProcessPoolExecutor(max_workers=args.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            rows = dict(pool.map(_mix_and_score, jobs))
    record = {**header(), "start": str(args.start), "tuned": str(args.tuned), "validation": [str(f) for f in files],
              "clip_names": [n for n, _ in load_library(library)], "random_starts": args.random_starts, "seed": args.seed,
              "alphas": {f"{a:g}": r for a, r in rows.items()}, "winner": winner(rows)}
    publish(args.name, record, markdown(record), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
