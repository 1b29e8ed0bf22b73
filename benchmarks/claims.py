"""The paper's claim on global composition, put to the test with confidence intervals: does
COSMO's transition network (bi-directional and goal-conditioned) beat its ablations, Baseline1
(forward only), Baseline2 (forward + goal) and Baseline3 (bi-directional, no goal)?

    python benchmarks/claims.py [--models models] [--pairs 10] [--seeds 3] [--seed-runs runs/seeds]

1. Held-out transition error: every gap of P frames (P = 30, what the composer meets, and 40, the
   paper's) between two 5-frame contexts of the held-out takes (D_R, stride 10), filled by each
   network and compared with the recorded frames (mean joint error, mm).
2. Goal reach in composition: on generation_quality's (s_0, s_L) pair and `--pairs` more drawn
   from held-out walking takes (cleanup_ablation's pairs), x `--seeds` seeds, the same layout,
   references and styles composed with each transition network (the paper variant: no clean-up),
   and at the end of every transition the error of where it was going (its last frame moved on by
   its last velocity) against the next piece's first frame: the pelvis' ground position (mm) and
   heading (deg). Here, unlike in 1, the two sides come from different takes and the goal is
   placed by the composer: this is what goal conditioning is for.

Confidence intervals: 95 %, by bootstrap over takes (1: all gaps of a resampled take together, so
overlapping gaps do not count as independent) or over (pair, seed) sequences (2), with the
differences to COSMO paired. The weights of --models are training seed 0 of each network (the
shipped and cached ones); with --seed-runs, networks trained again with other seeds add a
section of held-out errors over training seeds, whose intervals resample the seeds as well as the
takes. Writes benchmarks/results/claims.{md,json}.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import shutil
import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from benchmarks.cleanup_ablation import BENCHMARK_PAIR, draw_pairs
from benchmarks.lib.common import REPO, RESULTS, header, provenance, write_results
from cosmo.data.dataset import MotionDataset, load_dataset
from cosmo.generate import GenerateConfig, generate
from cosmo.methods import LOCAL, METHODS, names
from cosmo.models.baselines.classical import ClassicalFill
from cosmo.models.batches import window_arrays
from cosmo.models.features import heading_angle, root_xy, wrap_angle
from cosmo.models.loaded import MODEL_FILE, TransitionNet
from cosmo.models.transition import CONTEXT

#: The transition network's model folder of each composition method (COSMO and Baseline1-3).
NETWORKS = {m: METHODS[m].model for m in names("composition")}
#: The compared methods, with the linear fill as the reference.
LABELS = {m: METHODS[m].label for m in (*NETWORKS, "linear")}
GAPS = (30, 40)
#: The optional row of COSMO's transition network trained with the paper's coefficient formula.
PAPER_COEFFICIENT = "cosmo-paper-coefficient"
PAPER_COEFFICIENT_LABEL = "COSMO, the paper's coefficient (c = p + 0.1 sigmoid)"
#: The optional row of COSMO's transition network trained with its goals jittered off their natural continuation.
GOAL_JITTER = "cosmo-goal-jitter"


def goal_jitter_label(run: Path) -> str:
    """The goal-jitter row's label, with the jitter its run recorded in config.json."""
    cfg = json.loads((run / "config.json").read_text())
    if not cfg.get("goal_jitter_deg") and not cfg.get("goal_jitter_m"):
        raise ValueError(f"{run}: config.json records no goal jitter (train with --goal-jitter-deg / --goal-jitter-m)")
    return f"COSMO trained with goal jitter ({cfg['goal_jitter_deg']:g} deg, {cfg['goal_jitter_m']:g} m)"


def bootstrap_ci(values: np.ndarray, groups: np.ndarray, n_boot: int, seed: int = 0) -> tuple[float, float]:
    """95 % interval of the mean of `values` by resampling whole groups with replacement."""
    rng = np.random.default_rng(seed)
    ids = np.unique(groups)
    members = [np.flatnonzero(groups == g) for g in ids]
    sums = np.array([values[m].sum() for m in members])
    counts = np.array([len(m) for m in members])
    draws = rng.integers(0, len(ids), size=(n_boot, len(ids)))
    means = sums[draws].sum(axis=1) / counts[draws].sum(axis=1)
    lo, hi = np.percentile(means, [2.5, 97.5])
    return float(lo), float(hi)


