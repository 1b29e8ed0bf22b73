"""The tracker recipe as one command, timed end to end (models/tracker/recipe.json holds the
settings the shipped tracker was trained with; the measurements behind the defaults:
experiments/settings.md).

    python -m imitation.recipe --data data/bandai2.npz --out runs/tracker_recipe [--export DIR] [--max-wall-s 7200]

Two trainings (imitation.train) in one folder:
1. `base/`: one policy from scratch on the D_T walks and turns (all styles; with --base-mirror their
   mirror images too), with clips drawn by failure rate (--base-timesteps samples) and, by default, velocity feed-forward of the PD targets
   (env velocity_feedforward, which the fine-tune inherits);
2. `mirror/`: that policy fine-tuned (--init base) on the same clips and their left-right mirror
   images at a low learning rate (--mirror-timesteps samples, --mirror-learning-rate);
and, with --select-checkpoints N > 0, a selection among the fine-tune's weights (imitation.selection):
its checkpoints nearest 1/N .. (N-1)/N of its samples, its final weights and its in-training best, each
scored from frame 0 on the training clips of --select-content (`select/` holds them retargeted); the
highest normalized return is the recipe's result (exported with --export). Under --max-wall-s the
trainings leave --select-reserve-s of the budget to it.

`recipe.json` beside them records each phase's samples and wall-clock seconds as measured around
the whole phase (retargeting the clips included), the selection's scores and seconds, and their
total, written after every phase. The
same command continues an interrupted recipe: a finished phase is skipped, an unfinished one is
resumed (--resume) and its seconds add up; an invocation killed outright (no time to record its
seconds) is counted in `unmeasured_invocations`, and the total is then a lower bound. `--export` writes the fine-tune with its whole history
(imitation.export: both phases' samples, the joined learning curve) and a copy of recipe.json
beside it, so that a shipped tracker says how, and in how long, it was trained.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import json
import os
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from cosmo.cli import cli_main
from cosmo.data.atomic import atomic_path
from cosmo.dataclass_cli import add_arguments, from_dict, given_options, to_dict
from imitation.config import PPOConfig, Split, TrainConfig
from imitation.errors import ImitationConfigError
from imitation.run_folder import RunFolder, read_run_config, trained_samples
from imitation.train import train

PHASES = ("base", "mirror")
#: Settings that may change between invocations of one recipe folder (the rest define what is trained).
RESUMABLE = ("export", "max_wall_s", "progress_bar", "select_workers")
#: Settings of what is trained that a record may predate, with the value every record before them was
#: trained with (a record without one is read as made with that value, so that another is refused).
PREDATED = {"velocity_feedforward": False, "base_mirror": False, "speeds": [], "prioritised_starts": False, "gamma": 0.95, "desired_kl": None}


@dataclass(frozen=True)
class RecipeConfig:
    """The tracker recipe: a training from scratch, then a mirrored fine-tune from it."""

    data: Path = Path("data/bandai2.npz")
    """Motion dataset file (python -m cosmo.data build) the clips come from."""
    content: tuple[str, ...] = ("walk", "walk-turn-left", "walk-turn-right")
    """Content labels to train on (several, or comma-separated)."""
    style: tuple[str, ...] = ()
    """Style labels to train on (none: every style)."""
    split: Split = "train"
    """"train" (D_T), "ref" (D_R) or "all"."""
    out: Path = Path("runs/tracker_recipe")
    """Recipe folder: base/ and mirror/ run folders and recipe.json."""
    base_timesteps: int = 4_500_000
    """Samples of the training from scratch."""
    mirror_timesteps: int = 1_500_000
    """Samples of the fine-tune on the clips and their mirror images."""
    mirror_learning_rate: float = 3e-5
    """PPO learning rate of the fine-tune (the base's other PPO and env settings are kept)
    (measured: experiments/settings.md)."""
    seed: int = 0
    """Seed of both trainings."""
    velocity_feedforward: bool = True
    """Train with the PD targets led by the servos' damping lag (env velocity_feedforward); the
    fine-tune keeps the base's env settings, so both phases use it. A record without this setting
    reads as off (measured: experiments/settings.md)."""
    base_mirror: bool = False
    """Train the base on the clips and their left-right mirror images as well (train --mirror), so
    that every gait is seen in both handednesses for the whole training rather than only in the
    fine-tune's low-learning-rate samples. Off: the base trains on the clips alone (a record without
    this setting reads so) (measured: experiments/settings.md)."""
    speeds: tuple[float, ...] = ()
    """Both trainings also train on every clip played this many times as fast, one copy per factor
    (train --speeds; the fine-tune on their mirror images too), so that the policy practises faster
    gaits than the training clips hold. None: the clips at their own speed (a record without this
    setting reads so) (measured: experiments/settings.md)."""
    prioritised_starts: bool = False
    """Draw the start frames by failure too (env start_sampling "failure": 30-frame bins weighted by
    their running rate of falls within 2 s), with the running failure rates of clips and start bins
    pooled over each worker's environments (env failure_stats "worker") rather than kept per
    environment. The fine-tune inherits both. Off: start frames uniform and the rates per environment
    (a record without this setting reads so) (measured: experiments/settings.md)."""
    gamma: float = 0.95
    """PPO discount of both trainings (the fine-tune inherits the base's). 0.95 (DeepMimic's): at 30 Hz
    the returns look about 20 steps (0.7 s) ahead. A record without this setting reads as 0.95
    (why: experiments/settings.md)."""
    desired_kl: float | None = 0.02
    """KL-adaptive learning rate of both trainings (ppo desired_kl; the fine-tune inherits the base's):
    each update's rate scaled so that it moves the policy by about this approximate KL; `none`: the rate
    schedule alone (PPOConfig.desired_kl). A record without this setting reads as none
    (measured: experiments/settings.md)."""
    envs: int = 16
    """Parallel environments of both trainings."""
    eval_every: int = 100_000
    """Samples between the periodic evaluations (learning-curve points) of both trainings."""
    max_wall_s: float | None = None
    """Wall-clock budget of the whole recipe in seconds, over all invocations (none: no limit):
    the base gets its share by samples, the fine-tune what is left; a phase that its share stops is
    exported as it stands. Each phase's learning rate then decays to 0 over its share of the budget
    (ppo learning_rate_schedule "linear-wall"), or over its samples if it reaches them first, so a
    budgeted phase ends annealed; a phase started without a budget keeps its sample schedule."""
    select_checkpoints: int = 0
    """Selection among the fine-tune's weights: its checkpoints nearest k/N of its samples (k = 1 ..
    N-1), its final weights and its in-training best, scored on the training clips of
    select_content; the best return is exported. 0: no selection, the final weights are exported."""
    select_content: tuple[str, ...] = ("walk",)
    """Content labels of the training clips (of the recipe's styles and split) the selection scores on."""
    select_reserve_s: float = 300.0
    """With select_checkpoints and max_wall_s: seconds of the budget the trainings leave to the selection
    (measured: experiments/settings.md)."""
    select_workers: int = 2
    """Processes that score the selection's candidates side by side."""
    export: Path | None = None
    """Write the recipe's result here with its whole history (replaced if it exists): the
    fine-tune's final weights, or the selection's winner."""
    progress_bar: bool = False
    """Show the trainings' progress bars."""

    def __post_init__(self) -> None:
        if self.base_timesteps < 1 or self.mirror_timesteps < 1:
            raise ImitationConfigError(f"base_timesteps and mirror_timesteps must be >= 1, got {self.base_timesteps}, {self.mirror_timesteps}")
        PPOConfig(gamma=self.gamma, desired_kl=self.desired_kl)  # the base's checks of both, at the edge
        if not self.mirror_learning_rate > 0:
            raise ImitationConfigError(f"mirror_learning_rate must be > 0, got {self.mirror_learning_rate}")
        if self.max_wall_s is not None and not self.max_wall_s > 0:
            raise ImitationConfigError(f"max_wall_s must be > 0 seconds (or none), got {self.max_wall_s}")
        if self.select_checkpoints < 0 or self.select_workers < 1 or not self.select_reserve_s >= 0:
            raise ImitationConfigError(f"select_checkpoints must be >= 0, select_workers >= 1 and select_reserve_s >= 0, got "
                                       f"{self.select_checkpoints}, {self.select_workers}, {self.select_reserve_s}")
        if self.select_checkpoints and not self.select_content:
            raise ImitationConfigError("select_content must name at least one content label to score the selection on")
        if self.select_checkpoints and self.max_wall_s is not None and not self.select_reserve_s < self.max_wall_s:
            raise ImitationConfigError(f"select_reserve_s ({self.select_reserve_s:g} s) must leave part of max_wall_s "
                                       f"({self.max_wall_s:g} s) to the trainings")
        if not Path(self.data).is_file():
            raise FileNotFoundError(f"motion dataset not found: {self.data} (build it with python -m cosmo.data build)")


def phase_config(recipe: RecipeConfig, phase: str) -> tuple[TrainConfig, dict]:
    """(TrainConfig, the options "given" to imitation.train) of one phase of the recipe."""
    out = Path(recipe.out).resolve()
    common = {"clips": [str(Path(recipe.data).resolve())], "content": list(recipe.content), "style": list(recipe.style),
              "split": recipe.split, "seed": recipe.seed, "envs": recipe.envs, "eval_every": recipe.eval_every,
              "progress_bar": recipe.progress_bar, "out": str(out / phase), **({"speeds": list(recipe.speeds)} if recipe.speeds else {})}
    # under a budget each phase's learning rate decays to 0 by its share of the budget (or its samples)
    schedule = {"learning_rate_schedule": "linear-wall"} if recipe.max_wall_s is not None else {}
    if phase == "base":
        env = {"clip_sampling": "failure", "velocity_feedforward": recipe.velocity_feedforward,
               **({"start_sampling": "failure", "failure_stats": "worker"} if recipe.prioritised_starts else {})}
        ppo = {**schedule, **({"gamma": recipe.gamma} if recipe.gamma != PPOConfig.gamma else {}),
               **({"desired_kl": recipe.desired_kl} if recipe.desired_kl is not None else {})}
        given = {**common, "timesteps": recipe.base_timesteps, "env": env, **({"ppo": ppo} if ppo else {}),
                 **({"mirror": True} if recipe.base_mirror else {})}
    elif phase == "mirror":
        given = {**common, "timesteps": recipe.mirror_timesteps, "init": str(out / "base"), "mirror": True,
                 "ppo": {"learning_rate": recipe.mirror_learning_rate, **schedule}}
    else:
        raise ImitationConfigError(f"unknown recipe phase {phase!r}; the phases are {list(PHASES)}")
    if schedule:  # the phase's share of the budget, so that its schedule can decay over it (run_phase sets what is left)
        given["max_wall_s"] = recipe.max_wall_s
    return from_dict(TrainConfig, given, "train", ImitationConfigError), given


def as_json(recipe: RecipeConfig) -> dict:
    """The recipe's settings as recipe.json holds them (paths as strings, tuples as lists)."""
    return json.loads(json.dumps(to_dict(recipe), default=str))


def with_predated(settings: dict) -> dict:
    """A recipe record's settings with those it predates (PREDATED) read as what it was trained
    with: the one reading of an old record, for resuming it and for every page that reports it."""
    return {**PREDATED, **settings}


def read_record(recipe: RecipeConfig) -> dict:
    """The recipe folder's recipe.json (a fresh record when there is none); an error when it was
    started with other settings (each difference named). A setting the record predates takes the
    value given now (and is recorded), except those of PREDATED, which read as what the record was
    trained with."""
    path = Path(recipe.out) / "recipe.json"
    mine = {k: v for k, v in as_json(recipe).items() if k not in RESUMABLE}
    if not path.is_file():
        return {"recipe": as_json(recipe), "phases": {}}
    record = json.loads(path.read_text())
    record["recipe"] = with_predated(record["recipe"])
    saved = {k: v for k, v in record["recipe"].items() if k not in RESUMABLE}
    changed = {k: (saved[k], mine.get(k)) for k in sorted(saved) if saved[k] != mine.get(k)}
    if changed:
        what = "; ".join(f"{k}: saved {o!r}, given {n!r}" for k, (o, n) in changed.items())
        raise ImitationConfigError(f"{path} was started with other settings ({what}); only {list(RESUMABLE)} may change")
    record["recipe"] = {**as_json(recipe), **{k: v for k, v in record["recipe"].items() if k not in RESUMABLE}}
    return record


def write_record(recipe: RecipeConfig, record: dict, folder: Path | None = None) -> None:
    """recipe.json in the recipe folder (or in `folder`, e.g. the exported policy's, so that a
    shipped tracker says how and how fast it was trained), with the totals filled in."""
    phases = record["phases"].values()
    record["total_wall_s"] = sum(p["wall_s"] for p in phases) + record.get("selection", {}).get("wall_s", 0.0)
    record["total_samples"] = sum(p["samples"] for p in phases)
    with atomic_path(Path(folder or recipe.out) / "recipe.json") as tmp:
        tmp.write_text(json.dumps(record, indent=2, default=str) + "\n")


def phase_limit(recipe: RecipeConfig, record: dict, phase: str) -> float | None:
    """Seconds the phase may still run under --max-wall-s (None: no limit)."""
    if recipe.max_wall_s is None:
        return None
    budget = recipe.max_wall_s - (recipe.select_reserve_s if recipe.select_checkpoints else 0.0)
    spent = {p: v["wall_s"] for p, v in record["phases"].items()}
    if phase == "base":
        share = recipe.base_timesteps / (recipe.base_timesteps + recipe.mirror_timesteps)
        return budget * share - spent.get("base", 0.0)
    return budget - sum(spent.values())


def run_phase(recipe: RecipeConfig, record: dict, phase: str) -> None:
    """Train (or continue) one phase and add its samples and seconds to the record."""
    config, given = phase_config(recipe, phase)
    run = RunFolder(Path(config.out))
    entry = record["phases"].setdefault(phase, {"run": str(run.root), "samples": 0, "wall_s": 0.0, "invocations": 0, "unmeasured_invocations": 0})
    trained_with = read_run_config(run)[0] if run.config_json.is_file() else config  # a started phase keeps its schedule
    entry["learning_rate_schedule"] = trained_with.ppo.learning_rate_schedule
    if entry.pop("running_since", None) is not None:  # an invocation was killed mid-phase: its seconds are lost
        entry["unmeasured_invocations"] += 1
    if run.final_model.is_file() and trained_samples(run.final_model) >= config.timesteps:
        print(f"[recipe] {phase}: finished already ({trained_samples(run.final_model)} samples, {entry['wall_s']:.0f} s)", flush=True)
        return
    if phase == "base" and run.final_model.is_file() and (Path(recipe.out) / "mirror" / "config.json").is_file():
        # a base the budget stopped early: the fine-tune started from it as it was, so it stays so
        print(f"[recipe] base: the fine-tune started from it at {trained_samples(run.final_model)} samples; not trained further", flush=True)
        return
    limit = phase_limit(recipe, record, phase)
    if limit is not None and limit <= 0:
        print(f"[recipe] {phase}: the --max-wall-s budget is spent; not trained further", flush=True)
        return
    if run.config_json.is_file():  # an interrupted phase: the same command continues it
        given = {"out": str(run.root), "resume": True, "timesteps": config.timesteps, "progress_bar": recipe.progress_bar}
        config = dataclasses.replace(config, resume=True)
    if limit is not None:
        given["max_wall_s"] = limit
        config = dataclasses.replace(config, max_wall_s=limit)
    print(f"[recipe] {phase}: training to {config.timesteps} samples in {run.root}"
          + (f" (at most {limit:.0f} s)" if limit is not None else ""), flush=True)
    entry["limit_s"] = limit  # the training clock this invocation was given (None: no limit)
    entry["running_since"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    write_record(recipe, record)  # a kill before the end leaves this mark: the total is then a lower bound
    t0 = time.perf_counter()
    try:
        train(config, given)
    finally:  # an exception (Ctrl-C) still counts the seconds it trained
        entry["wall_s"] += time.perf_counter() - t0
        entry["invocations"] += 1
        entry.pop("running_since")
        if run.final_model.is_file():
            entry["samples"] = trained_samples(run.final_model)
        write_record(recipe, record)


def run_selection(recipe: RecipeConfig, record: dict) -> None:
    """Score the fine-tune's candidate weights on the training clips and record the winner
    (imitation.selection); a finished selection is kept as it is."""
    from imitation.library import ClipFilter
    from imitation.selection import pick_winner, score_candidates, selection_library, spaced_candidates

    done = record.get("selection", {})
    if "winner" in done:
        print(f"[recipe] select: finished already (winner {done['winner']}, {done['wall_s']:.0f} s)", flush=True)
        return
    # an invocation killed mid-selection left its mark: its seconds are lost, and the total is then a lower bound
    unmeasured = done.get("unmeasured_invocations", 0) + ("running_since" in done)
    record["selection"] = {"running_since": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"), "unmeasured_invocations": unmeasured}
    write_record(recipe, record)
    run = RunFolder((Path(recipe.out) / "mirror").resolve())
    t0 = time.perf_counter()
    candidates = spaced_candidates(run, recipe.select_checkpoints)
    selection = ClipFilter(content=recipe.select_content, style=recipe.style, split=recipe.split)
    library, names = selection_library(recipe.data, selection, 1, Path(recipe.out) / "select")
    print(f"[recipe] select: {len(candidates)} candidates ({', '.join(c.label for c in candidates)}) on {len(names)} clips", flush=True)
    scores = score_candidates(candidates, run.root, library, recipe.select_workers)
    winner = pick_winner(candidates, scores)
    record["selection"] = {
        "clips": len(names), "content": list(recipe.select_content), "split": recipe.split, "winner": winner.label,
        "candidates": {c.label: {"model": str(c.model), "stats": str(c.stats), "samples": c.samples, **scores[c.label]} for c in candidates},
        "wall_s": time.perf_counter() - t0, "unmeasured_invocations": unmeasured,
    }
    write_record(recipe, record)
    print(f"[recipe] select: {winner.label} ({winner.samples} samples), return "
          f"{scores[winner.label]['summary']['normalized_return']:.3f}, in {record['selection']['wall_s']:.0f} s", flush=True)


def result_files(record: dict) -> tuple[Path, Path] | None:
    """(model zip, VecNormalize pickle) of the selection's winner; None without a selection (the final weights)."""
    selection = record.get("selection")
    if selection is None or "winner" not in selection:
        return None
    won = selection["candidates"][selection["winner"]]
    return Path(won["model"]), Path(won["stats"])


def train_recipe(recipe: RecipeConfig) -> dict:
    """Run (or continue) the recipe; returns its record (recipe.json)."""
    record = read_record(recipe)
    record.setdefault("started", _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"))
    record["machine"] = {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count()}
    for phase in PHASES:
        run_phase(recipe, record, phase)
    if recipe.select_checkpoints:
        run_selection(recipe, record)
    if recipe.export is not None:
        from imitation.export import export_policy

        record["export"] = str(export_policy(Path(recipe.out) / "mirror", Path(recipe.export), result_files(record)))
        write_record(recipe, record, Path(recipe.export))
    write_record(recipe, record)
    phases = ", ".join(f"{p} {v['wall_s']:.0f} s" for p, v in record["phases"].items())
    if "selection" in record:
        phases += f", select {record['selection']['wall_s']:.0f} s"
    print(f"[recipe] {record['total_samples']} samples in {record['total_wall_s'] / 3600:.2f} h ({phases})", flush=True)
    return record


@cli_main
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m imitation.recipe", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser, RecipeConfig)
    train_recipe(from_dict(RecipeConfig, given_options(parser.parse_args(argv)), "recipe", ImitationConfigError))
    return 0


if __name__ == "__main__":
    sys.exit(main())
