"""COSMO's clean-up, part by part: the paper's generator, the improved one, and the improved one
with each part switched off, on the same composed motion, against real motion.

    python benchmarks/cleanup_ablation.py [--pairs 10] [--seeds 3]

Every (s_0, s_L) pair is composed twice per seed with the shipped COSMO weights, the layout,
references and styles the same: once with the paper's style transfer (the local network's
decode, `--variant paper`) and once with the improved variant's residual style transfer
(ComposeConfig.style_transfer). Every row is one of these two compositions through a clean-up
(cosmo.cleanup), so the rows differ by the style transfer and the clean-up alone. Pairs: the generation_quality pair,
then `--pairs` more drawn (seeded) from held-out D_R walking takes, start and end from
different takes. These are the tuning pairs (the clean-up's defaults were chosen on them;
benchmarks/lib/pairs.py leaves them out of the committed evaluation pairs): this page is the tuning
record, not a benchmark of the generator. Real motion: the D_R walking takes themselves. Rival rows
(linear, SLERP seams, as published) are composed on the same pairs and seeds. The seam step into s_L
(the generated frame next to s_L against it, cosmo.compose.goal_reach) is a smoothness figure, not
docs/DESIGN.md's goal error.

Targets (issue 13): foot skate <= 1.3x mocap's, skating ratio <= 0.4, seam jerk and
99th-percentile jerk <= 3x mocap's, bone-length std <= 5 mm, both end states honoured.
Writes benchmarks/results/cleanup_ablation.{md,json}.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from benchmarks.lib.common import REPO, RESULTS, header, made_by, tracker_label, write_results
from benchmarks.lib.generation_metrics import jerk_mm, junctions_of, seam_jerk
from cosmo.cleanup import CleanupConfig, clean_up
from cosmo.cleanup.bones import bone_length_std_mm
from cosmo.cleanup.pipeline import state_context
from cosmo.compose import goal_reach
from cosmo.data.clip import Clip
from cosmo.data.contacts import foot_contacts
from cosmo.data.dataset import MotionDataset, load_dataset
from cosmo.data.skeletons import FOOT_JOINTS
from cosmo.generate import CLEANUP_PARTS, GenerateConfig, generate
from sim.metrics.kinematic import joint_metrics

BENCHMARK_PAIR = ("dataset-2_walk_normal_004:30", "dataset-2_walk_active_004:60")  # generation_quality's
WALKS = ("walk", "walk-turn-left", "walk-turn-right")
#: name -> (style transfer of the composition, clean-up)
VARIANTS: dict[str, tuple[str, CleanupConfig]] = {
    "paper (no clean-up)": ("decode", CleanupConfig.off()),
    "improved (default)": ("residual", CleanupConfig()),
    "improved - residual style transfer": ("decode", CleanupConfig()),
    "improved - transition warp": ("residual", CleanupConfig(warp=False)),
    "improved - trunk interpolation": ("residual", CleanupConfig(trunk=False)),
    "improved - low-pass": ("residual", CleanupConfig(smooth=False)),
    "improved - seam inertialization": ("residual", CleanupConfig(seams=False)),
    "improved, s_0 and s_L's seams not inertialized (no recorded context)": ("residual", CleanupConfig(seam_state_context=False)),
    "improved - bone projection": ("residual", CleanupConfig(bones=False)),
    "improved, bones walked down from the pelvis (legs not kept on the feet)": ("residual", CleanupConfig(bones_keep_feet=False)),
    "improved - foot locking": ("residual", CleanupConfig(feet=False)),
    "improved - swing clearance": ("residual", CleanupConfig(clearance_m=0.0)),
    "improved, references' feet locked below 1.5 m/s (as the transitions')": ("residual", CleanupConfig(reference_lock_speed_mps=1.5)),
    "improved, every foot locked below 0.5 m/s": ("residual", CleanupConfig(lock_speed_mps=0.5)),
    "improved, transitions' feet locked below 4 m/s (the first default)": ("residual", CleanupConfig(lock_speed_mps=4.0)),
    "residual style transfer, no clean-up": ("residual", CleanupConfig.off()),
}
RIVALS = ("linear", "slerp")
METRICS = ("skate_mm_per_frame", "skating_ratio", "penetration_mm", "seam_jerk_mm", "jerk_p99_mm", "bone_std_mm",
           "planted_slide_mm", "seam_step_root_mm", "seam_step_heading_deg")


def planted_slide_mm(positions: np.ndarray, fps: float) -> float:
    """Mean horizontal slide (mm/frame) of a foot's slower joint over the frame pairs its contact
    label is on (cosmo.data.contacts on the motion itself): what a planted foot should not do."""
    contacts = foot_contacts(positions, fps)
    slides = []
    for side, joints in enumerate(FOOT_JOINTS.values()):
        on = contacts[1:, side] & contacts[:-1, side]
        if on.any():
            d = np.linalg.norm(np.diff(positions[:, list(joints), :2], axis=0), axis=-1).min(axis=1)
            slides.append(float(d[on].mean() * 1e3))
    return float(np.mean(slides)) if slides else 0.0


def measure(positions: np.ndarray, seams: list[int] | None, reach: dict | None, fps: float = 30.0) -> dict[str, float]:
    """The ablation's metrics of one sequence (seams None: real motion, its seam jerk at the default layout's junctions)."""
    m = joint_metrics(positions, fps)
    jerk = jerk_mm(positions)
    return {
        "skate_mm_per_frame": m["skate_mm_per_frame"],
        "skating_ratio": m["skating_ratio"],
        "penetration_mm": m["penetration_mm"],
        "seam_jerk_mm": seam_jerk(positions, junctions_of({} if seams is None else {"seams": seams}, len(positions))),
        "jerk_p99_mm": float(np.percentile(jerk, 99)),
        "bone_std_mm": bone_length_std_mm(positions),
        "planted_slide_mm": planted_slide_mm(positions, fps),
        "seam_step_root_mm": reach["end"]["root_mm"] if reach else float("nan"),
        "seam_step_heading_deg": reach["end"]["heading_deg"] if reach else float("nan"),
    }


def draw_pairs(ds: MotionDataset, n: int, seed: int = 0) -> list[tuple[str, str]]:
    """`n` (start, end) states from held-out walking takes (different takes), frames away from the ends."""
    takes = [i for i in ds.indices("ref") if ds.content[i] in WALKS and len(ds.clip_positions(i)) >= 60]
    if len(takes) < 2:
        raise SystemExit(f"the dataset has {len(takes)} held-out walking takes; the ablation needs at least 2")
    rng = np.random.default_rng(seed)
    pairs = []
    while len(pairs) < n:
        a, b = rng.choice(takes, size=2, replace=False)
        fa = int(rng.integers(10, len(ds.clip_positions(a)) - 10))
        fb = int(rng.integers(10, len(ds.clip_positions(b)) - 10))
        pairs.append((f"{ds.names[a]}:{fa}", f"{ds.names[b]}:{fb}"))
    return pairs


def compose_as_published(data: Path, models: Path, method: str, start: str, end: str, seed: int):
    """One sequence by `method` without any clean-up (the paper variant)."""
    return generate(GenerateConfig(start=start, end=end, data=data, models=models, method=method, seed=seed, variant="paper"))


def compose_residual(data: Path, models: Path, start: str, end: str, seed: int):
    """COSMO's improved composition (residual style transfer) before its clean-up."""
    return generate(GenerateConfig(start=start, end=end, data=data, models=models, method="cosmo", seed=seed,
                                   variant="improved", no_cleanup=CLEANUP_PARTS))