def summarize(per_item: dict[str, np.ndarray], groups: np.ndarray, n_boot: int) -> dict:
    """Mean and interval per method, and each rival's paired difference to COSMO (rival - COSMO)."""
    rows = {}
    for name, v in per_item.items():
        row = {"mean": float(v.mean()), "ci": bootstrap_ci(v, groups, n_boot)}
        if name != "cosmo":
            d = v - per_item["cosmo"]
            row["minus_cosmo"] = {"mean": float(d.mean()), "ci": bootstrap_ci(d, groups, n_boot)}
        rows[name] = row
    return rows


def seed_bootstrap(per_seed: dict[str, np.ndarray], groups: np.ndarray, n_boot: int, seed: int = 0) -> dict:
    """Over training seeds and takes: per method (errors of shape seeds x items) the mean over its
    seeds with a 95 % interval that resamples both the takes (shared by the methods, so the
    differences stay paired) and each method's seeds (independently: they are separate training
    runs); each rival's difference to COSMO the same way."""
    rng = np.random.default_rng(seed)
    ids = np.unique(groups)
    members = [np.flatnonzero(groups == g) for g in ids]
    counts = np.array([len(m) for m in members])
    take_draws = rng.integers(0, len(ids), size=(n_boot, len(ids)))
    denominators = counts[take_draws].sum(axis=1)
    boot = {}
    for name, errors in per_seed.items():
        sums = np.stack([[row[m].sum() for m in members] for row in errors])  # seeds x takes
        per_seed_means = sums[:, take_draws].sum(axis=-1) / denominators  # seeds x n_boot
        seed_draws = rng.integers(0, len(errors), size=(n_boot, len(errors)))
        boot[name] = per_seed_means[seed_draws, np.arange(n_boot)[:, None]].mean(axis=1)
    rows = {}
    for name, errors in per_seed.items():
        row = {"seeds": int(len(errors)), "mean": float(errors.mean()), "per_seed": [float(e.mean()) for e in errors],
               "ci": tuple(float(x) for x in np.percentile(boot[name], [2.5, 97.5]))}
        if name != "cosmo":
            d = boot[name] - boot["cosmo"]
            row["minus_cosmo"] = {"mean": float(errors.mean() - per_seed["cosmo"].mean()),
                                  "ci": tuple(float(x) for x in np.percentile(d, [2.5, 97.5]))}
        rows[name] = row
    return rows


def require_finished(run: Path) -> None:
    """A ValueError unless the training run folder logged all the epochs its config.json asks for
    (runs trained before cosmo.train wrote model.pt only at the end have one after every epoch)."""
    try:
        epochs = int(json.loads((run / "config.json").read_text())["epochs"])
        with (run / "loss.csv").open(newline="") as fh:
            done = sum(1 for _ in csv.DictReader(fh))
    except (OSError, KeyError, ValueError) as exc:
        raise ValueError(f"{run}: not a finished training run (config.json with epochs and loss.csv needed): {exc}") from exc
    if done < epochs:
        raise ValueError(f"{run}: training not finished ({done} of {epochs} epochs logged); wait for it or move it out of --seed-runs")


def seed_networks(models: Path, seed_runs: Path | None) -> dict[str, list[Path]]:
    """Per composition method, its transition networks' model files: seed 0 from --models, then
    every `<folder>_s<k>/model.pt` of --seed-runs (python -m cosmo.train global --seed k ...)."""
    out = {}
    for m, folder in NETWORKS.items():
        files = [models / folder / MODEL_FILE]
        if seed_runs is not None:
            seeded = {}
            for f in seed_runs.glob(f"{folder}_s*/{MODEL_FILE}"):
                match = re.fullmatch(rf"{folder}_s(\d+)", f.parent.name)
                if match:
                    require_finished(f.parent)
                    seeded[int(match.group(1))] = f
            files += [seeded[k] for k in sorted(seeded)]
        out[m] = files
    return out


