"""Which generator's motion can a simulated body perform? (issue: physical plausibility)

    python benchmarks/physical_plausibility.py [--quick] [--methods ...] [--pairs N] [--seeds N]
        [--tracker models/tracker] [--finetune N | --from-scratch [--timesteps N]]
        [--workers K] [--backend process|ray [--address HOST:PORT]] [--out benchmarks/results]
        [--clips-dir DIR [--clips-name NAME]]

For every method: one clip per committed evaluation pair (benchmarks/pairs.json: 10 held-out s_0 -> s_L
requests that no tuning used) and seed (480 frames, 3 references, seeds 0..N-1); and real mocap, every
held-out (D_R) walk. Each clip retargeted (sim.retarget), measured
(sim.metrics: IK residual, joint limits, skate, skating ratio, penetration, float, residual
root force, fidelity to the source, joint-range demand) and tracked by one policy for every clip:
the shipped general tracker (models/tracker), zero-shot, or fine-tuned on the clip for --finetune
samples; --from-scratch trains a policy per clip for --timesteps samples instead (normalized return,
length, success, G-MPJPE, simulated frames at a joint limit). The clip jobs fan out over a process pool
(one process per clip, --workers) or, with --backend ray, over a Ray cluster (each retarget /
train / evaluate stage a Ray task; a local `ray.init()` without --address; the cache folder must
be reachable from every node). Every stage's output is cached under --cache by the content hash
of its inputs and settings, so a rerun recomputes only what changed and an interrupted run
resumes (see benchmarks/plausibility/stages.py).

--clips-dir scores a folder of your own generator's clips as one more row (named --clips-name, default the
folder's name): pNN_sS.npz|bvh|amc, one per pair NN of the pair file and seed S, each from the pair's start
state to its end state (benchmarks/lib/user_clips.py).

The methods' weights: --models, else the shipped models/ when it holds every weight the methods need
(COSMO and the raw transitions always; the rivals once `python -m cosmo.train_rivals` has trained all of
them into it), else the rivals of benchmarks/generation_quality.py, trained (cached) on first use:
its full budget, or for --quick a few optimisation steps each.
"""

from __future__ import annotations

import os

# The GIFs render offscreen; MuJoCo reads MUJOCO_GL when it is first imported (the rivals' and the
# clips' modules import it), so the headless default must be set before any of them.
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import dataclasses
import sys
import time
from pathlib import Path

from benchmarks.lib.common import DEFAULT_MOCAP, REPO, RESULTS, header, write_results
from benchmarks.lib.pairs import PAIRS_FILE, PROTOCOL, load_pairs
from benchmarks.lib.rows import ROWS
from benchmarks.lib.user_clips import UserClipsError, user_clips
from benchmarks.plausibility.backends import BACKENDS, BackendError, run_jobs
from benchmarks.plausibility.clips import METHODS, make_clips
from benchmarks.plausibility.report import intervals, markdown, mean_curves, paired, plot_bars, plot_curves, table
from benchmarks.plausibility.stages import JobSettings
from cosmo.data.build import ensure_dataset
from cosmo.paths import relative_paths

QUICK_TIMESTEPS = 2048


def rival_models(data: Path, quick: bool, cache: Path) -> Path:
    """A --models folder with every method's weights (trained and cached by generation_quality)."""
    from benchmarks.generation.budget import FULL, QUICK
    from benchmarks.generation.cache import default_cache
    from benchmarks.generation.rivals import rival_models as train_rivals
    from cosmo.data.dataset import load_dataset

    return train_rivals(cache / "rivals" if quick else default_cache(quick), load_dataset(data), data, REPO / "models", QUICK if quick else FULL)


