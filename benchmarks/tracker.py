"""How well do trackers perform motion they never saw? Every group, zero-shot, from frame 0.

    python benchmarks/tracker.py [--tracker models/tracker [--tracker runs/OTHER ...]] [--split ref|val]
        [--data data/bandai2.npz] [--mocap ../shared/mocap] [--models models] [--cosmo-clips 3]
        [--perturbed-episodes 10] [--start-velocity-noise-radps 0.02] [--finetune-budget 0] [--scratch-from OLD.json]
        [--name tracker] [--out benchmarks/results]

1. Each tracker, one deterministic episode per clip from frame 0 (imitation.evaluate), on the same
   clips in one run, per group:
   - `--split ref` (the test page, `tracker.md`): the held-out D_R walks, turns, runs and gestures (wave
     and raise both hands); the CMU clips of `--mocap`/cmu, never trained on (another lab, another
     skeleton, 120 fps): the walks 12_01, 02_01, 131_01 and 131_02, and the jumps of 01_01 (reported,
     not a target); the D_R walks from starts perturbed by `--start-velocity-noise-radps` (every hinge's starting
     velocity, `--perturbed-episodes` episodes a clip, seeded); the physical benchmark's real-mocap row
     (benchmarks/physical_plausibility.py: every D_R walk; its figures are the held-out walks' own
     episodes above, the same deterministic rollouts); generated COSMO clips; and a
     sample of the training clips.
   - `--split val` (the page levers are chosen on, `tracker_validation.md`): the same contents from the
     validation takes carved from D_T (imitation split "val"), and those walks perturbed; never D_R or CMU.
   Per group: success (the whole clip without early termination), normalized return, normalized length,
   G-MPJPE over the clips performed whole and over all of them, joint-limit and action-bound shares.
   Targets (issue "a judge for all real motion") are checked for the first tracker.
2. Fine-tuning (--finetune-budget > 0, test page only): on one held-out D_R walk (--finetune-clip;
   default the walk with the first tracker's median zero-shot return), `imitation.train --init TRACKER`
   against training from scratch, both stopping at the single-clip target (normalized return >= 0.7 with
   the whole clip tracked from frame 0): the samples each needs. Target: fine-tuning needs <= 1/5 of
   scratch's samples.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing
import shutil
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from benchmarks.lib.common import DEFAULT_MOCAP, REPO, RESULTS, evenly_spread, header, made_by, publish, write_results
from cosmo.cli import deprecated_alias
from cosmo.data.build import ensure_dataset
from cosmo.data.clip import save_clip
from imitation.callbacks import reached_target, read_curve
from imitation.clip_source import clip_from_motion_file
from imitation.config import EvalConfig, TrainConfig
from imitation.evaluate import evaluate
from imitation.library import ClipFilter, gather_clips, retarget_all, save_library
from imitation.lineage import LINEAGE, read_lineage, with_scores, write_lineage
from imitation.recipe import PREDATED, with_predated
from imitation.run_folder import RunFolder, predated, read_run_config, trained_samples
from imitation.train import train

#: The recipe studies' bar on the held-out walks (experiments/tracker_recipe.py, tracker_runs.py).
TARGET_SUCCESS = 0.8
TARGET_RETURN = 0.65
SINGLE_CLIP_TARGET = 0.7
CONTENTS = {
    "walks": ("walk",),
    "turns": ("walk-turn-left", "walk-turn-right"),
    "runs": ("run",),
    "gestures": ("wave-both-hands", "raise-up-both-hands"),
}
HELD_OUT_WALKS = "held-out walks"
"""The GROUPS key of the D_R walks."""
GROUPS = {f"held-out {kind}": ClipFilter(content=content, split="ref") for kind, content in CONTENTS.items()}
"""The D_R groups of the test page (group name -> clip filter)."""
VALIDATION_GROUPS = {f"validation {kind}": ClipFilter(content=content, split="val") for kind, content in CONTENTS.items()}
"""The same contents from D_T's validation takes."""
CMU_WALKS_GROUP = "CMU walks (another lab and skeleton, 120 fps)"
CMU_GROUPS = {CMU_WALKS_GROUP: ("12_01_walk.bvh", "02_01.bvh", "131_01.bvh", "131_02.bvh"),
              "CMU jumps (reported, not a target)": ("01_01.bvh",)}