def held_out_errors(ds: MotionDataset, fillers: dict, gap: int, stride: int = 10) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Per gap and method: mean joint error (mm) against the recorded frames; and each gap's take."""
    win, _, index = window_arrays(ds, "ref", 2 * CONTEXT + gap, stride=stride)
    truth = win[:, CONTEXT : CONTEXT + gap]
    out = {}
    for name, filler in fillers.items():
        pred = filler.fill_many(win[:, :CONTEXT], win[:, CONTEXT + gap :], gap)
        out[name] = np.linalg.norm(pred - truth, axis=-1).mean(axis=(1, 2)) * 1000
    return out, index[:, 0]


def seam_errors(positions: np.ndarray, seams: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """At the end of every transition (s_0 | T_1 | R_1 | ... | T_N+1 | s_L): root (mm) and heading
    (deg) error of the transition's last frame moved on by its last velocity against the next
    piece's first frame."""
    ends = sorted(set(seams))[1::2]  # the first frame after each transition
    pos_mm, head_deg = [], []
    for k in ends:
        going = 2.0 * positions[k - 1] - positions[k - 2]
        pos_mm.append(np.linalg.norm(root_xy(going) - root_xy(positions[k])) * 1000)
        head_deg.append(abs(np.degrees(wrap_angle(heading_angle(going) - heading_angle(positions[k])))))
    return np.array(pos_mm), np.array(head_deg)


def composition_errors(data: Path, rows: dict[str, tuple[str, Path]], pairs: list[tuple[str, str]], seeds: int) -> tuple[dict, dict, np.ndarray]:
    """Per transition and row (name -> (cosmo.generate method, --models folder)): the seam's root
    and heading errors; each transition's sequence."""
    root: dict[str, list] = {m: [] for m in rows}
    head: dict[str, list] = {m: [] for m in rows}
    seq = []
    for p, (start, end) in enumerate(tqdm(pairs, desc="pairs")):
        for seed in range(seeds):
            layouts = []
            for name, (method, models) in rows.items():
                clip = generate(GenerateConfig(start=start, end=end, data=data, models=models, method=method, seed=seed, variant="paper"))
                layouts.append([r["clip"] for r in clip.meta["references"]])
                r, h = seam_errors(clip.positions.astype(np.float64), clip.meta["seams"])
                root[name].append(r)
                head[name].append(h)
            assert all(lay == layouts[0] for lay in layouts), "the methods composed different references"
            seq += [p * seeds + seed] * len(r)
    cat = {m: np.concatenate(v) for m, v in root.items()}
    return cat, {m: np.concatenate(v) for m, v in head.items()}, np.array(seq)


def seed_key(method: str, k: int) -> str:
    """The row name of a method's training seed k >= 1 (seed 0 is the method's own name)."""
    return f"{method}@{k}"


def stack_seeds(errors: dict[str, np.ndarray], networks: dict[str, list[Path]]) -> dict[str, np.ndarray]:
    """Per method, its rows' errors stacked seeds x items: seed 0 under the method's name, the
    others under seed_key."""
    return {m: np.stack([errors[m]] + [errors[seed_key(m, k)] for k in range(1, len(files))]) for m, files in networks.items()}


def training_seed_rows(ds: MotionDataset, networks: dict[str, list[Path]], seed0: dict[int, dict[str, np.ndarray]],
                       takes: dict[int, np.ndarray], n_boot: int) -> dict:
    """Held-out gap errors of every training seed of every network (`seed0`: per gap, the seed-0
    networks' errors, already computed), summarised over seeds and takes."""
    others = {seed_key(m, k): TransitionNet.load(f, kinds=(NETWORKS[m],)) for m, files in networks.items() for k, f in enumerate(files[1:], start=1)}
    out = {}
    for gap in GAPS:
        errors, gap_takes = held_out_errors(ds, others, gap)
        assert np.array_equal(gap_takes, takes[gap])
        per_seed = stack_seeds({**seed0[gap], **errors}, networks)
        out[str(gap)] = {"gaps": int(len(gap_takes)), "takes": int(len(np.unique(gap_takes))), "rows": seed_bootstrap(per_seed, gap_takes, n_boot)}
    return {"held_out": out, "files": {m: [str(f) for f in files] for m, files in networks.items()}}


def models_folder(folder: Path, local_file: Path, network_folder: str, network_file: Path) -> Path:
    """A --models folder for cosmo.generate: the shared local network and one transition network."""
    for name, source in ((LOCAL, local_file), (network_folder, network_file)):
        (folder / name).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, folder / name / MODEL_FILE)
    return folder


