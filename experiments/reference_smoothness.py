"""How much of the tracking reward's velocity term can a smooth motion earn on a reference?

The DeepMimic velocity term r_vel = exp(-k_v sum_i (dq_sim_i - dq_ref_i)^2) compares the 48 hinge
velocities with the reference's, and the reference's are those of the retargeted clip. Per clip
(default: the held-out D_R walks, retargeted as the tracker sees them):

1. the velocity term's ceiling for a motion only a little smoother than the reference: r_vel of the
   reference's hinge velocities (the clip's qvel, as the reward reads them) against those of the
   same reference's qpos smoothed by a Gaussian of --sigma-frames frames (default 1 frame, 33 ms
   at 30 fps), computed as the retargeting computes qvel, at the reward's k_v
   (imitation.reward.RewardConfig);
2. where the high-frequency motion comes from: the share of joint-position acceleration energy that
   the same smoothing removes, for the source motion (the clip's 21 canonical joints) and for the
   humanoid's canonical bodies after retargeting (forward kinematics of the clip's qpos). A larger
   humanoid share is frame-to-frame jitter that the retargeting adds;
3. which hinges carry the gap: the share of the summed squared velocity difference of item 1 per
   body part (toes, ankles, knees, hips, trunk, arms).

Two retargeting settings are measured side by side in one run: the default (a flattened toe snaps
back as the ball leaves the ground) and toe_release_rate_rad_s = 6 (it eases back after lift-off at
6 rad/s; sim.retarget.toes).

    python experiments/reference_smoothness.py [--content walk] [--split ref] [--sigma-frames 1]
        [--data data/bandai2.npz] [--out experiments/results]
"""

from __future__ import annotations

import argparse
import dataclasses
from collections import defaultdict
from pathlib import Path

import mujoco
import numpy as np
from scipy.ndimage import gaussian_filter1d

from benchmarks.lib.common import DEFAULT_MOCAP, REPO, header, provenance, publish
from cosmo.data.build import ensure_dataset
from cosmo.data.clip import Clip
from experiments import RESULTS
from imitation.library import ClipFilter, gather_clips, retarget_all
from imitation.reward import RewardConfig, velocity_error
from sim.humanoid import hinge_joint_ids, load_model
from sim.retarget.config import RetargetConfig
from sim.retarget.kinematics import body_positions
from sim.retarget.velocity import qvel_from_qpos

#: Recipes measured side by side: name -> retargeting config.
RECIPES = {
    "default (toes snap back)": RetargetConfig(),
    "toe_release_rate_rad_s = 6 (toes ease back)": dataclasses.replace(RetargetConfig(), toe_release_rate_rad_s=6.0),
}
#: Body parts of the breakdown: name -> the hinge-name part (the word after the side) it takes.
PARTS = {"toes": ("toe",), "ankles": ("ankle",), "knees": ("knee",), "hips": ("hip",),
         "trunk": ("spine", "chest", "neck", "head"), "arms": ("clavicle", "shoulder", "elbow", "wrist")}


def hinge_parts(model: mujoco.MjModel) -> np.ndarray:
    """(48,) the PARTS name of each hinge, in hinge_velocity_dofs order; an unknown name is an error."""
    out = []
    for j in hinge_joint_ids(model):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, int(j))
        words = name.split("_")
        body = words[1] if words[0] in ("l", "r") else words[0]
        part = [p for p, bodies in PARTS.items() if body in bodies]
        if not part:
            raise ValueError(f"hinge {name!r} belongs to none of the parts {PARTS}")
        out.append(part[0])
    return np.array(out)


def hinge_velocity_dofs(model: mujoco.MjModel) -> np.ndarray:
    """The qvel indices of the humanoid's hinge joints, in the order the tracking env reads them."""
    return model.jnt_dofadr[hinge_joint_ids(model)].astype(np.int64)


def smoothed_qpos(qpos: np.ndarray, sigma: float) -> np.ndarray:
    """qpos smoothed over time by a Gaussian of `sigma` frames; the root quaternion renormalised."""
    out = gaussian_filter1d(qpos, sigma, axis=0, mode="nearest")
    out[:, 3:7] /= np.linalg.norm(out[:, 3:7], axis=1, keepdims=True)
    return out


def hinge_velocities(model: mujoco.MjModel, qpos: np.ndarray, fps: float, dofs: np.ndarray) -> np.ndarray:
    """(T, 48) hinge velocities (rad/s) as the retargeting computes a clip's qvel
    (sim.retarget.velocity.qvel_from_qpos with RetargetConfig's smoothing)."""
    config = RetargetConfig()
    return qvel_from_qpos(model, qpos, 1.0 / fps, config.qvel_smooth_window, config.qvel_smooth_order)[:, dofs]


def high_frequency_share(pos: np.ndarray, sigma: float) -> float:
    """Share of the joint positions' acceleration energy ((T, J, 3), second differences) that
    smoothing by a Gaussian of `sigma` frames removes."""
    acc = np.diff(pos, 2, axis=0)
    smooth = np.diff(gaussian_filter1d(pos, sigma, axis=0, mode="nearest"), 2, axis=0)
    return float(((acc - smooth) ** 2).sum() / (acc**2).sum())


