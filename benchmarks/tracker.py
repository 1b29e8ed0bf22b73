"""How well does the shipped general tracker (models/tracker) track motion it never saw?

1. Zero-shot, from frame 0, one deterministic episode per clip (imitation.evaluate), per group:
   held-out D_R walks, held-out D_R turns (left and right), generated COSMO clips (the physical-
   plausibility benchmark's s_0, s_L, seeds 0..N-1), held-out D_R runs (out of the training
   distribution), and a sample of its own training clips (D_T) for comparison. Success (the whole
   clip without early termination, mean body distance <= 0.5 m), normalized return, normalized
   length, G-MPJPE, the fraction of simulated frames at a joint limit and the fraction of action
   components at the action bound (the policy asking for more correction than its residual range
   gives). Targets on the D_R walks: success >= 80 %, normalized return >= 0.65.
2. Fine-tuning (--finetune-budget > 0): on one held-out D_R walk (--finetune-clip; default the
   walk with the median zero-shot return), `imitation.train --init
   models/tracker` against training from scratch, side by side in this run, both stopping at the
   single-clip target (normalized return >= 0.7 with the whole clip tracked from frame 0): the
   samples each needs. Target: fine-tuning needs <= 1/5 of scratch's samples.

    python benchmarks/tracker.py [--tracker models/tracker] [--data data/bandai2.npz] [--models models]
        [--cosmo-clips 3] [--finetune-budget 1000000] [--finetune-clip median] [--scratch-from OLD.json]
        [--out benchmarks/results]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import time
from pathlib import Path

import numpy as np

from benchmarks.common import DEFAULT_MOCAP, REPO, RESULTS, ensure_dataset, header, publish, write_results
from cosmo.data.clip import save_clip
from imitation.callbacks import reached_target, read_curve
from imitation.config import EvalConfig, TrainConfig
from imitation.evaluate import evaluate
from imitation.library import ClipFilter, gather_clips, retarget_all, save_library
from imitation.recipe import PREDATED, with_predated
from imitation.run_folder import RunFolder, predated, read_run_config, trained_samples
from imitation.train import train

TARGET_SUCCESS = 0.8
TARGET_RETURN = 0.65
SINGLE_CLIP_TARGET = 0.7
HELD_OUT_WALKS = "D_R walks (held out)"
"""The GROUPS key of the clips item 3's targets are on."""
GROUPS = {
    HELD_OUT_WALKS: ClipFilter(content=("walk",), split="ref"),
    "D_R turns (held out)": ClipFilter(content=("walk-turn-left", "walk-turn-right"), split="ref"),
    "D_R runs (held out, not trained on)": ClipFilter(content=("run",), split="ref"),
    "D_T walks and turns (training clips, sample)": ClipFilter(content=("walk", "walk-turn-left", "walk-turn-right"), split="train"),
}
TRAIN_SAMPLE = 20


def meets_targets(summary: dict) -> bool:
    """Whether an evaluation summary meets item 3's targets (success and normalized return)."""
    return summary["success_rate"] >= TARGET_SUCCESS and summary["normalized_return"] >= TARGET_RETURN


def fallen_clips(row: dict) -> list[str]:
    """The clips of one tracker's evaluation row (its per_clip, as zero_shot writes it) that it does not
    finish from frame 0 (success below 1), sorted by name."""
    return sorted(name for name, clip in row["per_clip"].items() if clip["success_rate"] < 1)


def group_clips(data: Path, models: Path, cache: Path, cosmo_clips: int) -> dict[str, list]:
    """(name, clip) per group, retargeted."""
    groups = {}
    for name, selection in GROUPS.items():
        clips = gather_clips([data], selection)
        if name.startswith("D_T"):
            picks = np.linspace(0, len(clips) - 1, min(TRAIN_SAMPLE, len(clips))).round().astype(int)
            clips = [clips[i] for i in np.unique(picks)]
        groups[name] = clips
    if cosmo_clips:
        from benchmarks.retarget_clips import generated_clips

        groups["COSMO clips (480 frames)"] = [(n, c) for n, kind, c in generated_clips(data, models, cache, cosmo_clips) if kind == "cosmo"]
    return {name: retarget_all(clips, workers=2) for name, clips in groups.items()}