PHYSICAL_ROW = "physical benchmark's real-mocap row (every held-out walk)"
TRAIN_GROUP = "training clips (a sample of D_T fit)"
TRAIN_SAMPLE = 20
COSMO_GROUP = "COSMO clips (480 frames)"
#: Success targets of the first tracker per group (the issue's), and G-MPJPE on the walks performed whole.
SUCCESS_TARGETS = {"held-out walks": 0.95, "held-out turns": 0.95, "held-out runs": 0.70, "held-out gestures": 0.90,
                   CMU_WALKS_GROUP: 1.0, "held-out walks, perturbed starts": 0.90, PHYSICAL_ROW: 0.95}
WHOLE_G_MPJPE_TARGET_MM = 80.0
#: The metrics kept per clip of a group's row.
CLIP_KEYS = ("normalized_return", "normalized_length", "success_rate", "g_mpjpe_mm", "joint_limit_fraction", "action_bound_fraction")
#: The figures of a group that --record-scores keeps in the lineage.
SCORE_KEYS = ("success_rate", "normalized_return", "whole_g_mpjpe_mm", "g_mpjpe_mm")


def perturbed_name(walks: str) -> str:
    """The group name of a walk group's perturbed-start episodes."""
    return f"{walks}, perturbed starts"


def meets_targets(summary: dict) -> bool:
    """Whether an evaluation summary meets the recipe studies' bar (success and normalized return)."""
    return summary["success_rate"] >= TARGET_SUCCESS and summary["normalized_return"] >= TARGET_RETURN


def fallen_clips(row: dict) -> list[str]:
    """The clips of one tracker's evaluation row (its per_clip, as zero_shot writes it) that it does not
    finish from frame 0 (success below 1), sorted by name."""
    return sorted(name for name, clip in row["per_clip"].items() if clip["success_rate"] < 1)


def physical_walks(walks: list) -> list:
    """The physical benchmark's real-mocap clips among the D_R walks (benchmarks.plausibility.clips: every
    one of them)."""
    return list(walks)


def group_clips(data: Path, models: Path, cache: Path, cosmo_clips: int, mocap: Path | None = None, split: str = "ref") -> dict[str, list]:
    """(name, clip) per group, retargeted: the D_R groups (split "ref"), with the CMU clips of `mocap`,
    a sample of the training clips and `cosmo_clips` COSMO clips; or the validation groups (split "val")."""
    groups = {name: gather_clips([data], selection) for name, selection in (GROUPS if split == "ref" else VALIDATION_GROUPS).items()}
    if split == "ref":
        if mocap is not None:
            for name, files in CMU_GROUPS.items():
                missing = [f for f in files if not (mocap / "cmu" / f).is_file()]
                if missing:
                    raise SystemExit(f"{mocap / 'cmu'} lacks {missing}: the cross-source group {name!r} needs them")
                groups[name] = [(Path(f).stem, clip_from_motion_file(mocap / "cmu" / f)) for f in files]
        clips = gather_clips([data], ClipFilter(split="fit"))
        groups[TRAIN_GROUP] = [clips[i] for i in evenly_spread(len(clips), TRAIN_SAMPLE)]
        if cosmo_clips:
            from benchmarks.lib.retarget_clips import generated_clips

            groups[COSMO_GROUP] = [(n, c) for n, kind, c in generated_clips(data, models, cache, cosmo_clips) if kind == "cosmo"]
    return {name: retarget_all(clips, workers=2) for name, clips in groups.items()}


def row_of(result: dict, clips: list, seconds: float) -> dict:
    """One group's row from an evaluate() result: its summary, the G-MPJPE over the episodes performed
    whole, and per clip its mean metrics."""
    per_clip = result["per_clip"] or {clips[0][0]: result["summary"]}
    whole = [e["g_mpjpe_mm"] for e in result["episodes"] if e["success"]]
    return {
        "clips": len(clips), "episodes": len(result["episodes"]), "seconds": seconds,
        "summary": {**result["summary"], "whole_g_mpjpe_mm": float(np.mean(whole)) if whole else None},
        "per_clip": {k: {m: v[m] for m in CLIP_KEYS} for k, v in per_clip.items()},
    }


