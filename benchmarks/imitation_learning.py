"""How fast does PPO learn to track a clip from scratch? Real motion against COSMO's (the paper's Fig 10).

Trains `imitation.train` (default TrainConfig / EnvConfig / PPOConfig) from scratch, with the same
budget, on each clip of --clips:
  * walk, run: real Bandai clips, read from --mocap;
  * cosmo: COSMO's 480-frame sequence for the first committed evaluation pair (benchmarks/pairs.json),
    seed 0, generated from the shipped models/ and --data as `python -m cosmo.generate` would;
each retargeted by sim.retarget, and records the learning curves: normalized return and normalized
episode length vs samples, from a deterministic evaluation from the clip start (EvalCallback, every
--eval-every samples) and from the training episodes (random starts). Then evaluates the final and
the best model (imitation.evaluate) for the full tracking metrics. Target of the issue: on the
walk, normalized return >= 0.7 and normalized length >= 0.9 within 5M samples; --timesteps sets
the budget actually run (per clip).

    python benchmarks/imitation_learning.py [--clips walk cosmo] [--timesteps 250000] [--envs 16]
        [--mocap ../shared/mocap] [--data data/bandai2.npz] [--models models]
"""

from __future__ import annotations

import argparse
import shutil
import time
from pathlib import Path

import torch
from matplotlib.figure import Figure

from benchmarks.lib.common import DEFAULT_MOCAP, REPO, RESULTS, cpu_label, header, made_by, plot_learning_curve, write_results
from benchmarks.lib.run_label import label
from cosmo.data.clip import save_clip
from cosmo.dataclass_cli import to_dict
from imitation.callbacks import read_curve
from imitation.clip_source import clip_from_motion_file
from imitation.config import EvalConfig, TrainConfig
from imitation.evaluate import evaluate
from imitation.run_folder import RunFolder, read_run_config
from imitation.train import train

#: The real clips, by their row name: the Bandai take each reads.
REAL_CLIPS = {"walk": "dataset-2_walk_normal_001", "run": "dataset-2_run_normal_001"}
#: The generated clip's row name.
GENERATED = "cosmo"
CLIPS = (*REAL_CLIPS, GENERATED)
#: The generated clip's seed.
GENERATED_SEED = 0


def source_clip(name: str, args: argparse.Namespace) -> tuple[str, object]:
    """The row `name`'s clip and how the page names it: a real take read from --mocap, or COSMO's
    sequence for the first committed evaluation pair (seed GENERATED_SEED) from --models and --data."""
    if name in REAL_CLIPS:
        return REAL_CLIPS[name], clip_from_motion_file(args.mocap / "bandai_namco_2" / f"{REAL_CLIPS[name]}.bvh")
    if name != GENERATED:
        raise ValueError(f"unknown clip {name!r}; the clips are {list(CLIPS)}")
    from benchmarks.lib.pairs import load_pairs
    from cosmo.generate import GenerateConfig, generate

    pair = load_pairs()[0]
    clip = generate(GenerateConfig(start=pair.start, end=pair.end, data=args.data, models=args.models, seed=GENERATED_SEED))
    return f"COSMO, {pair.label}, seed {GENERATED_SEED}", clip
TARGET_RETURN = 0.7
TARGET_LENGTH = 0.9
TARGET_SAMPLES = 5_000_000