def zero_shot(tracker: Path, groups: dict[str, list], work: Path) -> dict[str, dict]:
    out = {}
    for name, clips in groups.items():
        library = save_library(work / f"{len(out)}.npz", clips)
        t0 = time.perf_counter()
        result = evaluate(tracker, EvalConfig(clip=library, episodes=1))
        per_clip = result["per_clip"] or {clips[0][0]: result["summary"]}
        out[name] = {
            "clips": len(clips), "seconds": time.perf_counter() - t0, "summary": result["summary"],
            "per_clip": {k: {m: v[m] for m in ("normalized_return", "normalized_length", "success_rate", "g_mpjpe_mm",
                                                 "joint_limit_fraction", "action_bound_fraction")} for k, v in per_clip.items()},
        }  # fmt: skip
        s = result["summary"]
        print(f"{name}: {len(clips)} clips, success {s['success_rate']:.2f}, return {s['normalized_return']:.3f}, "
              f"length {s['normalized_length']:.3f}, G-MPJPE {s['g_mpjpe_mm']:.0f} mm", flush=True)  # fmt: skip
    return out


def samples_to_target(run: Path) -> int | None:
    rows = read_curve(RunFolder(run).learning_curve)
    return next((int(r["samples"]) for r in rows if reached_target(r, SINGLE_CLIP_TARGET)), None)


def pick_finetune_clip(walks: list, per_clip: dict, choice: str) -> tuple:
    """The held-out walk of the fine-tuning study: 'median', the walk whose zero-shot return is the
    median of the D_R walks' (a typical clip, neither the tracker's easiest nor its hardest), or a
    clip name."""
    names = [n for n, _ in walks]
    if choice == "median":
        ranked = sorted(names, key=lambda n: per_clip[n]["normalized_return"])
        choice = ranked[len(ranked) // 2]
    if choice not in names:
        raise SystemExit(f"--finetune-clip {choice!r} is not a held-out D_R walk; choose 'median' or one of {names}")
    return walks[names.index(choice)]


def reusable_scratch(previous: Path, clip_name: str, frames: int, budget: int) -> dict:
    """The from-scratch run of an earlier results JSON (`--scratch-from`), refused unless it
    trained on the same clip with the same budget and today's default PPO settings. Training from
    scratch does not depend on the tracker, and its figure is a sample count, which the machine's
    load does not move; only its wall time is from the earlier run."""
    if not previous.exists():
        raise SystemExit(f"--scratch-from {previous}: no such file")
    record = json.loads(previous.read_text())
    old = record.get("finetune")
    if not old or "from scratch" not in old.get("runs", {}):
        raise SystemExit(f"--scratch-from {previous}: it has no fine-tuning study with a from-scratch run")
    want = {"clip": clip_name, "frames": frames, "budget": budget}
    have = {k: old.get(k) for k in want}
    if have != want:
        raise SystemExit(f"--scratch-from {previous}: its study was {have}, this one is {want}; run the scratch baseline again")
    run = dict(old["runs"]["from scratch"])
    saved = {**predated("ppo"), **run["config"]}  # a setting it predates: as it ran (the dict carries no version)
    if saved != json.loads(json.dumps(dataclasses.asdict(TrainConfig().ppo))):
        raise SystemExit(f"--scratch-from {previous}: its scratch run used other PPO settings than today's defaults; run it again")
    run["reused_from"] = {k: record.get(k) for k in ("command", "date", "commit", "machine")}
    return run


def finetune(tracker: Path, clip_name: str, clip, budget: int, work: Path, zero_shot_row: dict,
             scratch_from: Path | None = None) -> dict:  # fmt: skip
    """Scratch vs --init on one clip, each until the single-clip target or the budget (the
    scratch run taken from `scratch_from` when given: reusable_scratch)."""
    path = save_clip(work / f"{clip_name}.npz", clip)
    out = {"clip": clip_name, "frames": clip.n_frames, "budget": budget, "runs": {}}
    if scratch_from is not None:
        out["runs"]["from scratch"] = reusable_scratch(scratch_from, clip_name, clip.n_frames, budget)
    for label, init in (("from scratch", None), ("fine-tuned from the tracker", tracker)):
        if label in out["runs"]:
            continue
        run = work / ("scratch" if init is None else "finetune")
        if run.exists():
            shutil.rmtree(run)
        config = TrainConfig(clip=path, out=run, timesteps=budget, eval_every=20_480, checkpoint_every=budget,
                             target_return=SINGLE_CLIP_TARGET, init=init, tensorboard=False, progress_bar=False)  # fmt: skip
        t0 = time.perf_counter()
        train(config, {})
        rows = read_curve(RunFolder(run).learning_curve)
        out["runs"][label] = {"samples_to_target": samples_to_target(run), "wall_s": time.perf_counter() - t0,
                              "curve": [{k: r[k] for k in ("samples", "eval_normalized_return", "eval_normalized_length")} for r in rows],
                              "config": dataclasses.asdict(read_run_config(RunFolder(run))[0].ppo)}  # fmt: skip
        print(f"{label}: target at {out['runs'][label]['samples_to_target']} samples", flush=True)
    out["zero_shot"] = zero_shot_row
    scratch = out["runs"]["from scratch"]["samples_to_target"]
    tuned = out["runs"]["fine-tuned from the tracker"]["samples_to_target"]
    if zero_shot_row["normalized_length"] >= 1.0 and zero_shot_row["normalized_return"] >= SINGLE_CLIP_TARGET:
        tuned = 0  # the tracker as it is already meets it
    out["ratio"] = (tuned / scratch) if (scratch and tuned is not None) else None
    out["samples_to_target"] = {"scratch": scratch, "finetune": tuned}
    return out


def plot(record: dict, path: Path) -> Path:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4.2), constrained_layout=True)
    a, b = fig.subplots(1, 2)
    curve = record["tracker_curve"]
    s = [c["samples"] for c in curve]
    a.plot(s, [c["eval_normalized_return"] for c in curve], label="eval clips from frame 0: return")
    a.plot(s, [c["eval_normalized_length"] for c in curve], label="eval clips from frame 0: length")
    a.plot(s, [c["train_normalized_return"] for c in curve], ls="--", label="training episodes (random starts): return")
    a.plot(s, [c["train_success_rate"] for c in curve], ls=":", label="training episodes: success")
    a.set_xlabel("PPO samples")
    a.set_ylim(0, 1)
    a.grid(alpha=0.3)
    a.legend(fontsize=7)
    a.set_title("the tracker's training")
    if record.get("finetune"):
        for label, r in record["finetune"]["runs"].items():
            b.plot([c["samples"] for c in r["curve"]], [c["eval_normalized_return"] for c in r["curve"]], label=label)
        b.axhline(SINGLE_CLIP_TARGET, color="grey", ls=":")
        b.set_xlabel("PPO samples")
        b.set_ylabel("normalized return from frame 0")
        b.set_ylim(0, 1)
        b.grid(alpha=0.3)
        b.legend(fontsize=8)
        b.set_title(f"one held-out walk ({record['finetune']['clip']})")
    fig.savefig(path, dpi=90)
    return path


