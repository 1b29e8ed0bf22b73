"""All plausibility metrics of one clip, and the table that lists them."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from cosmo.data.clip import Clip
from cosmo.data.contacts import foot_contacts
from sim import humanoid
from sim.metrics.dynamics import RootForceConfig, residual_root_wrench, root_force_ratios
from sim.metrics.fidelity import fidelity, stance_slide_mm
from sim.metrics.humanoid import foot_geom_samples, hinge_positions, ik_residual_mm, joint_limit_violation
from sim.metrics.kinematic import HEIGHT_TOLERANCE_M, NEAR_GROUND_M, SKATE_SPEED_MPS, joint_metrics, point_metrics
from sim.metrics.limits import limit_demand
from sim.retarget.config import RetargetConfig
from sim.retarget.kinematics import body_positions, rest_body_positions
from sim.retarget.statistics import pinned_statistics
from sim.retarget.targets import make_targets, target_frame_from_meta

#: Humanoid foot geoms are in stance when their lowest point is within this of the ground in both
#: frames of a pair (a surface touches the ground; joints sit inside the foot, hence docs/DESIGN.md's 5 cm)...
HUMANOID_STANCE_HEIGHT_M = 0.02
#: ... and it moves horizontally slower than this (low *and* slow, like cosmo.data.contacts; twice
#: that rule's 0.5 m/s, so a planted foot sliding at up to 33 mm/frame is still seen as skating).
HUMANOID_STANCE_SPEED_MPS = 1.0


@dataclass(frozen=True)
class MetricsConfig:
    """Thresholds of the metrics (docs/DESIGN.md's values by default)."""

    near_ground_m: float = NEAR_GROUND_M
    """A foot *joint* this close to the ground (both frames) counts for skate (m)."""
    skate_speed_mps: float = SKATE_SPEED_MPS
    """Horizontal speed above which a near-ground foot point skates (m/s)."""
    height_tolerance_m: float = HEIGHT_TOLERANCE_M
    """Penetration and float count only depth / height beyond this (m)."""
    humanoid_stance_height_m: float = HUMANOID_STANCE_HEIGHT_M
    """A humanoid foot geom is in stance when its lowest point is this close to the ground (m)..."""
    humanoid_stance_speed_mps: float = HUMANOID_STANCE_SPEED_MPS
    """... and it moves horizontally slower than this (m/s): skate and skating ratio of the
    humanoid count only stance pairs (the swing foot passing low is not skate)."""
    root_force: RootForceConfig = field(default_factory=RootForceConfig)
    """Residual root force settings (contact model)."""
    also_mujoco_contacts: bool = False
    """Also report the root force of mj_inverse with MuJoCo's soft contacts as they are."""
    limit_demand: bool = True
    """Fit the clip's positions with no joint bound (one more IK pass) and report how far beyond
    the humanoid's ranges the motion asks its hinges (sim.metrics.limits)."""


def _thresholds(config: MetricsConfig) -> dict[str, float]:
    return {
        "near_ground_m": config.near_ground_m,
        "speed_mps": config.skate_speed_mps,
        "tolerance_m": config.height_tolerance_m,
    }


def clip_metrics(clip: Clip, config: MetricsConfig = MetricsConfig(), model: mujoco.MjModel | None = None) -> dict:
    """{"joints": {...}} on the clip's positions, plus {"humanoid": {...}} when it has qpos.

    humanoid: the four kinematic metrics on the foot geoms (stance pairs only: low and slow),
    fidelity against the source clip's positions (segment directions, knee/elbow bends, stance-foot
    slide of source and humanoid; sim.metrics.fidelity), the joint-limit demand of the source
    motion (sim.metrics.limits) beside the post-retarget violation (0 by construction: the IK
    bounds the joints), the IK convergence residual (against the targets rebuilt from
    meta["retarget"]; None when the clip was not made by sim.retarget) and the residual root force.
    """
    out: dict = {"frames": clip.n_frames, "fps": clip.fps, "method": clip.method}
    out["joints"] = joint_metrics(clip.positions, clip.fps, **_thresholds(config))
    if clip.qpos is None:
        return out
    if model is None:
        model = humanoid.load_model(scene=True)
    qpos = np.asarray(clip.qpos, dtype=np.float64)
    if qpos.shape[1] != model.nq:
        raise ValueError(f"clip qpos has {qpos.shape[1]} columns; the humanoid has nq = {model.nq}")
    qvel = np.asarray(clip.qvel, dtype=np.float64)
    source_w = np.asarray(clip.positions, dtype=np.float64)
    body_w = body_positions(model, qpos)
    contacts = clip.contacts if clip.contacts is not None else foot_contacts(source_w, clip.fps)
    disp, height, _ = foot_geom_samples(model, qpos)
    h = point_metrics(disp, height, clip.fps, near_ground_m=config.humanoid_stance_height_m,
                      speed_mps=config.skate_speed_mps, tolerance_m=config.height_tolerance_m,
                      stance_speed_mps=config.humanoid_stance_speed_mps)
    fid = fidelity(source_w, body_w)
    h["fidelity"] = fid
    h["segment_direction_error_deg"] = fid["judged_direction_deg"]
    h["knee_bend_error_deg"] = fid["bend_deg"]["knee"]
    h["elbow_bend_error_deg"] = fid["bend_deg"]["elbow"]
    h["source_stance_slide_mm"] = stance_slide_mm(source_w, contacts)
    h["stance_slide_mm"] = stance_slide_mm(body_w, contacts)
    if config.limit_demand:
        demand = limit_demand(source_w, contacts, model, statistics=pinned_statistics(clip.meta, RetargetConfig()))
        h["limit_demand"] = demand.to_dict()
        h["limit_demand_fraction"] = demand.fraction
        h["limit_demand_max_deg"] = demand.max_excess_deg
        h["limit_demand_worst_joint"] = demand.worst_joint
    angles, ranges = hinge_positions(model, qpos)
    h["limit_violation_fraction"], h["limit_excess_deg"] = joint_limit_violation(angles, ranges)
    h["ik_residual_mm"] = None
    if "retarget" in clip.meta and "targets" in clip.meta["retarget"]:
        frame = target_frame_from_meta(clip.meta["retarget"], clip.n_frames)
        targets = make_targets(source_w, rest_body_positions(model), frame)
        h["ik_residual_mm"] = ik_residual_mm(body_w, targets)
    wrench = residual_root_wrench(model, qpos, qvel, clip.fps, config.root_force)
    h["root_force_ratio"], h["root_torque_ratio"] = root_force_ratios(wrench, model)
    if config.also_mujoco_contacts:
        soft = RootForceConfig(contact_model="mujoco")
        wrench = residual_root_wrench(model, qpos, qvel, clip.fps, soft)
        h["root_force_ratio_mujoco"], h["root_torque_ratio_mujoco"] = root_force_ratios(wrench, model)
    out["humanoid"] = h
    return out


#: Table columns: (header, section, key, format).
COLUMNS: tuple[tuple[str, str, str, str], ...] = (
    ("frames", "", "frames", "{:d}"),
    ("skate", "joints", "skate_mm_per_frame", "{:.2f}"),
    ("skate%", "joints", "skating_ratio", "{:.1%}"),
    ("pen", "joints", "penetration_mm", "{:.2f}"),
    ("float", "joints", "float_mm", "{:.2f}"),
    ("h.skate", "humanoid", "skate_mm_per_frame", "{:.2f}"),
    ("h.skate%", "humanoid", "skating_ratio", "{:.1%}"),
    ("h.pen", "humanoid", "penetration_mm", "{:.2f}"),
    ("h.float", "humanoid", "float_mm", "{:.2f}"),
    ("dir", "humanoid", "segment_direction_error_deg", "{:.1f}"),
    ("knee", "humanoid", "knee_bend_error_deg", "{:.1f}"),
    ("elbow", "humanoid", "elbow_bend_error_deg", "{:.1f}"),
    ("slide", "humanoid", "source_stance_slide_mm", "{:.1f}"),
    ("h.slide", "humanoid", "stance_slide_mm", "{:.1f}"),
    ("lim.ask", "humanoid", "limit_demand_fraction", "{:.1%}"),
    ("lim.max", "humanoid", "limit_demand_max_deg", "{:.1f}"),
    ("ik_conv", "humanoid", "ik_residual_mm", "{:.1f}"),
    ("F/mg", "humanoid", "root_force_ratio", "{:.3f}"),
    ("T/mgl", "humanoid", "root_torque_ratio", "{:.3f}"),
)
UNITS_LINE = (
    "skate, slide: mm/frame; pen, float, ik_conv: mm; dir, knee, elbow, lim.max: deg. h.*: humanoid foot geoms after "
    "retargeting (skate: stance pairs, lowest point < 2 cm and < 1 m/s). dir: worst mean segment-direction error of "
    "thigh, shank, upper arm, forearm, spine against the source clip; knee, elbow: mean bend error against the source; "
    "slide, h.slide: stance-foot slide of the source and the humanoid; lim.ask: frames on which the source motion asks "
    "a joint > 2 deg beyond the humanoid's range (fitted without bounds), lim.max: the largest such excess; ik_conv: IK "
    "residual against its own targets (convergence, not fidelity); F/mg, T/mgl: mean |residual root force| / body "
    "weight, |torque| / (body weight x 1 m)"
)


def format_table(rows: list[tuple[str, dict]]) -> str:
    """A fixed-width table, one row per (name, clip_metrics result)."""
    header = ["clip"] + [c[0] for c in COLUMNS]
    body = []
    for name, m in rows:
        cells = [name]
        for _, section, key, fmt in COLUMNS:
            value = m.get(key) if section == "" else m.get(section, {}).get(key)
            cells.append("-" if value is None else fmt.format(value))
        body.append(cells)
    widths = [max(len(r[i]) for r in [header] + body) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))) for r in [header] + body]
    return "\n".join(lines + [UNITS_LINE])