def summarize(rows: list[dict[str, float]]) -> dict[str, float]:
    return {k: float(np.nanmean([r[k] for r in rows])) for k in METRICS} | {"n": len(rows)}


CONTACT_ROWS = ("contact-trained local network, paper", "contact-trained local network, improved")


def as_clip(positions: np.ndarray, method: str, fps: float = 30.0) -> Clip:
    return Clip(positions.astype(np.float32), fps, method, {}, contacts=foot_contacts(positions, fps))


def run(data: Path, models: Path, n_pairs: int, seeds: int, contact_models: Path | None = None,
        tracker: Path | None = None) -> dict:
    ds = load_dataset(data)
    pairs = [BENCHMARK_PAIR, *draw_pairs(ds, n_pairs)]
    per: dict[str, list[dict]] = {name: [] for name in (*VARIANTS, *RIVALS, *(CONTACT_ROWS if contact_models else ()))}
    # the physics probe's clips: seed 0 of every pair, per row (name, clip, seams)
    physics: dict[str, list[tuple[str, Clip, list[int] | None]]] = {name: [] for name in per}
    cleanup_s = []
    for start, end in tqdm(pairs, desc="pairs"):
        for seed in range(seeds):
            composed = {"decode": compose_as_published(data, models, "cosmo", start, end, seed),
                        "residual": compose_residual(data, models, start, end, seed)}
            assert composed["decode"].meta["seams"] == composed["residual"].meta["seams"]
            for name, (transfer, config) in VARIANTS.items():
                clip = composed[transfer]
                p, seams = clip.positions.astype(np.float64), clip.meta["seams"]
                t = time.perf_counter()
                q, _ = clean_up(p, clip.fps, seams, config, state_context(clip.meta))
                cleanup_s.append(time.perf_counter() - t)
                reach = goal_reach(q, q[-2], q[-1], q[1], q[0])
                assert np.abs(q[[0, -1]] - p[[0, -1]]).max() < 1e-4, f"{name} moved an end state"
                per[name].append(measure(q, seams, reach))
                if seed == 0:
                    physics[name].append((f"pair{len(physics[name])}", as_clip(q, "cosmo"), seams))
            for method in RIVALS:
                r = compose_as_published(data, models, method, start, end, seed)
                per[method].append(measure(r.positions.astype(np.float64), r.meta["seams"], r.meta["goal_reach"]))
                if seed == 0:
                    physics[method].append((f"pair{len(physics[method])}", r, r.meta["seams"]))
            if contact_models is not None:  # the local network trained with the contact-consistency term
                paper = compose_as_published(data, contact_models, "cosmo", start, end, seed)
                improved = compose_residual(data, contact_models, start, end, seed)
                for name, r, config in zip(CONTACT_ROWS, (paper, improved), (CleanupConfig.off(), CleanupConfig())):
                    q, _ = clean_up(r.positions.astype(np.float64), r.fps, r.meta["seams"], config, state_context(r.meta))
                    per[name].append(measure(q, r.meta["seams"], goal_reach(q, q[-2], q[-1], q[1], q[0])))
    mocap = [measure(ds.clip_positions(i).astype(np.float64), None, None) for i in ds.indices("ref")
             if ds.content[i] in WALKS and len(ds.clip_positions(i)) >= 120]
    rows = {name: summarize(r) for name, r in per.items()} | {"mocap (D_R walks)": summarize(mocap)}
    probes = {}
    if tracker is not None:
        from experiments.physics_probe import probe

        walks = [i for i in ds.indices("ref") if ds.content[i] in WALKS and len(ds.clip_positions(i)) >= 120][: len(pairs)]
        physics["mocap (D_R walks)"] = [(str(ds.names[i]), as_clip(ds.clip_positions(i).astype(np.float64), "mocap"), None) for i in walks]
        for name, clips in tqdm(physics.items(), desc="physics probe"):
            if clips:
                probes[name] = probe(clips, tracker)
    return {"physics": probes, "tracker": None if tracker is None else tracker_label(tracker),
            "pairs": pairs, "seeds": seeds, "rows": rows, "cleanup_ms_mean": 1e3 * float(np.mean(cleanup_s)),
            "cleanup_config": dataclasses.asdict(CleanupConfig())}