def run(data: Path, models: Path, n_pairs: int, seeds: int, n_boot: int, paper_coefficient: Path | None = None,
        seed_runs: Path | None = None, goal_jitter: Path | None = None) -> dict:
    ds = load_dataset(data)
    fillers = {m: TransitionNet.load(models / folder / MODEL_FILE, kinds=(folder,)) for m, folder in NETWORKS.items()}
    rows = {m: (m, models) for m in LABELS}
    labels = dict(LABELS)
    variants = {}  # COSMO's network trained otherwise, beside the shipped one
    if paper_coefficient is not None:
        variants[PAPER_COEFFICIENT] = (paper_coefficient, PAPER_COEFFICIENT_LABEL)
    if goal_jitter is not None:
        variants[GOAL_JITTER] = (goal_jitter, goal_jitter_label(goal_jitter))
    for key, (folder, label) in variants.items():
        require_finished(folder)
        fillers[key] = TransitionNet.load(folder / MODEL_FILE)
        rows[key] = ("cosmo", models_folder(folder / "models", models / LOCAL / MODEL_FILE, "global", folder / MODEL_FILE))
        labels[key] = label
    fillers["linear"] = ClassicalFill("linear")
    held_out, seed0, takes = {}, {}, {}
    for gap in GAPS:
        seed0[gap], takes[gap] = held_out_errors(ds, fillers, gap)
        held_out[str(gap)] = {"gaps": int(len(takes[gap])), "takes": int(len(np.unique(takes[gap]))),
                              "rows": summarize(seed0[gap], takes[gap], n_boot)}
    networks = seed_networks(models, seed_runs)
    training_seeds = training_seed_rows(ds, networks, seed0, takes, n_boot) if max(len(f) for f in networks.values()) > 1 else None
    seed_rows = {}  # the other training seeds' networks, composed like seed 0's
    if training_seeds is not None:
        assert seed_runs is not None
        for m, files in networks.items():
            for k, f in enumerate(files[1:], start=1):
                folder = models_folder(seed_runs / "models" / f"{m}_{k}", models / LOCAL / MODEL_FILE, NETWORKS[m], f)
                seed_rows[seed_key(m, k)] = (m, folder)
    pairs = [BENCHMARK_PAIR, *draw_pairs(ds, n_pairs)]
    root, head, seq = composition_errors(data, {**rows, **seed_rows}, pairs, seeds)
    if training_seeds is not None:
        training_seeds["composition"] = {key: seed_bootstrap(stack_seeds(errors, networks), seq, n_boot)
                                         for key, errors in (("heading_deg", head), ("root_mm", root))}
    root = {m: v for m, v in root.items() if m in rows}
    head = {m: v for m, v in head.items() if m in rows}
    return {"models": str(models), "paper_coefficient": None if paper_coefficient is None else str(paper_coefficient),
            "goal_jitter": None if goal_jitter is None else str(goal_jitter),
            "seed_runs": None if seed_runs is None else str(seed_runs), "training_seeds": training_seeds,
            "labels": labels, "pairs": pairs, "seeds": seeds, "bootstrap": n_boot, "held_out": held_out,
            "composition": {"transitions": int(len(seq)), "sequences": int(len(np.unique(seq))),
                            "root_mm": summarize(root, seq, n_boot), "heading_deg": summarize(head, seq, n_boot)}}


def _cell(row: dict, digits: int = 1) -> str:
    lo, hi = row["ci"]
    return f"{row['mean']:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def _diff(row: dict, digits: int = 1) -> str:
    if "minus_cosmo" not in row:
        return "—"
    d = row["minus_cosmo"]
    lo, hi = d["ci"]
    verdict = "COSMO better" if lo > 0 else ("COSMO worse" if hi < 0 else "no difference shown")
    return f"{d['mean']:+.{digits}f} [{lo:+.{digits}f}, {hi:+.{digits}f}]: {verdict}"


