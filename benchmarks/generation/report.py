"""The generation-quality results as markdown: one function per table, `markdown` for the page."""

from __future__ import annotations

from benchmarks.generation.diversity import SWEEP_METHODS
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
    """Study 1's tables: per sweep, fraction and method the share of samples passing the plausibility
    gate and the diversity of those that pass (std and APD, cm)."""
    lines = []
    for sweep, rows in d["sweeps"].items():
        methods = SWEEP_METHODS[sweep]
        what = "the networks' training data (bank whole)" if sweep == "networks" else "the bank D_R (shipped networks)"
        lines += ["", f"Fraction of {what}:", ""]
        lines += table_head("fraction", *(f"{m.upper()} {col}" for m in methods for col in ("plausible", "std (cm)", "APD (cm)")))
        for pct, row in rows.items():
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


def kinematics_table(rows: dict) -> list[str]:
    """Study 5's table, one row per method and the mocap reference."""
    lines = table_head("method", "foot skate (mm/frame)", "skating ratio", "penetration (mm)", "float (mm)", "goal root error (mm)",
                       "goal heading error (deg)", "seam jerk (mm/frame³)")
    for name, row in rows.items():
        goal = (["by construction"] * 2 if row.get("goal_by_construction") == 1.0 else
                [fmt(row['goal_root_mm'], 0), fmt(row['goal_heading_deg'], 1)])
        lines.append(
            f"| {name} | {fmt(row['skate_mm_per_frame'], 2)} | {fmt(row['skating_ratio'], 3)} | {fmt(row['penetration_mm'], 1)} | "
            f"{fmt(row['float_mm'], 1)} | {goal[0]} | {goal[1]} | {fmt(row['seam_jerk_mm'], 2)} |"
        )
    lines += ["", "Goal error (docs/DESIGN.md): the method's own state at s_L's time against s_L, before s_L is laid in place "
              "(a composition's last two generated frames extrapolated one frame; a parametric model's own last frame); "
              "linear and SLERP seams interpolate onto s_L, so they reach it by construction."]
    return lines


def training_table(training: dict) -> list[str]:
    """How far each model of the rivals' --models folder was trained (rivals.training_summary)."""
    lines = table_head("model", "data", "epochs", "steps", "window stride", "training (min)", "final validation (mm)")
    for name, t in training.items():
        split = "D_T + D_R" if t["train_split"] == "all" else "D_T"
        val = ", ".join(f"{k.removeprefix('val_')} {v}" for k, v in t["final_validation"].items())
        lines.append(f"| {name} | {split} | {t['epochs']} | {t['steps']} | {t['stride']} | {t.get('train_minutes', float('nan')):.1f} | {val} |")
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
        "## Plausible diversity against the fraction of data (networks' training data, and the bank separately)",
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
        "Baseline1-3 copy the shipped COSMO global model's training settings (epochs, stride, batch, lr, gap).",
        "",
        "Training time: this machine, from each run's loss.csv (models are cached between benchmark runs, so the",
        "wall time above does not include it); the machine was shared with other jobs while they trained, so these",
        "are upper bounds.",
        "",
        *training_table(r.get("training", {})),
        "",
        "Goal errors: the last generated frame against s_L (the clip then ends on s_L itself); the VAE and GAN do not see",
        "s_L (as in the paper), so their error is how far free-running generation ends from it. Seam jerk: at the junctions",
        "of composed pieces (chunk boundaries for VAE/GAN); for mocap, over all frames.",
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