def bound_fraction(summary: dict) -> str:
    """The share of action components at the action bound, or "-" in results written before it was measured."""
    return f"{summary['action_bound_fraction']:.3f}" if "action_bound_fraction" in summary else "-"


def training_clips(info: dict) -> str:
    """"N D_T clips", or with mirror images in the library "N D_T clips and their N mirror images"."""
    if info.get("mirror"):
        return f"{info['n_clips'] // 2} D_T clips and their {info['n_clips'] // 2} mirror images"
    return f"{info['n_clips']} D_T clips"


def speeds_phrase(speeds: list[float]) -> str:
    """", the clips also played 1.15x as fast" for a recipe's speeds (nothing without)."""
    return f", the clips also played {' and '.join(f'{v:g}x' for v in speeds)} as fast" if speeds else ""


def gamma_phrase(gamma: float) -> str:
    """", PPO discount 0.99" for a recipe's gamma other than the 0.95 every earlier recipe trained with (nothing at 0.95)."""
    return f", PPO discount {gamma:g}" if gamma != PREDATED["gamma"] else ""


def kl_phrase(desired_kl: float | None) -> str:
    """", a KL-adaptive learning rate (0.02 per update)" for a recipe's desired_kl (nothing without)."""
    return f", a KL-adaptive learning rate ({desired_kl:g} per update)" if desired_kl is not None else ""