def _beaten(r: dict, rows: dict, count_seeds: bool = False) -> str:
    """The ablations COSMO beats beyond the 95 % interval in `rows`, in words."""
    names = []
    for m in ("baseline1", "baseline2", "baseline3"):
        if rows[m]["minus_cosmo"]["ci"][0] > 0:
            n = rows[m].get("seeds", 1)
            names.append(f"{r['labels'][m]} ({n} seed{'s' * (n > 1)})" if count_seeds else r["labels"][m])
    return ", ".join(names) if names else "none of its ablations"


def verdicts(r: dict) -> list[str]:
    """The claims in plain words, read off the intervals."""
    out = []
    for gap, g in r["held_out"].items():
        out.append(f"- Held-out gaps of {gap} frames: COSMO's error is below {_beaten(r, g['rows'])} beyond the 95 % interval.")
    comp = r["composition"]
    for key, unit in (("heading_deg", "heading"), ("root_mm", "root position")):
        out.append(f"- Reaching the next piece in composition ({unit}): COSMO is closer than {_beaten(r, comp[key])} beyond the 95 % interval.")
    if r.get("training_seeds"):
        for gap, g in r["training_seeds"]["held_out"].items():
            out.append(f"- Over training seeds ({g['rows']['cosmo']['seeds']} of COSMO), held-out gaps of {gap} frames: COSMO's error is "
                       f"below {_beaten(r, g['rows'], True)} beyond the 95 % interval.")
        comp = r["training_seeds"]["composition"]
        for key, unit in (("heading_deg", "heading"), ("root_mm", "root position")):
            out.append(f"- Over training seeds, reaching the next piece in composition ({unit}): COSMO is closer than "
                       f"{_beaten(r, comp[key], True)} beyond the 95 % interval.")
    if PAPER_COEFFICIENT in r["labels"]:
        out += held_out_verdicts(r, PAPER_COEFFICIENT, "The paper's coefficient formula at the same budget", "", "convex one")
    if GOAL_JITTER in r["labels"]:
        comp = r["composition"]
        for key, unit, digits in (("heading_deg", "deg", 1), ("root_mm", "mm", 0)):
            lo, hi = comp[key][GOAL_JITTER]["minus_cosmo"]["ci"]
            word = "further from it than" if lo > 0 else ("closer to it than" if hi < 0 else "neither closer nor further shown than")
            what = "heading" if key == "heading_deg" else "root position"
            out.append(f"- Training with goal jitter, reaching the next piece in composition ({what}): {word} the shipped COSMO "
                       f"(difference [{lo:+.{digits}f}, {hi:+.{digits}f}] {unit}).")
        out += held_out_verdicts(r, GOAL_JITTER, "Training with goal jitter", " (goals in their natural place)", "COSMO")
    return out


def held_out_verdicts(r: dict, key: str, what: str, where: str, shipped: str) -> list[str]:
    """A COSMO variant's held-out error against the shipped network's, in words, per gap length."""
    out = []
    for gap, g in r["held_out"].items():
        lo, hi = g["rows"][key]["minus_cosmo"]["ci"]
        word = "worse than" if lo > 0 else ("better than" if hi < 0 else "not shown different from")
        out.append(f"- {what}, held-out gaps of {gap} frames{where}: {word} the shipped {shipped} (difference [{lo:+.1f}, {hi:+.1f}] mm).")
    return out


