"""All plausibility metrics of one clip, and the table that lists them."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from cosmo.data.clip import Clip
from sim import humanoid
from sim.metrics.dynamics import RootForceConfig, residual_root_wrench, root_force_ratios
from sim.metrics.humanoid import foot_geom_samples, hinge_positions, ik_residual_mm, joint_limit_violation
from sim.metrics.kinematic import HEIGHT_TOLERANCE_M, NEAR_GROUND_M, SKATE_SPEED_MPS, joint_metrics, point_metrics
from sim.retarget.kinematics import body_positions, rest_body_positions
from sim.retarget.targets import make_targets, target_frame_from_meta


@dataclass(frozen=True)
class MetricsConfig:
    """Thresholds of the metrics (DESIGN.md's values by default)."""

    near_ground_m: float = NEAR_GROUND_M
    """A foot point this close to the ground (both frames) counts for skate (m)."""
    skate_speed_mps: float = SKATE_SPEED_MPS
    """Horizontal speed above which a near-ground foot point skates (m/s)."""
    height_tolerance_m: float = HEIGHT_TOLERANCE_M
    """Penetration and float count only depth / height beyond this (m)."""
    root_force: RootForceConfig = field(default_factory=RootForceConfig)
    """Residual root force settings (contact model)."""
    also_mujoco_contacts: bool = False
    """Also report the root force of mj_inverse with MuJoCo's soft contacts as they are."""


def _thresholds(config: MetricsConfig) -> dict[str, float]:
    return {
        "near_ground_m": config.near_ground_m,
        "speed_mps": config.skate_speed_mps,
        "tolerance_m": config.height_tolerance_m,
    }


def clip_metrics(clip: Clip, config: MetricsConfig = MetricsConfig(), model: mujoco.MjModel | None = None) -> dict:
    """{"joints": {...}} on the clip's positions, plus {"humanoid": {...}} when it has qpos.

    humanoid: the four kinematic metrics on the foot geoms, joint-limit violation, IK residual
    (against the targets rebuilt from meta["retarget"]; None when the clip was not made by
    sim.retarget) and the residual root force.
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
    disp, height, _ = foot_geom_samples(model, qpos)
    h = point_metrics(disp, height, clip.fps, **_thresholds(config))
    angles, ranges = hinge_positions(model, qpos)
    h["limit_violation_fraction"], h["limit_excess_deg"] = joint_limit_violation(angles, ranges)
    h["ik_residual_mm"] = None
    if "retarget" in clip.meta and "targets" in clip.meta["retarget"]:
        frame = target_frame_from_meta(clip.meta["retarget"], clip.n_frames)
        targets = make_targets(clip.positions, rest_body_positions(model), frame)
        h["ik_residual_mm"] = ik_residual_mm(body_positions(model, qpos), targets)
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
    ("viol", "humanoid", "limit_violation_fraction", "{:.1%}"),
    ("excess", "humanoid", "limit_excess_deg", "{:.2f}"),
    ("ik_res", "humanoid", "ik_residual_mm", "{:.1f}"),
    ("F/mg", "humanoid", "root_force_ratio", "{:.3f}"),
    ("T/mgl", "humanoid", "root_torque_ratio", "{:.3f}"),
)
UNITS_LINE = (
    "skate: mm/frame; pen, float, ik_res: mm; excess: deg; F/mg: mean |residual root force| / body weight; "
    "T/mgl: mean |residual root torque| / (body weight x 1 m); h.*: humanoid foot geoms after retargeting"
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
