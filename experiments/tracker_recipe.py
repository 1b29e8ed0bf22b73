"""Does the tracker recipe train in the 2-hour budget, end to end, and does it reach the targets?

Runs (or continues, or reads when finished) the whole recipe of the shipped tracker as one measured
run (imitation.recipe: from scratch on the D_T walks and turns, then the mirrored low-rate
fine-tune), then scores its result and the shipped tracker side by side, in the same run, from
frame 0 on the held-out D_R walks (one deterministic episode each, imitation.evaluate), the clips
that item 3's targets (success >= 80 %, normalized return >= 0.65) are on. The wall-clock figure is
the sum of the two phases as recipe.json measured them (retargeting included, evaluation not).

With --cap the budget also bounds the training (the issue's "in <= 2 h, as many samples as the
throughput gives"): the recipe runs under --max-wall-s = the budget less --setup-reserve-s (the
trainings' clocks start after their clips are retargeted), so a slower machine trains fewer samples
and the page says how many of the planned ones it reached. With --select-checkpoints N the recipe
ends with its selection step (imitation.selection: the fine-tune's checkpoints at k/N of its samples,
its final and its in-training best, scored on the D_T walks) inside the budget (the trainings then
leave --select-reserve-s to it), and only the winner is scored held out.

    python experiments/tracker_recipe.py [--out-run runs/tracker_recipe] [--budget-h 2] [--cap] [--baseline models/tracker]
        [--seed 0] [--select-checkpoints 3 --select-reserve-s 300]
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from benchmarks.lib.common import DEFAULT_MOCAP, REPO, header, provenance, publish
from benchmarks.tracker import (
    GROUPS,
    HELD_OUT_WALKS,
    TARGET_RETURN,
    TARGET_SUCCESS,
    fallen_clips,
    gamma_phrase,
    kl_phrase,
    meets_targets,
    speeds_phrase,
    zero_shot,
)
from cosmo.data.build import ensure_dataset
from cosmo.dataclass_cli import none_or
from experiments import RESULTS
from imitation.library import gather_clips, retarget_all
from imitation.recipe import PREDATED, RecipeConfig, train_recipe
from imitation.run_folder import trained_samples


def held_out_walks(data: Path, style: tuple[str, ...], every: int) -> list:
    """benchmarks/tracker.py's held-out D_R walks (of these styles; every `every`-th), retargeted."""
    selection = dataclasses.replace(GROUPS[HELD_OUT_WALKS], style=style)
    return retarget_all(gather_clips([data], selection)[::every], workers=2)


def selection_lines(selection: dict) -> list[str]:
    """The selection step's candidates and their scores on the training clips, the winner marked."""
    lines = [f"Selection inside the budget: the fine-tune's candidates from frame 0 on {selection['clips']} training clips "
             f"({', '.join(selection['content'])}, split {selection['split']}; nothing held out), highest normalized return "
             f"wins; only the winner (**{selection['winner']}**) is scored held out above.", "",
             "| candidate | fine-tune samples | success | normalized return | G-MPJPE (mm) | seconds |", "|---|---:|---:|---:|---:|---:|"]
    for label, c in selection["candidates"].items():
        s = c["summary"]
        name = f"**{label}** (winner)" if label == selection["winner"] else label
        lines.append(f"| {name} | {c['samples']:,} | {s['success_rate']:.0%} | {s['normalized_return']:.3f} | {s['g_mpjpe_mm']:.0f} | {c['seconds']:.0f} |")
    return [*lines, ""]


