"""The physical-plausibility table, its plots (a bar chart per metric, learning curves per method)
and the markdown page."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from benchmarks.lib.common import provenance
from benchmarks.lib.intervals import BOOTSTRAP_SEED, bootstrap_ci
from benchmarks.plausibility.stages import TRACKING

RANDOM_STARTS = ("normalized_return", "normalized_length")
KINEMATIC = ("knee_bend_error_deg", "segment_direction_error_deg", "limit_demand_fraction", "limit_demand_max_deg",
             "skate_mm_per_frame", "skating_ratio", "penetration_mm", "float_mm", "root_force_ratio")
LABELS = {
    "knee_bend_error_deg": "knee bend error vs source (deg)", "segment_direction_error_deg": "segment direction error vs source (deg)",
    "limit_demand_fraction": "frames asking beyond joint range", "limit_demand_max_deg": "largest ask beyond range (deg)",
    "skate_mm_per_frame": "foot skate (mm/frame)", "skating_ratio": "skating ratio", "penetration_mm": "penetration (mm)",
    "float_mm": "float (mm)", "root_force_ratio": "root force (m·g)",
    "normalized_return": "norm. return", "normalized_length": "norm. length", "success_rate": "success", "g_mpjpe_mm": "G-MPJPE (mm)",
    "joint_limit_fraction": "sim. frames at a joint limit",
    "rsi_normalized_return": "norm. return (random starts)", "rsi_normalized_length": "norm. length (random starts)",
}
COLUMNS = KINEMATIC + TRACKING + tuple("rsi_" + k for k in RANDOM_STARTS)
#: Direction of "better" per metric (for the plain-words ranking).
HIGHER_IS_BETTER = {"normalized_return", "normalized_length", "success_rate", "rsi_normalized_return", "rsi_normalized_length"}


def table(results: list[dict]) -> dict[str, dict]:
    """Per method: (mean, std) over its clips of every metric, and the clip count."""
    rows: dict[str, dict] = {}
    for method in dict.fromkeys(r["method"] for r in results):
        rs = [r for r in results if r["method"] == method]
        row: dict = {}
        for group, keys, prefix in (("kinematic", KINEMATIC, ""), ("tracking", TRACKING, ""),
                                    ("tracking_random_starts", RANDOM_STARTS, "rsi_")):
            for k in keys:
                v = np.array([r[group][k] for r in rs], dtype=float)
                row[prefix + k] = (float(np.nanmean(v)), float(np.nanstd(v)))
        row["clips"] = len(rs)
        rows[method] = row
    return rows


#: The headline columns: intervals and COSMO's paired differences are shown for these.
HEADLINE = ("skate_mm_per_frame", "root_force_ratio", "normalized_return", "success_rate", "rsi_normalized_length")

def _value(r: dict, key: str) -> float:
    group, name = ("tracking_random_starts", key[4:]) if key.startswith("rsi_") else (
        ("kinematic", key) if key in KINEMATIC else ("tracking", key))
    return float(r[group][name])


def unit_means(results: list[dict], method: str, key: str) -> dict:
    """{unit: mean of `key`} over the method's clips of each unit: its pair (the seeds averaged), or, for
    a row without pairs (real mocap), each clip on its own."""
    units: dict = {}
    for r in results:
        if r["method"] == method:
            units.setdefault(("pair", r["pair"]) if r.get("pair") is not None else ("clip", r["seed"]), []).append(_value(r, key))
    return {u: float(np.nanmean(v)) for u, v in units.items()}


def intervals(results: list[dict]) -> dict[str, dict[str, list[float]]]:
    """Per method and column: the 95 % interval of its mean, bootstrapped over the evaluation pairs (each
    pair's seeds averaged first; real mocap: over its clips)."""
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    return {m: {k: bootstrap_ci(np.array(list(unit_means(results, m, k).values())), rng) for k in COLUMNS}
            for m in dict.fromkeys(r["method"] for r in results)}


def paired(results: list[dict], reference: str = "cosmo") -> dict[str, dict[str, dict]]:
    """Per generated method other than `reference`, per HEADLINE column: the mean over the pairs both have
    of (reference's pair mean - the method's pair mean), its 95 % interval bootstrapped over those pairs,
    and the pairs counted. Real mocap has no pairs and is left out."""
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    out: dict[str, dict[str, dict]] = {}
    methods = [m for m in dict.fromkeys(r["method"] for r in results) if m != reference and m != "mocap"]
    if not any(r["method"] == reference for r in results):
        return out
    for m in methods:
        out[m] = {}
        for k in HEADLINE:
            ref, other = unit_means(results, reference, k), unit_means(results, m, k)
            shared = [u for u in ref if u in other and u[0] == "pair"]
            d = np.array([ref[u] - other[u] for u in shared])
            out[m][k] = {"difference": float(np.nanmean(d)) if len(d) else float("nan"), "ci95": bootstrap_ci(d, rng), "pairs": len(shared)}
    return out


def mean_curves(results: list[dict]) -> dict[str, dict[str, list[float]]]:
    """Per method: the learning curve averaged over its clips (points every clip has)."""
    curves = {}
    for method in dict.fromkeys(r["method"] for r in results):
        cs = [r["curve"] for r in results if r["method"] == method and r["curve"]]
        if not cs:
            continue
        n = min(len(c) for c in cs)
        curves[method] = {
            "samples": [cs[0][i]["samples"] for i in range(n)],
            "normalized_return": [float(np.mean([c[i]["eval_normalized_return"] for c in cs])) for i in range(n)],
            "normalized_length": [float(np.mean([c[i]["eval_normalized_length"] for c in cs])) for i in range(n)],
        }
    return curves


def plot_bars(rows: dict[str, dict], path: Path) -> Path:
    metrics = COLUMNS
    methods = list(rows)
    colours = ["black" if m == "mocap" else ("tab:red" if m == "cosmo" else "tab:blue") for m in methods]
    fig = Figure(figsize=(19, 13), constrained_layout=True)
    axes = fig.subplots(4, 5)
    for ax, key in zip(axes.flat, metrics):
        mean = [rows[m][key][0] for m in methods]
        std = [rows[m][key][1] for m in methods]
        ax.bar(range(len(methods)), mean, yerr=std, color=colours, capsize=3)
        ax.set_xticks(range(len(methods)), methods, rotation=60, ha="right", fontsize=8)
        ax.set_title(LABELS[key] + (" ↑" if key in HIGHER_IS_BETTER else " ↓"), fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    for ax in list(axes.flat)[len(metrics):]:
        ax.axis("off")
    fig.suptitle("Physical plausibility per method (mean ± std over clips; black: real mocap, red: COSMO)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    return path


def plot_curves(curves: dict[str, dict], path: Path) -> Path:
    fig = Figure(figsize=(12, 4.2), constrained_layout=True)
    axes = fig.subplots(1, 2)
    for method, c in curves.items():
        style = {"color": "black", "lw": 2.5} if method == "mocap" else ({"color": "tab:red", "lw": 2.5} if method == "cosmo" else {"lw": 1.2})
        for ax, key in zip(axes, ("normalized_return", "normalized_length")):
            ax.plot(c["samples"], c[key], label=method, **style)
    for ax, key in zip(axes, ("normalized_return", "normalized_length")):
        ax.set_xlabel("PPO samples")
        ax.set_ylabel(LABELS[key] + " (from frame 0)")
        ax.grid(alpha=0.3)
        ax.set_ylim(bottom=0)
    axes[1].legend(fontsize=8, ncol=2)
    fig.suptitle("Tracking learning curves per method (mean over clips)")
    fig.savefig(path, dpi=90)
    return path


def standing(rows: dict[str, dict]) -> list[str]:
    """Plain-words lines: where COSMO ranks among the generators on the headline metrics."""
    generators = [m for m in rows if m != "mocap"]
    lines = []
    for key in ("root_force_ratio", "skate_mm_per_frame", "normalized_return", "rsi_normalized_return", "g_mpjpe_mm"):
        better = key in HIGHER_IS_BETTER
        order = sorted(generators, key=lambda m: rows[m][key][0], reverse=better)
        if "cosmo" not in order:
            continue
        rank = order.index("cosmo") + 1
        mocap = f"; real mocap {rows['mocap'][key][0]:.3g}" if "mocap" in rows else ""
        lines.append(f"- {LABELS[key]}: COSMO {rows['cosmo'][key][0]:.3g}, rank {rank} of {len(order)} generators "
                     f"(best: {order[0]} {rows[order[0]][key][0]:.3g}{mocap}).")
    return lines


def policy_words(record: dict) -> str:
    """Which policy tracked the clips, in words."""
    settings = record["settings"]
    if settings.get("tracker") is None:
        return f"each clip's own PPO policy trained from scratch ({record['timesteps']} samples)"
    if settings.get("finetune"):
        return f"the general tracker ({settings['tracker']}) fine-tuned on each clip for {settings['finetune']} samples"
    return f"the general tracker ({settings['tracker']}), zero-shot (the same policy for every clip)"


def _headline_table(count: str, rows: list[tuple[str, int, list[tuple[float, float, float]]]], sign: str) -> list[str]:
    """A table of the HEADLINE columns: per row its name, a count and (value, low, high) per column."""
    lines = [f"| method | {count} | " + " | ".join(LABELS[k] for k in HEADLINE) + " |", "|---|---|" + "---|" * len(HEADLINE)]
    for name, n, cells in rows:
        lines.append(f"| {name} | {n} | " + " | ".join(f"{v:{sign}.2f} [{lo:{sign}.2f}, {hi:{sign}.2f}]" for v, lo, hi in cells) + " |")
    return lines


def markdown(record: dict) -> str:
    rows = record["table"]
    sfx = record["suffix"]
    lines = [
        "# Physical plausibility: can a simulated humanoid perform it?" + (" (quick run)" if record["quick"] else ""),
        "",
        f"{provenance(record)}, backend {record['backend']} ({record['workers']} workers), wall time "
        f"{record['wall_seconds'] / 60:.1f} min; tracking policy: {policy_words(record)}; mean ± std over clips.",
        "",
        f"Benchmark protocol {record['protocol']}: {len(record['pairs'])} committed evaluation pairs ({record['pair_file']}, held-out "
        f"s_0 -> s_L, none used while tuning) x {record['seeds']} seeds per method; real mocap: "
        f"{rows['mocap']['clips'] if 'mocap' in rows else 0} held-out (D_R) walks. `<method>-improved`: the rival with the whole improved "
        "variant (gait-phase retrieval, residual style transfer where it applies, the clean-up), as COSMO ships.",
        "",
        "## Headline, with 95 % intervals (bootstrapped over the pairs; real mocap over its clips)",
        "",
        *_headline_table("clips", [(m, r["clips"], [(r[k][0], *record["intervals"][m][k]) for k in HEADLINE]) for m, r in rows.items()], ""),
        "",
        "## COSMO against each method, paired by pair (COSMO minus the method; 95 % interval)",
        "",
        *_headline_table("pairs", [(m, next(iter(d.values()))["pairs"], [(d[k]["difference"], *d[k]["ci95"]) for k in HEADLINE])
                                   for m, d in record["paired"].items()], "+"),
        "",
        "## Every metric (mean ± std over clips)",
        "",
        "| method | clips | " + " | ".join(LABELS[k] for k in COLUMNS) + " |",
        "|---|---|" + "---|" * len(COLUMNS),
    ]
    for m, r in rows.items():
        cells = [f"{r[k][0]:.2f} ± {r[k][1]:.2f}" for k in COLUMNS]
        lines.append(f"| {m} | {r['clips']} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Kinematic columns on the humanoid after retargeting (sim.metrics): knee bend and segment direction errors against",
        "the source clip (fidelity of the retargeting); joint range: the share of frames on which the source motion asks a",
        "joint more than 2 deg beyond the humanoid's range, fitted without bounds, and the largest such excess; skate on the",
        "foot geoms' stance pairs (lowest point < 2 cm, < 1 m/s); root force: the mean non-physical",
        f"force on the root that inverse dynamics needs, as a fraction of body weight; tracking: {policy_words(record)},",
        f"{record['eval_episodes']} deterministic episodes from frame 0 (imitation.evaluate);",
        f"random starts: {record['settings']['random_start_episodes']} deterministic episodes from random frames (the training",
        "distribution; normalized over the rest of the clip from the start frame).",
        "",
        "Where COSMO stands:",
        *standing(rows),
        "",
        f"![metrics per method](physical_plausibility{sfx}_bars.png)",
        "",
        f"![learning curves](physical_plausibility{sfx}_curves.png)",
    ]
    for gif in record.get("gifs", []):
        lines += ["", f"{gif['method']} (seed {gif['seed']}): policy (left) beside the reference (right)", "",
                  f"![{gif['method']}]({gif['file']})"]
    return "\n".join(lines)


#: The README's headline table: its rows (method key, label) and columns (table key, heading, digits).
README_ROWS = (("mocap", "real mocap (D_R walks)"), ("cosmo", "**COSMO (improved, default)**"), ("cosmo-paper", "COSMO (paper variant)"),
               ("baseline3-improved", "Baseline3, improved variant"), ("baseline3", "Baseline3 (bi-directional, no goal)"),
               ("linear-improved", "linear seams, improved variant"), ("linear", "linear seams"),
               ("copy-paste-improved", "copy-paste, improved variant"), ("copy-paste", "copy-paste (hard cuts)"),
               ("vae", "VAE (free-running)"), ("gan", "GAN (free-running)"))
README_COLUMNS = (("limit_demand_fraction", "frames beyond joint range", 2),
                  ("skate_mm_per_frame", "foot skate (mm/frame)", 2), ("root_force_ratio", "root force (m·g)", 2),
                  ("normalized_return", "norm. return from frame 0", 2), ("success_rate", "whole clip tracked", 2),
                  ("rsi_normalized_length", "norm. length, random starts", 2))


#: The README's columns that show their 95 % interval.
README_INTERVALS = ("root_force_ratio", "rsi_normalized_length")


def readme_table(record: dict) -> str:
    """The README's headline table from a physical_plausibility.json record: means, and for the columns
    of README_INTERVALS the 95 % interval bootstrapped over the pairs."""
    rows, ci = record["table"], record["intervals"]

    def cell(key: str, column: str, digits: int) -> str:
        mean = f"{rows[key][column][0]:.{digits}f}"
        if column not in README_INTERVALS:
            return mean
        lo, hi = ci[key][column]
        return f"{mean} [{lo:.{digits}f}, {hi:.{digits}f}]"

    lines = ["| method | " + " | ".join(h for _, h, _ in README_COLUMNS) + " |", "|---|" + "---:|" * len(README_COLUMNS)]
    for key, label in README_ROWS:
        if key in rows:
            lines.append(f"| {label} | " + " | ".join(cell(key, c, d) for c, _, d in README_COLUMNS) + " |")
    return "\n".join(lines)