def subset_row(row: dict, names: list[str]) -> dict:
    """A group's row restricted to some of its clips (one episode each: their own rollouts)."""
    per_clip = {n: row["per_clip"][n] for n in names}
    summary = {k: float(np.mean([c[k] for c in per_clip.values()])) for k in CLIP_KEYS}
    whole = [c["g_mpjpe_mm"] for c in per_clip.values() if c["success_rate"] >= 1]
    summary |= {"episodes": len(names), "whole_g_mpjpe_mm": float(np.mean(whole)) if whole else None}
    return {"clips": len(names), "episodes": len(names), "seconds": 0.0, "summary": summary, "per_clip": per_clip}


def zero_shot(tracker: Path, groups: dict[str, list], work: Path, perturbed_episodes: int = 0, noise_radps: float = 0.02,
              seed: int = 0) -> dict[str, dict]:
    """Per group, one deterministic episode a clip from frame 0; with `perturbed_episodes`, each walk
    group also from that many starts perturbed by `noise_radps` (seeded by `seed`); the physical
    benchmark's row from the held-out walks' own episodes."""
    out = {}
    work.mkdir(parents=True, exist_ok=True)
    for name, clips in groups.items():
        library = save_library(work / f"{len(out)}.npz", clips)
        t0 = time.perf_counter()
        out[name] = row_of(evaluate(tracker, EvalConfig(clip=library, episodes=1)), clips, time.perf_counter() - t0)
        report(name, out[name])
        if perturbed_episodes and name.endswith(" walks"):
            t0 = time.perf_counter()
            config = EvalConfig(clip=library, episodes=perturbed_episodes, start_velocity_noise_radps=noise_radps, seed=seed)
            out[perturbed_name(name)] = row_of(evaluate(tracker, config), clips, time.perf_counter() - t0)
            report(perturbed_name(name), out[perturbed_name(name)])
        if name == HELD_OUT_WALKS:
            out[PHYSICAL_ROW] = subset_row(out[name], [n for n, _ in physical_walks(clips)])
    return out


def report(name: str, row: dict) -> None:
    s = row["summary"]
    print(f"{name}: {row['clips']} clips, {row['episodes']} episodes, success {s['success_rate']:.2f}, return "
          f"{s['normalized_return']:.3f}, length {s['normalized_length']:.3f}, G-MPJPE {s['g_mpjpe_mm']:.0f} mm", flush=True)


def targets(groups: dict[str, dict]) -> list[dict]:
    """The issue's targets for one tracker's groups: {what, target, value, met} (groups not scored are left out)."""
    out = [{"what": f"{name}: success", "target": f">= {bar:.0%}", "value": f"{groups[name]['summary']['success_rate']:.0%}",
            "met": groups[name]["summary"]["success_rate"] >= bar - 1e-9} for name, bar in SUCCESS_TARGETS.items() if name in groups]
    if HELD_OUT_WALKS in groups:
        whole = groups[HELD_OUT_WALKS]["summary"]["whole_g_mpjpe_mm"]
        out.append({"what": "held-out walks performed whole: G-MPJPE", "target": f"<= {WHOLE_G_MPJPE_TARGET_MM:.0f} mm",
                    "value": "none whole" if whole is None else f"{whole:.0f} mm",
                    "met": whole is not None and whole <= WHOLE_G_MPJPE_TARGET_MM})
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
             scratch_from: Path | None = None) -> dict:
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
                             target_return=SINGLE_CLIP_TARGET, init=init, tensorboard=False, progress_bar=False)
        t0 = time.perf_counter()
        train(config, {})
        rows = read_curve(RunFolder(run).learning_curve)
        out["runs"][label] = {"samples_to_target": samples_to_target(run), "wall_s": time.perf_counter() - t0,
                              "curve": [{k: r[k] for k in ("samples", "eval_normalized_return", "eval_normalized_length")} for r in rows],
                              "config": dataclasses.asdict(read_run_config(RunFolder(run))[0].ppo)}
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
    first = next(iter(record["trackers"].values()))
    curve = first["curve"]
    s = [c["samples"] for c in curve]
    a.plot(s, [c["eval_normalized_return"] for c in curve], label="eval clips from frame 0: return")
    a.plot(s, [c["eval_normalized_length"] for c in curve], label="eval clips from frame 0: length")
    a.plot(s, [c["train_normalized_return"] for c in curve], ls="--", label="training episodes (random starts): return")
    a.plot(s, [c["train_success_rate"] for c in curve], ls=":", label="training episodes: success")
    a.set_xlabel("PPO samples")
    a.set_ylim(0, 1)
    a.grid(alpha=0.3)
    a.legend(fontsize=7)
    a.set_title(f"the training of {next(iter(record['trackers']))}")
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
    else:
        b.set_axis_off()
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
                "seconds": seconds, "total_wall_s": float(record["total_wall_s"]), "started": record.get("started")}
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