def markdown(record: dict) -> str:
    r = record["recipe"]
    total_h = r["total_wall_s"] / 3600
    lines = [
        "# The tracker recipe, trained end to end in one measured run",
        "",
        provenance(record),
        "",
        f"Recipe folder `{r['folder']}` (`python -m imitation.recipe`, seed {r['recipe']['seed']}"
        f"{', PD targets led by the servo lag (velocity_feedforward)' if r['recipe'].get('velocity_feedforward') else ''}"
        f"{', the base trained on the mirror images too (base_mirror)' if r['recipe'].get('base_mirror') else ''}"
        f"{', start frames drawn by failure over rates pooled per worker (prioritised_starts)' if r['recipe'].get('prioritised_starts') else ''}"
        f"{gamma_phrase(r['recipe'].get('gamma', PREDATED['gamma']))}"
        f"{kl_phrase(r['recipe'].get('desired_kl'))}"
        f"{speeds_phrase(r['recipe'].get('speeds') or [])}); wall-clock measured around "
        "each whole phase (retargeting the clips included), evaluation not included.",
        "",
        "| phase | samples | wall-clock (s) | samples/s | invocations |",
        "|---|---:|---:|---:|---:|",
    ]
    for phase, p in r["phases"].items():
        lines.append(f"| {phase} | {p['samples']:,} | {p['wall_s']:.0f} | {p['samples'] / max(p['wall_s'], 1e-9):.0f} | {p['invocations']} |")
    capped: list[str] = []
    if record.get("cap_s") is not None:
        planned = r["recipe"]["base_timesteps"] + r["recipe"]["mirror_timesteps"]
        schedules = {p.get("learning_rate_schedule", "linear") for p in r["phases"].values()}  # records before the field: "linear"
        kept = f"{record['budget_h'] * 3600 - record['cap_s']:.0f} s kept for retargeting and set-up"
        limits = [p.get("limit_s") for p in r["phases"].values()]
        if limits and all(limit is not None for limit in limits):  # what each phase's training clock was given, as recorded
            given = " and ".join(f"{limit:.0f} s ({phase})" for phase, limit in zip(r["phases"], limits, strict=True))
            kept += f"; of it the trainings were given at most {given}, each phase what the budget left it"
        capped = [f"Capped (`--cap`): the recipe was given {record['cap_s']:.0f} s of the budget "
                  f"({kept}); they reached "
                  f"{r['total_samples']:,} of the {planned:,} planned samples ({r['total_samples'] / planned:.0%}).",
                  "Learning rates decayed to 0 over each phase's share of the budget or its planned samples, whichever it would reach first "
                  "(`linear-wall`)." if schedules == {"linear-wall"} else
                  "Learning rates decayed over the planned samples (`linear`), so the budget stopped them mid-schedule."
                  if schedules == {"linear"} else f"Learning-rate schedules: {sorted(schedules)}.", ""]
    within = "within" if total_h <= record["budget_h"] else "**over**"
    lost = sum(p.get("unmeasured_invocations", 0) for p in [*r["phases"].values(), r.get("selection", {})])
    if "selection" in r:
        lines.append(f"| selection ({len(r['selection']['candidates'])} candidates on {r['selection']['clips']} D_T clips) | | "
                     f"{r['selection']['wall_s']:.0f} | | |")
    lines += [f"| **total** | {r['total_samples']:,} | {r['total_wall_s']:.0f} | "
              f"{r['total_samples'] / max(r['total_wall_s'], 1e-9):.0f} | |", "", *capped,
              f"**{total_h:.2f} h**, {within} the {record['budget_h']:g}-h budget." if not lost else
              f"**{total_h:.2f} h** at least ({lost} invocation(s) were killed before recording their time): "
              f"not shown to fit the {record['budget_h']:g}-h budget.", "",
              f"Held out, from frame 0 ({record['clips']} D_R walks; targets: success >= {TARGET_SUCCESS:.0%}, "
              f"normalized return >= {TARGET_RETURN}), side by side in this run:", "",
              "| tracker | samples | success | normalized return | G-MPJPE (mm) | targets |", "|---|---:|---:|---:|---:|---|"]
    for label, row in record["trackers"].items():
        s = row["summary"]
        lines.append(f"| {label} (`{row['path']}`) | {row['samples']:,} | {s['success_rate']:.0%} | {s['normalized_return']:.3f} | "
                     f"{s['g_mpjpe_mm']:.0f} | {'**meets both**' if meets_targets(s) else 'misses'} |")
    lines.append("")
    if "selection" in r:
        lines += selection_lines(r["selection"])
    for label, row in record["trackers"].items():  # which walks each one falls on, so that a gap reads as falls or as tracking
        fell = fallen_clips(row)
        lines.append(f"- {label} falls on {len(fell)} of {len(row['per_clip'])}" + (f": {', '.join(fell)}" if fell else ""))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--out-run", type=Path, default=REPO / "runs" / "tracker_recipe", help="the recipe folder (continued if it exists)")
    ap.add_argument("--baseline", type=Path, default=REPO / "models" / "tracker", help="the tracker scored beside the recipe's")
    ap.add_argument("--budget-h", type=float, default=2.0, help="the wall-clock budget the total is held against")
    ap.add_argument("--cap", action="store_true", help="train only as long as the budget allows (less --setup-reserve-s)")
    ap.add_argument("--setup-reserve-s", type=float, default=600.0, help="--cap: seconds of the budget kept for retargeting and set-up")
    ap.add_argument("--base-timesteps", type=int, default=RecipeConfig.base_timesteps)
    ap.add_argument("--mirror-timesteps", type=int, default=RecipeConfig.mirror_timesteps)
    ap.add_argument("--envs", type=int, default=RecipeConfig.envs)
    ap.add_argument("--eval-every", type=int, default=RecipeConfig.eval_every)
    ap.add_argument("--seed", type=int, default=RecipeConfig.seed, help="seed of both trainings")
    ap.add_argument("--select-checkpoints", type=int, default=RecipeConfig.select_checkpoints,
                    help="N > 0: end the recipe with its selection among the fine-tune's weights (imitation.selection)")
    ap.add_argument("--select-reserve-s", type=float, default=RecipeConfig.select_reserve_s,
                    help="--cap with --select-checkpoints: seconds the trainings leave to the selection")
    ap.add_argument("--velocity-feedforward", action=argparse.BooleanOptionalAction, default=RecipeConfig.velocity_feedforward,
                    help="train with the PD targets led by the servos' damping lag (env velocity_feedforward)")
    ap.add_argument("--base-mirror", action=argparse.BooleanOptionalAction, default=RecipeConfig.base_mirror,
                    help="train the base on the clips' mirror images as well (recipe base_mirror)")
    ap.add_argument("--prioritised-starts", action=argparse.BooleanOptionalAction, default=RecipeConfig.prioritised_starts,
                    help="draw start frames by failure, over failure rates pooled per worker (recipe prioritised_starts)")
    ap.add_argument("--gamma", type=float, default=RecipeConfig.gamma, help="PPO discount of both trainings (recipe gamma)")
    ap.add_argument("--desired-kl", type=none_or(float), default=RecipeConfig.desired_kl,
                    help="KL-adaptive learning rate of both trainings: the approximate KL each update aims at (recipe desired_kl; none: the rate schedule alone)")
    ap.add_argument("--speeds", default="", help="comma-separated factors: both trainings also on the clips played that many "
                    "times as fast (recipe speeds; default: none)")
    ap.add_argument("--content", default=",".join(RecipeConfig.content), help="comma-separated contents trained on")
    ap.add_argument("--style", default="", help="comma-separated styles of the training and held-out clips (default: all)")
    ap.add_argument("--every", type=int, default=1, help="score every N-th held-out walk (1: all)")
    ap.add_argument("--work", type=Path, default=REPO / "runs" / "tracker_recipe_benchmark")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--name", default="tracker_recipe", help="results page name (<out>/<name>.md and .json)")
    args = ap.parse_args(argv)
    if args.every < 1 or not args.budget_h > 0:
        raise SystemExit(f"--every must be >= 1 and --budget-h > 0, got {args.every} and {args.budget_h}")
    cap_s = args.budget_h * 3600 - args.setup_reserve_s if args.cap else None
    if cap_s is not None and not cap_s > 0:
        raise SystemExit(f"--cap: --setup-reserve-s ({args.setup_reserve_s:g} s) must leave part of the {args.budget_h:g}-h budget to train")
    if not (args.baseline / "final_model.zip").is_file():
        raise SystemExit(f"--baseline {args.baseline}: no final_model.zip there (a run folder or an export)")
    try:
        speeds = tuple(float(v) for v in args.speeds.split(",") if v)
    except ValueError as exc:
        raise SystemExit(f"--speeds: {exc}") from None
    ensure_dataset(args.data, args.mocap)
    style = tuple(s for s in args.style.split(",") if s)
    export = args.work / "export"
    recipe = train_recipe(RecipeConfig(data=args.data, content=tuple(args.content.split(",")), style=style, out=args.out_run, base_timesteps=args.base_timesteps,
                                       mirror_timesteps=args.mirror_timesteps, envs=args.envs, eval_every=args.eval_every, seed=args.seed,
                                       max_wall_s=cap_s, export=export, select_checkpoints=args.select_checkpoints,
                                       select_reserve_s=args.select_reserve_s, velocity_feedforward=args.velocity_feedforward,
                                       base_mirror=args.base_mirror, speeds=speeds,
                                       prioritised_starts=args.prioritised_starts, gamma=args.gamma,
                                       desired_kl=args.desired_kl))
    walks = held_out_walks(args.data, style, args.every)
    record = {**header(), "budget_h": args.budget_h, "cap_s": cap_s, "clips": len(walks), "every": args.every,
              "recipe": {**recipe, "folder": str(args.out_run)}, "trackers": {}}
    for label, path in (("recipe", export), ("baseline", args.baseline)):
        row = zero_shot(path, {HELD_OUT_WALKS: walks}, args.work / label)[HELD_OUT_WALKS]
        record["trackers"][label] = {**row, "path": str(path), "samples": trained_samples(path / "final_model.zip")}
    publish(args.name, record, markdown(record), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