def run_clip(name: str, args: argparse.Namespace) -> dict:
    """Train (or, with --resume, continue) PPO from scratch on row `name`'s clip; its curve and evaluations."""
    stem, raw = source_clip(name, args)
    clip_path = save_clip(args.work / f"{name}.npz", raw)
    out = args.work / name
    if args.resume and (out / "config.json").is_file():  # continue the earlier run of this clip to --timesteps
        trained = read_run_config(RunFolder(out))[0].timesteps  # a longer earlier run is reported as it is
        overrides = {"out": out, "resume": True, "timesteps": max(args.timesteps, trained), "checkpoint_every": args.checkpoint_every,
                     "progress_bar": False, "tensorboard": False}
        run = train(TrainConfig(out=out, resume=True), overrides)
    else:
        if out.exists():
            shutil.rmtree(out)
        config = TrainConfig(
            clip=clip_path,
            out=out,
            timesteps=args.timesteps,
            envs=args.envs,
            seed=args.seed,
            eval_every=args.eval_every,
            checkpoint_every=args.checkpoint_every,
            progress_bar=False,
            tensorboard=False,
        )
        run = train(config)
    curve = read_curve(run.learning_curve)
    settings = label(read_run_config(run)[0])
    samples = int(curve[-1]["samples"])
    wall = curve[-1]["wall_s"]  # training wall time, summed over resumed sessions
    final = evaluate(run.root, EvalConfig(model="final"))["summary"]
    best = evaluate(run.root, EvalConfig(model="best"))["summary"]
    rsi = evaluate(run.root, EvalConfig(model="final", episodes=args.rsi_episodes, random_start=True, seed=1))["summary"]
    return {
        "clip": stem,
        "settings": settings,
        "frames": raw.n_frames,
        "timesteps": samples,
        "wall_s": wall,
        "samples_per_s": samples / wall,
        "hours_for_5M_samples": TARGET_SAMPLES / (samples / wall) / 3600,
        "curve": curve,
        "final_from_start": final,
        "best_from_start": best,
        "final_random_starts": rsi,
        "best_eval_normalized_return": max(r["eval_normalized_return"] for r in curve),
        "best_eval_normalized_length": max(r["eval_normalized_length"] for r in curve),
        "target_reached": bool(
            any(r["eval_normalized_return"] >= TARGET_RETURN and r["eval_normalized_length"] >= TARGET_LENGTH for r in curve)
        ),
    }