def recipe_summary(tracker: Path) -> dict | None:
    """How the tracker was trained, from the recipe.json that `imitation.recipe --export` writes
    beside it (None for a tracker trained otherwise): seed, control law, seconds per phase and in all."""
    path = Path(tracker) / "recipe.json"
    if not path.is_file():
        return None
    record = json.loads(path.read_text())
    try:
        seconds = {phase: float(v["wall_s"]) for phase, v in record["phases"].items()}
        if "selection" in record:
            seconds["selection"] = float(record["selection"]["wall_s"])
        settings = with_predated(record["recipe"])
        return {"seed": settings["seed"], "velocity_feedforward": bool(settings["velocity_feedforward"]),
                "base_mirror": bool(settings["base_mirror"]), "speeds": [float(v) for v in settings["speeds"]],
                "prioritised_starts": bool(settings["prioritised_starts"]), "gamma": float(settings["gamma"]),
                "desired_kl": settings["desired_kl"],
                "seconds": seconds, "total_wall_s": float(record["total_wall_s"]), "started": record.get("started")}  # fmt: skip
    except (KeyError, TypeError, ValueError) as exc:
        raise SystemExit(f"{path}: not a recipe record (imitation.recipe): {exc!r}") from exc


def training_sentence(record: dict) -> str:
    """The page's sentence on how long the tracker trained (the recipe's whole run when it has one)."""
    recipe = record.get("tracker_recipe")
    if recipe is None:
        return f"{record['tracker_wall_h']:.2f} h of training."
    parts = ", ".join(f"{phase} {s:.0f} s" for phase, s in recipe["seconds"].items())
    law = "PD targets led by the servo lag" if recipe["velocity_feedforward"] else "plain PD targets"
    if recipe.get("base_mirror"):
        law += ", the base on the mirror images too"
    law += speeds_phrase(recipe.get("speeds") or [])
    if recipe.get("prioritised_starts"):
        law += ", start frames drawn by failure"
    law += gamma_phrase(recipe.get("gamma", PREDATED["gamma"]))
    law += kl_phrase(recipe.get("desired_kl"))
    return (f"trained end to end by `python -m imitation.recipe` (seed {recipe['seed']}, {law}) in "
            f"{recipe['total_wall_s'] / 3600:.2f} h ({parts}).")