def clip_row(model: mujoco.MjModel, clip: Clip, sigma: float, k_v: float, dofs: np.ndarray) -> dict:
    qpos = np.asarray(clip.qpos, np.float64)
    ref = np.asarray(clip.qvel, np.float64)[:, dofs]  # what the tracker's reward compares with
    smooth = hinge_velocities(model, smoothed_qpos(qpos, sigma), clip.fps, dofs)
    gap = ((smooth - ref) ** 2).sum(axis=0)
    parts = hinge_parts(model)
    return {
        "gap_share_by_part": {p: float(gap[parts == p].sum() / max(gap.sum(), 1e-12)) for p in PARTS},
        "frames": len(qpos),
        "rms_hinge_velocity_rad_s": float(np.sqrt(np.mean(np.sum(ref * ref, axis=1)))),
        "velocity_term_ceiling": float(np.mean(np.exp(-k_v * velocity_error(smooth, ref)))),
        "high_frequency_share_source": high_frequency_share(np.asarray(clip.positions, np.float64), sigma),
        "high_frequency_share_humanoid": high_frequency_share(body_positions(model, qpos), sigma),
    }


def recipe_table(record: dict) -> list[str]:
    """One line per recipe: the means over clips, and the gap's share per body part."""
    lines = [
        "| recipe | velocity-term ceiling | high-frequency share, humanoid | " + " | ".join(f"gap share, {p}" for p in PARTS) + " |",
        "|---|---:|---:|" + "---:|" * len(PARTS),
    ]
    for recipe, per_clip in record["recipes"].items():
        rows = list(per_clip.values())
        shares = [np.mean([r["gap_share_by_part"][p] for r in rows]) for p in PARTS]
        lines.append(f"| {recipe} | {np.mean([r['velocity_term_ceiling'] for r in rows]):.3f} | "
                     f"{np.mean([r['high_frequency_share_humanoid'] for r in rows]):.3f} | " + " | ".join(f"{x:.2f}" for x in shares) + " |")
    return lines


def markdown(record: dict) -> str:
    default = next(iter(record["recipes"]))
    by_style = defaultdict(list)
    for name, row in record["recipes"][default].items():
        by_style[record["styles"][name]].append(row)
    keys = ("rms_hinge_velocity_rad_s", "velocity_term_ceiling", "high_frequency_share_source", "high_frequency_share_humanoid")
    lines = [
        "# How much of the velocity term a smooth motion can earn",
        "",
        provenance(record),
        "",
        f"{len(record['styles'])} clips ({', '.join(record['filter']['content'])}, split {record['filter']['split']}), retargeted. "
        f"Smoothing: a Gaussian of {record['sigma_frames']} frame(s); the reward's k_v = {record['k_v']}. Velocity-term ceiling: "
        "r_vel of the reference against its own smoothed qpos. High-frequency share: the part of the joint positions' "
        "acceleration energy that the smoothing removes, in the source motion and in the humanoid after retargeting. "
        "Gap share: the part of the summed squared velocity difference (reference against its smoothed self) on each body part's hinges.",
        "",
        "## The retargeting recipes side by side",
        "",
        *recipe_table(record),
        "",
        f"## Per style, {default}",
        "",
        "| style | clips | RMS hinge velocity (rad/s) | velocity-term ceiling | high-frequency share, source | high-frequency share, humanoid |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for style, rows in sorted(by_style.items()) + [("all", list(record["recipes"][default].values()))]:
        m = {k: np.mean([r[k] for r in rows]) for k in keys}
        lines.append(f"| {style} | {len(rows)} | {m[keys[0]]:.1f} | {m[keys[1]]:.3f} | {m[keys[2]]:.3f} | {m[keys[3]]:.3f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP)
    ap.add_argument("--content", default="walk", help="comma-separated content names")
    ap.add_argument("--split", default="ref", choices=("train", "ref", "all"))
    ap.add_argument("--every", type=int, default=1, help="every N-th matching clip")
    ap.add_argument("--sigma-frames", type=float, default=1.0)
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    if args.sigma_frames <= 0 or args.every < 1:
        raise SystemExit(f"--sigma-frames must be > 0 and --every >= 1, got {args.sigma_frames} and {args.every}")
    ensure_dataset(args.data, args.mocap)
    selection = ClipFilter(content=tuple(args.content.split(",")), split=args.split)
    source = gather_clips([args.data], selection)[:: args.every]
    model = load_model()
    k_v, dofs = RewardConfig().velocity_scale, hinge_velocity_dofs(model)
    recipes = {}
    for recipe, config in RECIPES.items():
        clips = retarget_all(source, workers=2, retarget_config=config)
        recipes[recipe] = {n: clip_row(model, c, args.sigma_frames, k_v, dofs) for n, c in clips}
    record = {**header(), "filter": {"content": list(selection.content), "split": selection.split}, "sigma_frames": args.sigma_frames,
              "k_v": k_v, "styles": {n: c.meta["style"] for n, c in source},
              "retarget_configs": {r: c.to_dict() for r, c in RECIPES.items()}, "recipes": recipes}
    publish("reference_smoothness", record, markdown(record), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