def tracker_description(info: dict) -> str:
    """One tracker's training in a sentence: its clips, samples and how it was trained."""
    lineage = info.get("lineage")
    how = training_sentence(info) if not lineage else "; ".join(
        f"stage {st['stage']}: {st['how']}, {st['samples']:,} samples in {st['hours']:.2f} h" for st in lineage["stages"])
    return (f"{training_clips(info['info'])} ({', '.join(info['info']['filter']['content']) or 'every content'}, split "
            f"{info['info']['filter']['split']}), {info['samples']:,} PPO samples in all; {how}")


def fmt_mm(value: float | None) -> str:
    return "-" if value is None else f"{value:.0f}"


def summary_table(record: dict) -> list[str]:
    """The short table of the first tracker's groups in plain words (the README's): what share of each
    kind of clip it performs whole from frame 0, and how closely."""
    label, first = next(iter(record["trackers"].items()))
    lines = [f"| motion ({label}, zero-shot from frame 0) | clips | performed whole | normalized return | joint error on those (mm) |",
             "|---|---:|---:|---:|---:|"]
    for name, g in first["groups"].items():
        s = g["summary"]
        n = f"{g['clips']}" if g["episodes"] == g["clips"] else f"{g['clips']} x {g['episodes'] // g['clips']} starts"
        lines.append(f"| {name} | {n} | {s['success_rate']:.0%} | {s['normalized_return']:.2f} | {fmt_mm(s.get('whole_g_mpjpe_mm'))} |")
    return lines


#: The README's rows: (group of the test page, how the README names it).
README_GROUPS = (("held-out walks", "held-out walks"), ("held-out walks, perturbed starts", "the same walks, 10 slightly perturbed starts each"),
                 ("held-out turns", "held-out turns"), ("held-out runs", "held-out runs"),
                 ("held-out gestures", "held-out wave and raise gestures"),
                 ("CMU walks (another lab and skeleton, 120 fps)", "CMU walks (another lab, skeleton and frame rate)"))


def readme_table(record: dict) -> str:
    """The README's table of the first tracker on the test clips (README_GROUPS): episodes, share performed
    whole from frame 0, normalized return and G-MPJPE over the clips performed whole."""
    groups = next(iter(record["trackers"].values()))["groups"]
    lines = ["| motion | clips | performed whole | normalized return | joint error when whole (mm) |", "|---|---:|---:|---:|---:|"]
    for key, label in README_GROUPS:
        g, s = groups[key], groups[key]["summary"]
        lines.append(f"| {label} | {g['episodes']} | {s['success_rate']:.0%} | {s['normalized_return']:.2f} | {fmt_mm(s.get('whole_g_mpjpe_mm'))} |")
    return "\n".join(lines)