def markdown(r: dict) -> str:
    lines = [
        "# The paper's global-composition claim, with confidence intervals",
        "",
        f"{provenance(r)}, "
        f"wall time {r['wall_seconds'] / 60:.1f} min. Weights: `{r['models']}` (training seed 0; other seeds in their own section). "
        f"95 % intervals by bootstrap ({r['bootstrap']} resamples) over takes (held-out gaps) or sequences (composition); "
        "differences are paired, rival minus COSMO (positive: COSMO better).",
        "",
    ]
    for gap, g in r["held_out"].items():
        lines += [f"## Held-out transition error, P = {gap} ({g['gaps']} gaps from {g['takes']} D_R takes)", "",
                  "| method | mean joint error (mm) [95 % CI] | minus COSMO (mm) [95 % CI] |", "|---|---|---|"]
        for m, row in g["rows"].items():
            lines.append(f"| {r['labels'][m]} | {_cell(row)} | {_diff(row)} |")
        lines.append("")
    if r.get("training_seeds"):
        for gap, g in r["training_seeds"]["held_out"].items():
            lines += [f"## Over training seeds: held-out transition error, P = {gap} ({g['gaps']} gaps from {g['takes']} D_R takes)", "",
                      "Each network trained again with other seeds (same data, epochs and batch; `--seed-runs "
                      f"{r['seed_runs']}`); the mean over its seeds, with a 95 % interval that resamples the takes and "
                      "each method's seeds.", "",
                      "| method | seeds | mean over seeds (mm) [95 % CI] | per seed (mm) | minus COSMO (mm) [95 % CI] |",
                      "|---|---:|---|---|---|"]
            for m, row in g["rows"].items():
                per = ", ".join(f"{x:.1f}" for x in row["per_seed"])
                lines.append(f"| {r['labels'][m]} | {row['seeds']} | {_cell(row)} | {per} | {_diff(row)} |")
            lines.append("")
        comp = r["training_seeds"]["composition"]
        lines += ["## Over training seeds: goal reach in composition (the sequences below, each network's seeds)", "",
                  "| method | seeds | seam heading error (deg) [95 % CI] | per seed | minus COSMO | seam root error (mm) [95 % CI] | minus COSMO |",
                  "|---|---:|---|---|---|---|---|"]
        for m, h in comp["heading_deg"].items():
            p = comp["root_mm"][m]
            per = ", ".join(f"{x:.1f}" for x in h["per_seed"])
            lines.append(f"| {r['labels'][m]} | {h['seeds']} | {_cell(h)} | {per} | {_diff(h)} | {_cell(p, 0)} | {_diff(p, 0)} |")
        lines.append("")
    c = r["composition"]
    lines += [
        f"## Goal reach in composition ({c['transitions']} transitions in {c['sequences']} sequences: {len(r['pairs'])} pairs x "
        f"{r['seeds']} seeds, paper variant)",
        "",
        "| method | seam heading error (deg) [95 % CI] | minus COSMO | seam root error (mm) [95 % CI] | minus COSMO |",
        "|---|---|---|---|---|",
    ]
    for m in c["heading_deg"]:
        h, p = c["heading_deg"][m], c["root_mm"][m]
        lines.append(f"| {r['labels'][m]} | {_cell(h)} | {_diff(h)} | {_cell(p, 0)} | {_diff(p, 0)} |")
    lines += ["", "## What holds", "", *verdicts(r)]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--models", type=Path, default=REPO / "models",
                    help="a --models folder with global, baseline1-3 and local (models/ ships them: python -m cosmo.train_rivals)")
    ap.add_argument("--pairs", type=int, default=10)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--bootstrap", type=int, default=2000)
    ap.add_argument("--paper-coefficient", type=Path, help="a run folder of COSMO's global network trained with "
                    "`--coefficient paper` (python -m cosmo.train global ... --coefficient paper): adds its row")
    ap.add_argument("--goal-jitter", type=Path, help="a run folder of COSMO's global network trained with "
                    "--goal-jitter-deg / --goal-jitter-m: adds its row")
    ap.add_argument("--seed-runs", type=Path, help="a folder of transition networks trained with other seeds, "
                    "<global|baseline1|baseline2|baseline3>_s<k>/model.pt (python -m cosmo.train global --seed k --out ...): "
                    "adds the held-out errors over training seeds")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    missing = [str(args.models / f / MODEL_FILE) for f in (LOCAL, *NETWORKS.values()) if not (args.models / f / MODEL_FILE).is_file()]
    if missing:
        raise SystemExit(f"--models {args.models} lacks {missing}; train them with `python -m cosmo.train_rivals`")
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    record = {**header(), **run(args.data, args.models, args.pairs, args.seeds, args.bootstrap, args.paper_coefficient,
                                   args.seed_runs, args.goal_jitter)}
    record["wall_seconds"] = time.perf_counter() - t0
    write_results("claims", record, markdown(record), args.out)
    print(markdown(record))


if __name__ == "__main__":
    main()