def markdown(record: dict) -> str:
    lines = [
        "# The general walking tracker (`models/tracker`)",
        "",
        f"`{record['command']}` — {record['date']}, commit {record['commit']}, {record['machine']['cpu']} "
        f"({record['machine']['cores']} cores). Tracker: {training_clips(record['tracker_info'])} "
        f"({', '.join(record['tracker_info']['filter']['content'])}, all styles), {record['tracker_samples']:,} PPO samples, "
        f"{training_sentence(record)}",
        "",
        "## Zero-shot, from frame 0 (one deterministic episode per clip)",
        "",
        "| clips | n | success | normalized return | normalized length | G-MPJPE (mm) | sim. frames at a joint limit | action components at the bound |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, g in record["zero_shot"].items():
        s = g["summary"]
        lines.append(f"| {name} | {g['clips']} | {s['success_rate']:.0%} | {s['normalized_return']:.3f} | "
                     f"{s['normalized_length']:.3f} | {s['g_mpjpe_mm']:.0f} | {s['joint_limit_fraction']:.2f} | "
                     f"{bound_fraction(s)} |")  # fmt: skip
    walks = record["zero_shot"][HELD_OUT_WALKS]["summary"]
    met = meets_targets(walks)
    lines += [
        "",
        f"Targets on the held-out D_R walks: success >= {TARGET_SUCCESS:.0%}, normalized return >= {TARGET_RETURN}: "
        f"**{'met' if met else 'not met'}** ({walks['success_rate']:.0%}, {walks['normalized_return']:.3f}).",
        "",
        f"![training curve and fine-tuning]({record['plot']})",
    ]
    ft = record.get("finetune")
    if ft:
        st = ft["samples_to_target"]
        lines += [
            "",
            f"## Fine-tuning on a held-out walk (`{ft['clip']}`, {ft['frames']} frames; budget {ft['budget']:,} samples each)",
            "",
            "The clip is the held-out walk with the median zero-shot return (a typical clip) unless `--finetune-clip` names one. "
            f"Single-clip target: normalized return >= {SINGLE_CLIP_TARGET} with the whole clip tracked from frame 0. "
            f"Zero-shot the tracker scores {ft['zero_shot']['normalized_return']:.3f} (length {ft['zero_shot']['normalized_length']:.3f}).",
            "",
            "| start | samples to the target | wall time (s) |",
            "|---|---:|---:|",
            f"| from scratch | {st['scratch'] if st['scratch'] is not None else 'not within the budget'} | {ft['runs']['from scratch']['wall_s']:.0f} |",
            f"| fine-tuned from the tracker | {st['finetune'] if st['finetune'] is not None else 'not within the budget'} | "
            f"{ft['runs']['fine-tuned from the tracker']['wall_s']:.0f} |",
            "",
            *([f"The from-scratch run is reused from `{reused['command']}` ({reused['date']}, commit {reused['commit']}): it does "
               "not depend on the tracker, and its sample count does not depend on the machine's load.", ""]
              if (reused := ft["runs"]["from scratch"].get("reused_from")) else []),
            f"Ratio fine-tune / scratch: **{ft['ratio']:.2f}**" if ft["ratio"] is not None else "Ratio: not measurable (a run missed the target within the budget).",
            "",
            "A lower bar, from the same curves: the first evaluation that tracks the whole clip (normalized length 1), and the best",
            "frame-0 return:",
            "",
            "| start | samples to the whole clip tracked | best frame-0 return (at samples) |",
            "|---|---:|---:|",
        ]
        for label, r in ft["runs"].items():
            whole = next((c["samples"] for c in r["curve"] if c["eval_normalized_length"] >= 1.0 - 1e-9), None)
            best = max(r["curve"], key=lambda c: c["eval_normalized_return"])
            lines.append(f"| {label} | {int(whole) if whole is not None else 'not within the budget'} | "
                         f"{best['eval_normalized_return']:.3f} ({int(best['samples'])}) |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tracker", type=Path, default=REPO / "models" / "tracker")
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--models", type=Path, default=REPO / "models")
    ap.add_argument("--cosmo-clips", type=int, default=3)
    ap.add_argument("--finetune-budget", type=int, default=1_000_000, help="samples per run (0: skip the fine-tuning study)")
    ap.add_argument("--finetune-clip", default="median", help="the held-out walk to fine-tune on: 'median' (the walk "
                    "with the median zero-shot return) or a D_R walk's name")
    ap.add_argument("--scratch-from", type=Path, help="reuse the from-scratch run of this earlier tracker.json (same clip, "
                    "budget and PPO settings, else refused): only the fine-tune from the tracker is trained")
    ap.add_argument("--work", type=Path, default=REPO / "runs" / "tracker_benchmark")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--render", type=Path, help="only rewrite the page from this results JSON (no evaluation)")
    args = ap.parse_args(argv)
    if args.render is not None:
        record = json.loads(args.render.read_text())
        write_results("tracker", record, markdown(record), args.out)
        print(markdown(record))
        return 0
    ensure_dataset(args.data, args.mocap)
    args.work.mkdir(parents=True, exist_ok=True)
    tracker = RunFolder(args.tracker)
    train_config, info = read_run_config(tracker)
    curve = read_curve(tracker.learning_curve)
    groups = group_clips(args.data, args.models, args.work / "cache", args.cosmo_clips)
    record = {**header(), "tracker": str(args.tracker), "tracker_info": {**{k: info[k] for k in ("n_clips", "n_frames", "filter")}, "mirror": train_config.mirror},
              "tracker_samples": trained_samples(tracker.model_files("final")[0]), "tracker_wall_h": (curve[-1]["wall_s"] / 3600) if curve else 0.0,
              "tracker_recipe": recipe_summary(args.tracker), "tracker_curve": curve,
              "zero_shot": zero_shot(args.tracker, groups, args.work)}  # fmt: skip
    if args.finetune_budget:
        walks = groups[HELD_OUT_WALKS]
        per_clip = record["zero_shot"][HELD_OUT_WALKS]["per_clip"]
        name, clip = pick_finetune_clip(walks, per_clip, args.finetune_clip)
        row = per_clip[name]
        record["finetune"] = finetune(args.tracker, name, clip, args.finetune_budget, args.work, row, args.scratch_from)
    args.out.mkdir(parents=True, exist_ok=True)
    record["plot"] = plot(record, args.out / "tracker.png").name
    publish("tracker", record, markdown(record), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