def markdown(record: dict) -> str:
    test = record["split"] == "ref"
    lines = [
        "# The general tracker on motion it never saw" if test else "# Trackers on the validation takes of D_T (levers are chosen here)",
        "",
        f"{made_by(record)}, {record['machine']['cpu']} "
        f"({record['machine']['cores']} cores).",
        "",
        *[f"- **{label}**: {tracker_description(t)}" for label, t in record["trackers"].items()],
        "",
        "## Zero-shot, from frame 0 (one deterministic episode a clip; perturbed: "
        f"{record['perturbed_episodes']} starts a clip, every hinge's velocity perturbed by {record['noise_radps']:g} rad/s)",
        "",
        "Success: the whole clip without early termination. G-MPJPE: mean global joint error over the frames tracked, "
        "over the clips performed whole and over all.",
        "",
        "| clips | tracker | n | success | normalized return | normalized length | G-MPJPE whole (mm) | G-MPJPE all (mm) | frames at a joint limit | actions at the bound |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    names = list(next(iter(record["trackers"].values()))["groups"])
    for name in names:
        for label, t in record["trackers"].items():
            g = t["groups"][name]
            s = g["summary"]
            n = f"{g['clips']}" if g["episodes"] == g["clips"] else f"{g['clips']} x {g['episodes'] // g['clips']}"
            lines.append(f"| {name} | {label} | {n} | {s['success_rate']:.0%} | {s['normalized_return']:.3f} | "
                         f"{s['normalized_length']:.3f} | {fmt_mm(s.get('whole_g_mpjpe_mm'))} | {s['g_mpjpe_mm']:.0f} | "
                         f"{s['joint_limit_fraction']:.2f} | {bound_fraction(s)} |")
    lines += ["", "## In short", "", *summary_table(record)]
    label, first = next(iter(record["trackers"].items()))
    checks = targets(first["groups"])
    if checks:
        lines += ["", f"## Targets, for {label}", "", "| what | target | value | met |", "|---|---|---:|---|"]
        lines += [f"| {c['what']} | {c['target']} | {c['value']} | {'yes' if c['met'] else '**no**'} |" for c in checks]
    lines += ["", f"![training curve and fine-tuning]({record['plot']})"]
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
        ]
    return "\n".join(lines)


def tracker_record(tracker: Path, groups: dict[str, list], work: Path, args) -> dict:
    """One tracker's training facts and its rows over the groups (torch on one thread: the trackers may
    be scored side by side, one process each)."""
    import torch

    torch.set_num_threads(1)
    run = RunFolder(tracker)
    train_config, info = read_run_config(run)
    stages = read_lineage(tracker)
    curve = read_curve(run.learning_curve)
    return {"path": str(tracker), "info": {**{k: info[k] for k in ("n_clips", "n_frames", "filter")}, "mirror": train_config.mirror},
            "samples": trained_samples(run.model_files("final")[0]), "curve": curve,
            "tracker_recipe": recipe_summary(tracker), "tracker_wall_h": (curve[-1]["wall_s"] / 3600) if curve else 0.0,
            "lineage": {"stages": [dataclasses.asdict(st) for st in stages]} if stages else None,
            "groups": zero_shot(tracker, groups, work, args.perturbed_episodes, args.noise_radps, args.seed)}


def tracker_labels(trackers: list[Path]) -> list[str]:
    """Unique labels of the trackers (their folder names, with the parent's where two share one)."""
    names = [t.name for t in trackers]
    labels = [f"{t.parent.name}/{t.name}" if names.count(t.name) > 1 else t.name for t in trackers]
    if len(set(labels)) != len(labels):
        raise SystemExit(f"--tracker: give distinct folders, got {[str(t) for t in trackers]}")
    return labels


