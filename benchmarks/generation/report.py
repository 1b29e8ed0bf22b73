"""The generation-quality results as markdown: one function per table, `markdown` for the page."""

from __future__ import annotations

import numpy as np

from benchmarks.lib.common import fmt, provenance, table_head


def transition_table(tr: dict) -> list[str]:
    """Study 2's table, the lowest mean joint error marked."""
    lines = table_head("method", "mean joint error (mm)", "L2P", "NPSS")
    best = min(tr["rows"], key=lambda k: tr["rows"][k]["mean_joint_error_mm"])
    for name, row in tr["rows"].items():
        mark = " **(best)**" if name == best else ""
        lines.append(f"| {name}{mark} | {row['mean_joint_error_mm']:.1f} | {row['l2p']:.3f} | {row['npss']:.4f} |")
    return lines


def _cm(v: float | None) -> str:
    """A diversity cell: a dash where too few samples passed the gate to measure it."""
    return fmt(float("nan") if v is None else v, 1)


def diversity_table(d: dict) -> list[str]:
    """Study 1's table: per fraction of the bank and method the share of samples passing the
    plausibility gate and the diversity of those that pass (std and APD, cm)."""
    methods = d["methods"]
    lines = ["", "Fraction of the bank D_R (shipped networks):", ""]
    lines += table_head("fraction", *(f"{m.upper()} {col}" for m in methods for col in ("plausible", "std (cm)", "APD (cm)")))
    for pct, row in d["bank"].items():
        cells = [c for m in methods for c in (f"{row[m]['plausible_fraction'] * 100:.0f}%", _cm(row[m]["diversity_std_plausible_cm"]),
                                                _cm(row[m]["apd_root_relative_plausible_cm"]))]
        lines.append(f"| {pct} | " + " | ".join(cells) + " |")
    m, g = d["mocap"], d["gate"]
    lines += ["", f"Real motion: the {m['clips']} D_R walking takes have diversity std {m['diversity_std_cm']:.1f} cm "
              f"({m['plausible_fraction'] * 100:.0f}% pass the gate); the training data D_T {m['training_data_std_cm']:.1f} cm. "
              f"Gate per sample: bone-length std <= {g['bone_std_max_mm']:g} mm, foot skate <= {g['skate_max_mm_per_frame']:.1f} mm/frame, "
              f"penetration <= {g['penetration_max_mm']:g} mm. {len(d['pairs'])} (s_0, s_L) pairs x {d['samples_per_pair']} seeds per cell."]
    return lines


def unseen_style_table(u: dict) -> list[str]:
    """Study 6's table: per left-out style, the share of sequences the judge calls that style and its
    mean probability, under each condition."""
    lines = table_head("style X", *(f"{c}: judged X / p(X)" for c in u["conditions"]))
    for style, row in u["rows"].items():
        lines.append(f"| {style} | " + " | ".join(f"{row[c]['judged_x'] * 100:.0f}% / {row[c]['p_x']:.2f}" for c in u["conditions"]) + " |")
    acc = u["judge_accuracy_d_r"]
    lines += ["", f"The judge calls {acc['overall'] * 100:.0f}% of the held-out D_R walking takes by their own style "
              f"({', '.join(f'{k} {v * 100:.0f}%' for k, v in acc['per_style'].items())})."]
    return lines


def _with_ci(value: float, ci95: list[float], nd: int) -> str:
    """A figure and its 95 % interval, `[lo, hi]`, where it has one."""
    lo, hi = ci95
    return fmt(value, nd) + (f" [{lo:.{nd}f}, {hi:.{nd}f}]" if np.isfinite(lo) else "")


def kinematics_table(study: dict) -> list[str]:
    """Study 5's tables: one row per method and the mocap reference (headline measures with their 95 %
    intervals over the pairs), then COSMO's paired differences to every other row."""
    rows = study["rows"]
    lines = table_head("method", "foot skate (mm/frame)", "skating ratio", "penetration (mm)", "float (mm)", "goal root error (mm)",
                       "goal heading error (deg)", "seam jerk (mm/frame³)")
    for name, row in rows.items():
        goal = (["by construction"] * 2 if row.get("goal_by_construction") == 1.0 else
                [_with_ci(row["goal_root_mm"], row["ci95"]["goal_root_mm"], 0), fmt(row['goal_heading_deg'], 1)])
        lines.append(
            f"| {name} | {_with_ci(row['skate_mm_per_frame'], row['ci95']['skate_mm_per_frame'], 2)} | {fmt(row['skating_ratio'], 3)} | {fmt(row['penetration_mm'], 1)} | "
            f"{fmt(row['float_mm'], 1)} | {goal[0]} | {goal[1]} | {_with_ci(row['seam_jerk_mm'], row['ci95']['seam_jerk_mm'], 2)} |"
        )
    lines += ["", "Means over pairs x seeds; [95 % interval] bootstrapped over the pairs (each pair's seeds averaged; mocap: over its "
              f"{rows['mocap (D_R)']['units']} takes). Goal error (docs/DESIGN.md): the method's own state at s_L's time against s_L, before "
              "s_L is laid in place (a composition's last two generated frames extrapolated one frame; a parametric model's own last "
              "frame); linear and SLERP seams interpolate onto s_L, so they reach it by construction.", ""]
    lines += table_head("COSMO minus", "foot skate (mm/frame)", "goal root error (mm)", "seam jerk (mm/frame³)", "pairs")
    for name, d in study["paired"].items():
        cells = [_with_ci(d[key]["difference"], d[key]["ci95"], nd) for key, nd in (("skate_mm_per_frame", 2), ("goal_root_mm", 0), ("seam_jerk_mm", 2))]
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {d['skate_mm_per_frame']['pairs']} |")
    lines += ["", "COSMO's pair means minus the row's, pair by pair (negative: COSMO lower, the better way for all three); an interval "
              "that excludes 0 is a difference the pairs show."]
    return lines


