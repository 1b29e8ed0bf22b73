"""Every 2-h recipe run side by side: how each was trained, what it scored held out, and how the runs spread.

Reads the tracker_recipe pages (experiments/results/tracker_recipe*.json, each written by
`experiments/tracker_recipe.py`: one run of `imitation.recipe` scored from frame 0 on the 21 held-out
D_R walks beside the shipped tracker in the same run). Two pages of one recipe folder started at the
same time are one training (a page that re-scored it, e.g. with a selection step, supersedes the
earlier one): each training is counted once. No rollout is run: the figures are the pages' own.

It answers what one page cannot: whether item 3's targets (success >= 80 %, normalized return >= 0.65
on the held-out walks) are a property of the recipe or of a draw. The spread of the returns across
runs, the share of runs that meet both targets, and the walks that most runs fall on are computed from
every run at once, so a new page moves them.

    python experiments/tracker_runs.py [--page tracker_recipe_ff_seed0 --page ...]
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

import numpy as np

from benchmarks.lib.common import header, provenance, publish
from benchmarks.tracker import TARGET_RETURN, TARGET_SUCCESS, fallen_clips, meets_targets
from cosmo.errors import CosmoPhysError
from experiments import RESULTS
from imitation.recipe import PREDATED, with_predated

#: the pages this report reads by default: every tracker_recipe page in the results folder
PATTERN = "tracker_recipe*.json"
#: the learning-rate schedule of today's recipe under a budget; runs on another (the first capped run's
#: `linear`, which decayed over the planned samples and was cut with its rate still at 42-58 % of its
#: start) are listed but left out of the spread, as a since-mended defect rather than the recipe's draw
SPREAD_SCHEDULE = "linear-wall"


class NotARecipePage(CosmoPhysError, ValueError):
    """A results file that is not a tracker_recipe page (no recipe record or no scored trackers)."""


def levers(settings: dict) -> str:
    """Short label of what a recipe changed from the first recipe (plain PD targets, base on the
    clips only, uniform start frames, discount 0.95, constant learning rate per schedule)."""
    parts = ["lead" if settings["velocity_feedforward"] else "plain"]
    if settings["base_mirror"]:
        parts.append("base-mirror")
    if settings["speeds"]:
        parts.append("speeds " + "/".join(f"{v:g}" for v in settings["speeds"]))
    if settings["prioritised_starts"]:
        parts.append("prio")
    if settings["gamma"] != PREDATED["gamma"]:
        parts.append(f"gamma {settings['gamma']:g}")
    if settings["desired_kl"] is not None:
        parts.append(f"KL {settings['desired_kl']:g}")
    return " + ".join(parts)


def read_page(path: Path) -> dict:
    """One run's row from a tracker_recipe page's JSON. Raises NotARecipePage naming what is missing."""
    if not path.is_file():
        raise NotARecipePage(f"no results file {path}")
    record = json.loads(path.read_text())
    missing = [k for k in ("recipe", "trackers", "command", "date", "commit") if k not in record]
    if missing:
        raise NotARecipePage(f"{path} is not a tracker_recipe page (missing {missing})")
    run, trackers = record["recipe"], record["trackers"]
    if "recipe" not in trackers or "baseline" not in trackers:
        raise NotARecipePage(f"{path}: its trackers are {sorted(trackers)}, not the recipe's and the shipped baseline's")
    settings = with_predated(run["recipe"])
    base = run["phases"]["base"]
    mine, shipped = trackers["recipe"], trackers["baseline"]
    return {
        "page": path.stem, "date": record["date"], "commit": record["commit"], "command": record["command"],
        "training": [str(settings["out"]), str(run.get("started"))], "seed": int(settings["seed"]),
        "levers": levers(settings), "schedule": base.get("learning_rate_schedule") or "linear",
        "samples": int(run["total_samples"]), "wall_h": float(run["total_wall_s"]) / 3600,
        "base_samples_per_s": float(base["samples"]) / float(base["wall_s"]),
        "winner": (run.get("selection") or {}).get("winner", "final"),
        "success": float(mine["summary"]["success_rate"]), "return": float(mine["summary"]["normalized_return"]),
        "g_mpjpe_mm": float(mine["summary"]["g_mpjpe_mm"]),
        "falls": fallen_clips(mine),
        "walks": len(mine["per_clip"]),
        "shipped_success": float(shipped["summary"]["success_rate"]), "shipped_return": float(shipped["summary"]["normalized_return"]),
    }


def distinct_runs(rows: list[dict]) -> tuple[list[dict], dict[str, str]]:
    """The rows with one per training (recipe folder and start time), the latest page of each, in the
    order they were started; and {superseded page: the page kept}."""
    latest: dict[tuple, dict] = {}
    for row in sorted(rows, key=lambda r: r["date"]):
        latest[tuple(row["training"])] = row
    kept = sorted(latest.values(), key=lambda r: r["training"][1])
    names = {tuple(r["training"]): r["page"] for r in kept}
    superseded = {r["page"]: names[tuple(r["training"])] for r in rows if names[tuple(r["training"])] != r["page"]}
    return kept, superseded


def meets(row: dict) -> bool:
    """Whether a run's held-out figures meet item 3's targets (benchmarks.tracker.meets_targets)."""
    return meets_targets({"success_rate": row["success"], "normalized_return": row["return"]})


def spread(rows: list[dict]) -> dict:
    """How the held-out figures of the runs spread: mean, sample standard deviation and range of the
    return and the success; how many runs meet each target and both; and, if a run's return were
    normal with that mean and deviation, the chance one run meets the return target and that two
    independent runs (the shipping rule's two seeds) both do."""
    from scipy.stats import norm

    returns = np.array([r["return"] for r in rows])
    success = np.array([r["success"] for r in rows])
    sd = float(returns.std(ddof=1)) if len(rows) > 1 else float("nan")
    p_one = float(norm.sf(TARGET_RETURN, loc=returns.mean(), scale=sd)) if len(rows) > 1 and sd > 0 else float("nan")
    return {"runs": len(rows), "return_mean": float(returns.mean()), "return_sd": sd,
            "return_min": float(returns.min()), "return_max": float(returns.max()),
            "success_mean": float(success.mean()), "success_min": float(success.min()), "success_max": float(success.max()),
            "meet_success": int((success >= TARGET_SUCCESS).sum()), "meet_return": int((returns >= TARGET_RETURN).sum()),
            "meet_both": sum(meets(r) for r in rows), "p_return_one_run": p_one, "p_return_two_runs": p_one**2}


def fall_tally(rows: list[dict]) -> dict[str, int]:
    """{held-out walk: how many of the runs fall on it}, most-fallen first (walks no run falls on left out)."""
    counts = Counter(name for row in rows for name in row["falls"])
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def markdown(record: dict) -> str:
    rows, s = record["runs"], record["spread"]
    lines = ["# Every 2-h recipe run, side by side", "", provenance(record), "",
             f"{len(rows)} trainings of `python -m imitation.recipe`, each scored by `experiments/tracker_recipe.py` from frame 0 "
             "on the held-out D_R walks beside the shipped tracker (`models/tracker`) in the same run, in the order they were started. "
             f"Targets: success >= {TARGET_SUCCESS:.0%} and normalized return >= {TARGET_RETURN}. Levers: `plain` or `lead` PD targets "
             "(`--no-velocity-feedforward` / the default), `base-mirror` (`--base-mirror`), `prio` (`--prioritised-starts`), "
             "`gamma` (`--gamma`), `KL` (`--desired-kl`); schedule `linear` decays the rate over the planned samples, "
             "`linear-wall` over the phase's share of the budget.", "",
             "| page | seed | levers | schedule | samples (M) | hours | base samples/s | weights | success | return | G-MPJPE (mm) | falls on | both targets | shipped, same run |",
             "|---|---:|---|---|---:|---:|---:|---|---:|---:|---:|---|---|---|"]
    for r in rows:
        lines.append(f"| `{r['page']}` | {r['seed']} | {r['levers']} | {r['schedule']} | {r['samples'] / 1e6:.2f} | {r['wall_h']:.2f} | "
                     f"{r['base_samples_per_s']:.0f} | {r['winner']} | {r['success']:.0%} | {r['return']:.3f} | {r['g_mpjpe_mm']:.0f} | "
                     f"{len(r['falls'])} of {r['walks']} | {'**met**' if meets(r) else 'missed'} | "
                     f"{r['shipped_success']:.0%} / {r['shipped_return']:.3f} |")
    if record["superseded"]:
        lines += ["", "Pages of a training scored again later (the later page is the row): "
                  + "; ".join(f"`{a}` -> `{b}`" for a, b in record["superseded"].items()) + "."]
    left_out = [r["page"] for r in rows if r["schedule"] != record["spread_schedule"]]
    lines += ["", "## Spread", "",
              f"Over the {s['runs']} runs on the `{record['spread_schedule']}` schedule"
              + (f" (left out: {', '.join(f'`{p}`' for p in left_out)}, trained on another schedule)." if left_out else "."), "",
              f"- Return: mean {s['return_mean']:.3f}, standard deviation {s['return_sd']:.3f}, range {s['return_min']:.3f}-{s['return_max']:.3f}; "
              f"reached by {s['meet_return']} of the {s['runs']} runs.",
              f"- Success: mean {s['success_mean']:.0%}, range {s['success_min']:.0%}-{s['success_max']:.0%}; "
              f"reached by {s['meet_success']} of the {s['runs']} runs.",
              f"- Both targets: {s['meet_both']} of {s['runs']} runs.",
              f"- Were a run's return normal with that mean and deviation, one run would reach {TARGET_RETURN} with chance "
              f"{s['p_return_one_run']:.2f}, and two independent runs (two seeds of one change, the shipping rule) with chance "
              f"{s['p_return_two_runs']:.2f}. The runs differ in their levers, so this pools changes that moved the mean "
              "with the seeds' own spread; it says how far the recipe family is from the target, not what one lever does.",
              "", "## Falls", "", f"How many of those {s['runs']} runs fall on each held-out walk from frame 0 (walks no run falls on are left out):", "",
              "| walk | runs falling on it |", "|---|---:|"]
    lines += [f"| {name} | {n} |" for name, n in record["falls"].items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--page", action="append", default=[], help=f"tracker_recipe page name (default: every {PATTERN} in --results)")
    ap.add_argument("--results", type=Path, default=RESULTS, help="folder the pages are read from")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--name", default="tracker_runs")
    args = ap.parse_args(argv)
    paths = [args.results / f"{p}.json" for p in args.page] or sorted(args.results.glob(PATTERN))
    if not paths:
        raise SystemExit(f"no tracker_recipe pages ({PATTERN}) in {args.results}")
    try:
        rows = [read_page(p) for p in paths]
    except NotARecipePage as exc:
        raise SystemExit(f"--page: {exc}") from exc
    runs, superseded = distinct_runs(rows)
    pooled = [r for r in runs if r["schedule"] == SPREAD_SCHEDULE]
    if not pooled:
        raise SystemExit(f"none of the pages' runs trained on the {SPREAD_SCHEDULE!r} schedule, so there is no spread to give")
    record = {**header(), "pages": [p.stem for p in paths], "runs": runs, "superseded": superseded,
              "spread_schedule": SPREAD_SCHEDULE, "spread": spread(pooled), "falls": fall_tally(pooled)}
    publish(args.name, record, markdown(record), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