def parser() -> argparse.ArgumentParser:
    """The command line of `python benchmarks/tracker.py`."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tracker", type=Path, action="append", help="a tracker's run folder; several are scored side by side "
                    "on the same clips, the first against the targets (default: models/tracker)")
    ap.add_argument("--split", choices=("ref", "val"), default="ref", help="ref: the test page (D_R, CMU); val: D_T's validation takes")
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--models", type=Path, default=REPO / "models")
    ap.add_argument("--cosmo-clips", type=int, default=3, help="generated COSMO clips on the test page (0: none)")
    ap.add_argument("--perturbed-episodes", type=int, default=10, help="perturbed starts a walk (0: none)")
    ap.add_argument("--start-velocity-noise-radps", dest="noise_radps", type=float, default=0.02,
                    help="standard deviation of the starting hinge velocities' noise (rad/s)")
    deprecated_alias(ap, "--noise-radps", "--start-velocity-noise-radps")
    ap.add_argument("--seed", type=int, default=0, help="seed of the perturbed starts")
    ap.add_argument("--finetune-budget", type=int, default=0, help="samples per run of the fine-tuning study on the test "
                    "page (0: skip it)")
    ap.add_argument("--finetune-clip", default="median", help="the held-out walk to fine-tune on: 'median' (the walk "
                    "with the median zero-shot return) or a D_R walk's name")
    ap.add_argument("--scratch-from", type=Path, help="reuse the from-scratch run of this earlier tracker.json (same clip, "
                    "budget and PPO settings, else refused): only the fine-tune from the tracker is trained")
    ap.add_argument("--work", type=Path, default=REPO / "runs" / "tracker_benchmark")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--name", help="results file stem (default: tracker for --split ref, tracker_validation for val)")
    ap.add_argument("--workers", type=int, default=2, help="processes scoring the trackers side by side (one tracker each)")
    ap.add_argument("--render", type=Path, help="only rewrite the page from this results JSON (no evaluation)")
    ap.add_argument("--record-scores", action="store_true", help="write the first tracker's figures per group into the "
                    "last stage of its lineage.json, under the split (imitation.lineage)")
    return ap


def checked_trackers(args: argparse.Namespace) -> list[Path]:
    """The --tracker folders (default models/tracker), each refused clearly before any work when it
    holds no policy, or (with --record-scores) when the first has no lineage to record in."""
    if args.perturbed_episodes < 0 or not args.noise_radps >= 0:
        raise SystemExit("--perturbed-episodes must be >= 0 and --start-velocity-noise-radps >= 0")
    trackers = [Path(t) for t in (args.tracker or [REPO / "models" / "tracker"])]
    for t in trackers:
        RunFolder(t).model_files("final")  # a clear error for a folder without a policy, before any work
    if args.record_scores and not read_lineage(trackers[0]):
        raise SystemExit(f"--record-scores: {trackers[0]} has no {LINEAGE} to record the scores in")
    return trackers


def score_trackers(trackers: list[Path], groups: dict, args: argparse.Namespace) -> dict[str, dict]:
    """{label: tracker_record} of every tracker on the same clips: in this process, or one spawned
    process per tracker (at most --workers at once)."""
    labels = tracker_labels(trackers)
    jobs = [(t, groups, args.work / label, args) for label, t in zip(labels, trackers)]
    if args.workers <= 1 or len(trackers) == 1:
        rows = [tracker_record(*job) for job in jobs]
    else:  # spawned, not forked: a fork of a process that has run torch can deadlock in the child
        with ProcessPoolExecutor(max_workers=args.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            rows = list(pool.map(tracker_record, *zip(*jobs)))
    return dict(zip(labels, rows))


def record_scores(tracker: Path, record: dict, name: str, split: str) -> None:
    """Write the first tracker's figures per group into the last stage of `tracker`'s lineage.json, under `split`."""
    rows = next(iter(record["trackers"].values()))["groups"]
    scores = {"page": f"benchmarks/results/{name}.md", "commit": record["commit"], "date": record["date"],
              "groups": {g: {k: row["summary"][k] for k in SCORE_KEYS} for g, row in rows.items()}}
    write_lineage(tracker, with_scores(read_lineage(tracker), split, scores))


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    name = args.name or ("tracker" if args.split == "ref" else "tracker_validation")
    if args.render is not None:
        record = json.loads(args.render.read_text())
        write_results(name, record, markdown(record), args.out)
        print(markdown(record))
        return 0
    trackers = checked_trackers(args)
    ensure_dataset(args.data, args.mocap)
    args.work.mkdir(parents=True, exist_ok=True)
    groups = group_clips(args.data, args.models, args.work / "cache", args.cosmo_clips if args.split == "ref" else 0,
                         args.mocap if args.split == "ref" else None, args.split)
    record = {**header(), "split": args.split, "perturbed_episodes": args.perturbed_episodes, "noise_radps": args.noise_radps,
              "seed": args.seed, "trackers": {}}
    record["trackers"] = score_trackers(trackers, groups, args)
    if args.finetune_budget and args.split == "ref":
        walks = groups[HELD_OUT_WALKS]
        per_clip = next(iter(record["trackers"].values()))["groups"][HELD_OUT_WALKS]["per_clip"]
        clip_name, clip = pick_finetune_clip(walks, per_clip, args.finetune_clip)
        record["finetune"] = finetune(trackers[0], clip_name, clip, args.finetune_budget, args.work, per_clip[clip_name], args.scratch_from)
    args.out.mkdir(parents=True, exist_ok=True)
    record["plot"] = plot(record, args.out / f"{name}.png").name
    publish(name, record, markdown(record), args.out)
    if args.record_scores:
        record_scores(trackers[0], record, name, args.split)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