def training_table(training: dict) -> list[str]:
    """How far each model of the rivals' --models folder was trained (rivals.training_summary)."""
    lines = table_head("model", "data", "epochs (of at most)", "steps", "window stride", "training (min)", "last validation (mm)",
                       "best validation (mm)")
    for name, t in training.items():
        split = "D_T + D_R" if t["train_split"] == "all" else "D_T"
        last, best = (", ".join(f"{k.removeprefix('val_')} {v}" for k, v in t[key].items()) for key in ("final_validation", "best_validation"))
        lines.append(f"| {name} | {split} | {t['epochs']} ({t['max_epochs']}) | {t['steps']} | {t['stride']} | {t['train_minutes']:.1f} | {last} | {best} |")
    return lines


def markdown(r: dict) -> str:
    """The results page of a run's record (run.run_studies)."""
    tr = r["transition"]
    sfx = "_quick" if r["quick"] else ""
    ss = r["style_space"]
    lines = [
        "# Generation quality: COSMO against its rivals" + (" (quick run)" if r["quick"] else ""),
        "",
        f"{provenance(r)}, wall time {r['wall_seconds'] / 60:.1f} min. Budget: {r['budget']}.",
        "",
        f"## Transition error on held-out D_R gaps (P = {tr['P']}, {tr['gaps']} gaps)",
        *transition_table(tr),
        "",
        "## Plausible diversity against the fraction of the bank",
        "",
        "The sweep over the fraction of the networks' training data is not run (benchmarks/generation/diversity.py says why);",
        "the shipped networks' diversity against every rival, gated and ungated, is [diversity.md](diversity.md).",
        *diversity_table(r["diversity"]),
        "",
        f"![diversity](generation_quality{sfx}_diversity.png)",
        "",
        "## A style the networks never saw (leave-style-out), judged by a style classifier of real motion",
        "",
        "Per style X: the local network trained without X's D_T takes, every reference given the style of a held-out take of X;",
        "beside it the same generation with the network that saw X (same budget), and the references in their own styles.",
        "",
        *unseen_style_table(r["unseen_style"]),
        "",
        f"## Kinematic plausibility of whole sequences (480 frames, 3 references; benchmark protocol {r['protocol']}: "
        f"{len(r['kinematic_pairs'])} committed evaluation pairs x {r['budget']['kinematic_seeds']} seeds per method)",
        *kinematics_table(r["plausibility"]),
        "",
        "## How each model was trained",
        "",
        "COSMO's local and global networks and Baseline1-3 train on D_T only (D_R is the held-out bank the studies use);",
        "the VAE and GAN train on D_T and D_R, as the paper did for fairness (they have no memory bank to draw D_R from).",
        "Baseline1-3 copy the shipped COSMO global model's training settings (epochs, stride, batch, lr, gap); the VAE and",
        "GAN train for at least COSMO's 30 epochs, then until their held-out measure stops improving.",
        "These are the models the study read (models/ where it ships them all, `python -m cosmo.train_rivals`); training",
        "time is from each run's loss.csv, not part of the wall time above.",
        "",
        *training_table(r["training"]),
        "",
        "Seam jerk (docs/DESIGN.md): the mean joint jerk within 2 frames of each junction, the same statistic for every row:",
        "the composition's seams, and for clips that were not composed (mocap, VAE, GAN) the default layout's junction frames.",
        "",
        "## Non-linearity of transitions (right ankle height, second clip rotated)",
        f"![nonlinearity](generation_quality{sfx}_nonlinearity.png)",
        "",
        "## Style space",
        f"t-SNE of style features, {ss['points']['train']} D_T and {ss['points']['ref']} D_R windows. Mean nearest-D_T distance of a "
        f"D_R feature: {ss['ref_to_train_nn']:.3f} (D_T to D_T: {ss['train_to_train_nn']:.3f}).",
        "",
        f"![style t-SNE](generation_quality{sfx}_style_tsne.png)",
    ]
    return "\n".join(lines)