def targets(rows: dict) -> dict[str, tuple[float, float, bool]]:
    """(value, bound, met) of the improved default for each issue-13 target."""
    ours, real = rows["improved (default)"], rows["mocap (D_R walks)"]
    checks = {
        "foot skate <= 1.3x mocap": (ours["skate_mm_per_frame"], 1.3 * real["skate_mm_per_frame"]),
        "skating ratio <= 0.4": (ours["skating_ratio"], 0.4),
        "seam jerk <= 3x mocap": (ours["seam_jerk_mm"], 3 * real["seam_jerk_mm"]),
        "99th-percentile jerk <= 3x mocap": (ours["jerk_p99_mm"], 3 * real["jerk_p99_mm"]),
        "bone-length std <= 5 mm": (ours["bone_std_mm"], 5.0),
    }
    return {k: (v, b, v <= b) for k, (v, b) in checks.items()}


def markdown(r: dict) -> str:
    lines = [
        "# COSMO's clean-up, part by part",
        "",
        f"{made_by(r)}, {r['machine']['cpu']}, {r['machine']['cores']} cores, "
        f"wall time {r['wall_seconds'] / 60:.1f} min.",
        "",
        f"{len(r['pairs'])} (s_0, s_L) pairs x {r['seeds']} seeds, 480 frames each: generation_quality's pair and "
        f"{len(r['pairs']) - 1} drawn from held-out D_R walking takes. Every COSMO row is one of two compositions "
        "of the same layout, references and styles (the shipped weights; the references re-styled by the network's decode, as the "
        "paper does, or by the improved variant's residual style transfer) through a different clean-up; linear and SLERP are composed "
        f"on the same pairs and seeds, as published. Clean-up time: {r['cleanup_ms_mean']:.0f} ms per sequence. "
        "The contact-trained rows (when present) compose with a local network trained with the contact-consistency "
        "term (`python -m cosmo.train local --contact-weight W`), so their motion differs from the other COSMO rows'.",
        "",
        "| variant | foot skate (mm/frame) | skating ratio | penetration (mm) | seam jerk (mm/frame³) | 99th-pct jerk (mm/frame³) "
        "| bone-length std (mm) | planted-foot slide (mm/frame) | seam step into s_L, root (mm) | seam step into s_L, heading (deg) "
        "| humanoid root force (m·g) | pieces tracked 2 s |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, row in r["rows"].items():
        ph = r.get("physics", {}).get(name)
        physics_cells = [f"{ph['root_force_ratio']:.2f}", f"{ph['survival']:.0%}"] if ph else ["—", "—"]
        name = name if name != "improved - residual style transfer" else "improved - residual style transfer (the decode instead)"
        cells = [f"{row['skate_mm_per_frame']:.1f}", f"{row['skating_ratio']:.3f}", f"{row['penetration_mm']:.2f}",
                 f"{row['seam_jerk_mm']:.1f}", f"{row['jerk_p99_mm']:.1f}", f"{row['bone_std_mm']:.1f}",
                 f"{row['planted_slide_mm']:.1f}", f"{row['seam_step_root_mm']:.0f}", f"{row['seam_step_heading_deg']:.1f}"]
        cells = [c.replace("nan", "—") for c in cells] + physics_cells
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", "Targets for the improved default (issue 13), against the mocap row of this run:", "",
              "| target | value | bound | met |", "|---|---:|---:|---|"]
    for k, (v, b, ok) in r["targets"].items():
        lines.append(f"| {k} | {v:.3f} | {b:.3f} | {'yes' if ok else '**no**'} |")
    lines += [
        "",
        "Seam jerk: the mean joint jerk within 2 frames of every junction of composed pieces (for mocap, over all frames).",
        "Physics (experiments/physics_probe.py; seed 0 of every pair, and as many D_R walks for mocap): each clip retargeted onto",
        "the humanoid; root force: the mean residual root force its motion needs beyond the ground contacts, in body weights;",
        "pieces tracked 2 s: the shipped tracker (models/tracker, zero-shot) started at the first frame of every piece after s_0",
        "and at the middle of every reference (mocap: every 60 frames), and the fraction of starts it tracks for 60 frames",
        "without early termination.",
        "Planted-foot slide: the slower foot joint's horizontal motion over the frames the motion's own contact labels",
        "call planted. Seam step into s_L: the last generated frame against s_L (the sequence then ends on s_L itself), not the goal error.",
    ]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--models", type=Path, default=REPO / "models")
    ap.add_argument("--pairs", type=int, default=10, help="pairs drawn from held-out takes, besides generation_quality's")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--contact-models", type=Path, help="a models folder whose local network was trained with "
                    "--contact-weight (and the shipped global one): adds its rows, paper and improved")
    ap.add_argument("--tracker", type=Path, default=REPO / "models" / "tracker",
                    help="the tracking policy of the physics columns (experiments/physics_probe.py)")
    ap.add_argument("--no-physics", action="store_true", help="skip the physics columns (kinematic metrics only)")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    tracker = None if args.no_physics else args.tracker
    record = {**header(), **run(args.data, args.models, args.pairs, args.seeds, args.contact_models, tracker)}
    record["targets"] = targets(record["rows"])
    record["wall_seconds"] = time.perf_counter() - t0
    write_results("cleanup_ablation", record, markdown(record), args.out)
    print(markdown(record))


if __name__ == "__main__":
    main()