def plot(results: dict[str, dict], path: Path) -> Path:
    fig = Figure(figsize=(11, 4), constrained_layout=True)
    axes = fig.subplots(1, 2)
    colours = {"walk": "tab:blue", "run": "tab:orange", GENERATED: "tab:red"}
    for ax, key, target, axis_label in (
        (axes[0], "normalized_return", TARGET_RETURN, "normalized return"),
        (axes[1], "normalized_length", TARGET_LENGTH, "normalized episode length"),
    ):
        for name, res in results.items():
            plot_learning_curve(ax, res["curve"], key, colours[name], name)
        ax.axhline(target, color="grey", ls=":", label=f"walk target {target} (within 5M samples)")
        ax.set_ylabel(axis_label)
    axes[0].legend(fontsize=7, loc="upper left")
    fig.suptitle("PPO tracking of real Bandai clips (imitation/Tracking-v0)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--timesteps", type=int, default=250_000, help="samples per clip")
    ap.add_argument("--envs", type=int, default=TrainConfig().envs)
    ap.add_argument("--eval-every", type=int, default=10_000, help="samples between learning-curve points")
    ap.add_argument("--rsi-episodes", type=int, default=20, help="random-start evaluation episodes at the end")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--clips", nargs="+", choices=list(CLIPS), default=list(CLIPS),
                    help="rows: real clips (walk, run) and COSMO's generated one (cosmo), each trained from scratch")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP, help="the real clips' mocap folder")
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz", help="cosmo: the dataset whose bank COSMO draws on")
    ap.add_argument("--models", type=Path, default=REPO / "models", help="cosmo: the --models folder it generates with")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--checkpoint-every", type=int, default=250_000, help="samples between checkpoints")
    ap.add_argument("--resume", action="store_true",
                    help="continue each clip's run in --work (if any) to --timesteps (a run already past it is reported as it is)")
    ap.add_argument("--work", type=Path, default=Path("/tmp/cosmo_imitation_learning"), help="run folders")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    args.work.mkdir(parents=True, exist_ok=True)

    made = header()  # before anything is written: the tree the code ran from, not one its own plot changed
    t0 = time.perf_counter()
    results = {name: run_clip(name, args) for name in args.clips}
    total_wall = time.perf_counter() - t0
    png = plot(results, args.out / "imitation_learning.png")
    record = {
        **made,
        "timesteps_per_clip": args.timesteps,
        "envs": args.envs,
        "total_wall_s": total_wall,
        "train_config": to_dict(TrainConfig(timesteps=args.timesteps, envs=args.envs, seed=args.seed)),
        "target": {"clip": "walk", "normalized_return": TARGET_RETURN, "normalized_length": TARGET_LENGTH, "samples": TARGET_SAMPLES},
        "results": results,
        "plot": png.name,
    }
    lines = [
        "# Imitation learning benchmark",
        "",
        f"{made_by(record)}",
        f"Machine: {cpu_label(record['machine'])}, {record['machine']['cores']} cores, {record['machine']['memory_gib']} GiB "
        "(shared with other jobs while it ran)",
        "",
        f"Training config (`python -m imitation.train --clip ... --envs {args.envs}`): "
        f"{'; '.join(sorted({r['settings'] for r in results.values()}))}; samples per clip in the table; training wall time {sum(r['wall_s'] for r in results.values()) / 60:.1f} min in all (summed over resumed "
        f"sessions). Target of the issue: on the walk, normalized return >= {TARGET_RETURN} and normalized length >= "
        f"{TARGET_LENGTH} within {TARGET_SAMPLES // 1_000_000}M samples; this run covers "
        f"{max(r['timesteps'] for r in results.values()) / TARGET_SAMPLES:.0%} of that budget.",
        "",
        "| clip | frames | samples | samples/s | h for 5M | best eval return | best eval length | final: return | length | success | G-MPJPE mm | accel mm/f² | random starts: return | length | target |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, r in results.items():
        f, s = r["final_from_start"], r["final_random_starts"]
        lines.append(
            f"| {name} (`{r['clip']}`) | {r['frames']} | {r['timesteps']} | {r['samples_per_s']:.0f} | {r['hours_for_5M_samples']:.1f} "
            f"| {r['best_eval_normalized_return']:.3f} | {r['best_eval_normalized_length']:.3f} "
            f"| {f['normalized_return']:.3f} | {f['normalized_length']:.3f} | {f['success_rate']:.2f} | {f['g_mpjpe_mm']:.0f} "
            f"| {f['accel_error_mm_per_frame2']:.1f} | {s['normalized_return']:.3f} | {s['normalized_length']:.3f} "
            f"| {'reached' if r['target_reached'] else ('not reached' if name == 'walk' else '-')} |"
        )
    lines += [
        "",
        "\"best eval\": the best point of the learning curve (deterministic policy from frame 0); \"final\": the final model "
        f"from frame 0; \"random starts\": the final model from {args.rsi_episodes} random frames (the training distribution). "
        f"Every row trains from scratch with the same settings and budget; the {GENERATED} row's clip is generated, not recorded "
        "(the paper's Fig 10: whether a policy learns to perform COSMO's motion as it learns real motion).",
        "",
        f"![learning curves]({png.name})",
        "",
        "## Learning curves (deterministic evaluation from the clip start)",
        "",
    ]
    for name, r in results.items():
        lines += [f"### {name}", "", "| samples | eval return | eval length | train return (RSI) | train length (RSI) |", "|---|---|---|---|---|"]
        step = max(1, len(r["curve"]) // 12)
        rows = r["curve"][::step] + ([r["curve"][-1]] if (len(r["curve"]) - 1) % step else [])
        lines += [
            f"| {int(c['samples'])} | {c['eval_normalized_return']:.3f} | {c['eval_normalized_length']:.3f} "
            f"| {c['train_normalized_return']:.3f} | {c['train_normalized_length']:.3f} |"
            for c in rows
        ]
        lines.append("")
    md = "\n".join(lines)
    j, m = write_results("imitation_learning", record, md, args.out)
    print(md)
    print(f"wrote {j}, {m} and {png}")


if __name__ == "__main__":
    main()