def models_for(methods: list[str], data: Path, quick: bool, cache: Path, shipped: Path = REPO / "models") -> Path:
    """The --models folder the methods need: the shipped models/ when it holds every weight their
    generation reads (COSMO, the raw transitions, and the rivals once `python -m cosmo.train_rivals` has
    trained them into it), else the rivals' folder (trained and cached on first use, rival_models)."""
    needed = {w for name in methods for w in ROWS[name].weights}
    if all((shipped / w / "model.pt").is_file() for w in needed):
        return shipped
    return rival_models(data, quick, cache)


def write_gifs(results: list[dict], methods: list[str], out: Path, suffix: str) -> list[dict]:
    """Side-by-side GIFs (policy | reference) of the first clip of each method in `methods`."""
    from imitation.config import EvalConfig
    from imitation.evaluate import evaluate

    gifs = []
    for method in methods:
        r = next((r for r in results if r["method"] == method), None)
        if r is None:
            continue
        path = out / f"physical_plausibility{suffix}_{method}.gif"
        evaluate(Path(r["policy"]), EvalConfig(clip=Path(r["retargeted"]), episodes=1, video=path, video_width=240, video_height=240))
        gifs.append({"method": method, "seed": r["seed"], "file": path.name})
    return gifs


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help=f"1 pair x 1 seed per method and 1 mocap walk, quick rivals where models/ lacks the shipped ones, {QUICK_TIMESTEPS} PPO samples when training (CI)")
    ap.add_argument("--methods", nargs="+", default=list(METHODS), choices=list(METHODS), help="generators to test (mocap is always added)")
    ap.add_argument("--pairs", type=int, help="the first N pairs of the pair file (default: all)")
    ap.add_argument("--seeds", type=int, default=3, help="clips per method and pair (seeds 0..N-1)")
    ap.add_argument("--clips-dir", type=Path, help="a folder of your generator's clips, pNN_sS.npz|bvh|amc, scored as one more row")
    ap.add_argument("--clips-name", help="--clips-dir: the row's name (default: the folder's name)")
    ap.add_argument("--pair-file", type=Path, default=PAIRS_FILE, help="the evaluation pairs (default: the committed benchmarks/pairs.json)")
    ap.add_argument("--timesteps", type=int, default=200_000, help="--from-scratch: PPO samples per clip")
    ap.add_argument("--eval-episodes", type=int, default=3, help="deterministic evaluation episodes per policy")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel clip jobs (processes, or Ray CPUs)")
    ap.add_argument("--backend", choices=BACKENDS, default="process", help="process pool on this machine, or Ray")
    ap.add_argument("--address", help="Ray cluster address HOST:PORT (default: start a local Ray instance)")
    ap.add_argument("--max-retries", type=int, default=3, help="times a job (or Ray task) whose worker dies is run again")
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz", help="dataset (built from --mocap if missing)")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP, help="real mocap root (bandai_namco_2/ inside)")
    ap.add_argument("--models", type=Path, help="a --models folder with every method's weights (default: train/cache the rivals)")
    ap.add_argument("--cache", type=Path, help="cache root (default runs/physical_plausibility, or ..._quick)")
    ap.add_argument("--gifs", nargs="*", help="methods whose first clip gets a GIF strip (default: mocap cosmo; none for --quick)")
    ap.add_argument("--tracker", type=Path, default=REPO / "models" / "tracker",
                    help="the general tracker that tracks every clip (a run folder; default: the shipped models/tracker)")
    ap.add_argument("--finetune", type=int, default=0, help="fine-tune the tracker on each clip for this many samples first")
    ap.add_argument("--from-scratch", action="store_true",
                    help="instead of the tracker, train a policy per clip from scratch for --timesteps samples")
    ap.add_argument("--out", type=Path, help="results folder (default benchmarks/results; runs/results_quick for --quick: CI-size runs are not results)")
    args = ap.parse_args(argv)
    if args.from_scratch and args.finetune:
        ap.error("--finetune fine-tunes the tracker; it does not go with --from-scratch")
    if args.finetune < 0:
        ap.error("--finetune must be >= 0")
    if args.from_scratch:
        args.tracker = None
    elif not (args.tracker / "final_model.zip").is_file():
        ap.error(f"--tracker {args.tracker}: no final_model.zip there (a trained run folder, e.g. models/tracker)")
    if args.quick:
        args.pairs, args.seeds, args.timesteps, args.eval_episodes = 1, 1, QUICK_TIMESTEPS, 1
    if (args.pairs is not None and args.pairs < 1) or args.seeds < 1 or args.timesteps < 256 or args.eval_episodes < 1:
        ap.error("--pairs, --seeds and --eval-episodes must be >= 1 and --timesteps >= 256")
    if args.clips_name is not None and args.clips_dir is None:
        ap.error("--clips-name names the --clips-dir row; give --clips-dir")
    if args.clips_dir is not None:
        args.clips_name = args.clips_name or args.clips_dir.resolve().name
        if args.clips_name in (*METHODS, "mocap", "zero-velocity"):
            ap.error(f"--clips-name {args.clips_name!r} is a built-in row's name; give another")
    if args.address is not None and args.backend != "ray":
        ap.error("--address needs --backend ray")
    if args.gifs is None:
        args.gifs = [] if args.quick else ["mocap", "cosmo"]
    if args.cache is None:
        args.cache = REPO / "runs" / ("physical_plausibility_quick" if args.quick else "physical_plausibility")
    if args.out is None:
        args.out = REPO / "runs" / "results_quick" if args.quick else RESULTS
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    t0 = time.perf_counter()
    data = ensure_dataset(args.data, args.mocap)
    models = args.models or models_for(args.methods, data, args.quick, args.cache)
    pairs = load_pairs(args.pair_file)
    if args.pairs is not None and args.pairs > len(pairs):
        print(f"error: --pairs {args.pairs}: {args.pair_file} holds {len(pairs)} pairs", file=sys.stderr)
        return 2
    pairs = pairs[: args.pairs]
    try:
        own = [] if args.clips_dir is None else user_clips(args.clips_dir, args.clips_name, len(pairs), args.cache)
    except UserClipsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    specs = make_clips(args.methods, pairs, args.seeds, data, models, args.cache, mocap_clips=1 if args.quick else None)
    specs = [s for s in specs if s["method"] != "mocap"] + own + [s for s in specs if s["method"] == "mocap"]
    settings = JobSettings(cache=str(args.cache.resolve()), timesteps=args.timesteps, eval_episodes=args.eval_episodes,
                           tracker=str(args.tracker.resolve()) if args.tracker else None, finetune=args.finetune)
    try:
        results = run_jobs(specs, settings, args.backend, args.workers, args.address, args.max_retries)
    except BackendError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    suffix = "_quick" if args.quick else ""
    rows = table(results)
    record = {**header(), "quick": args.quick, "suffix": suffix, "backend": args.backend, "workers": args.workers,
              "timesteps": args.timesteps, "eval_episodes": args.eval_episodes, "settings": dataclasses.asdict(settings),
              "protocol": PROTOCOL, "pair_file": str(args.pair_file), "pairs": [{"start": q.start, "end": q.end} for q in pairs],
              "seeds": args.seeds, "models": str(models), "results": results, "table": rows,
              "intervals": intervals(results), "paired": paired(results),
              "curves": mean_curves(results)}
    plot_bars(rows, args.out / f"physical_plausibility{suffix}_bars.png")
    plot_curves(record["curves"], args.out / f"physical_plausibility{suffix}_curves.png")
    record["gifs"] = write_gifs(results, args.gifs, args.out, suffix)
    record["wall_seconds"] = time.perf_counter() - t0
    record = relative_paths(record, REPO)  # a page names files as a checkout beside it would
    write_results("physical_plausibility" + suffix, record, markdown(record), args.out)
    print(markdown(record))
    return 0


if __name__ == "__main__":
    sys.exit(main())
