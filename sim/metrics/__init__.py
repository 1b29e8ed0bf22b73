"""Physical-plausibility metrics of docs/DESIGN.md: kinematic (joints or humanoid foot geoms),
joint limits, IK residual and the residual root force of inverse dynamics.

    from sim.metrics import clip_metrics
    clip_metrics(load_clip("clip_qpos.npz"))   # {"joints": {...}, "humanoid": {...}}

Command line: ``python -m sim.metrics clip.npz [more.npz] [--json out.json]``.
"""

from sim.metrics.dynamics import RootForceConfig, residual_root_wrench, root_force_ratios
from sim.metrics.humanoid import foot_geom_samples, ik_residual_mm, joint_limit_violation
from sim.metrics.kinematic import float_mm, foot_skate, joint_metrics, penetration_mm, point_metrics
from sim.metrics.report import MetricsConfig, clip_metrics, format_table

__all__ = [
    "MetricsConfig", "RootForceConfig", "clip_metrics", "float_mm", "foot_geom_samples", "foot_skate",
    "format_table", "ik_residual_mm", "joint_limit_violation", "joint_metrics", "penetration_mm",
    "point_metrics", "residual_root_wrench", "root_force_ratios",
]
