"""Settings of the retargeter (one typed dataclass; every field documented)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from cosmo.dataclass_cli import from_dict, to_dict
from sim.retarget.errors import RetargetError

#: Per-body IK weights (position cost per metre), canonical order. Feet and pelvis pull hardest:
#: they carry the contacts and the root; clavicles least: their placement differs most between rigs.
DEFAULT_BODY_WEIGHTS: tuple[float, ...] = (
    3.0, 1.0, 1.0, 1.0, 1.0,      # pelvis spine chest neck head
    0.3, 1.0, 1.0, 1.0,           # l_clavicle l_shoulder l_elbow l_wrist
    0.3, 1.0, 1.0, 1.0,           # r_clavicle ...
    1.0, 1.5, 3.0, 3.0,           # l_hip l_knee l_ankle l_toe
    1.0, 1.5, 3.0, 3.0,           # r_hip ...
)

Backend = Literal["fast", "mink"]
ScaleFrom = Literal["legs", "legs_trunk", "none"]
Proportions = Literal["humanoid", "source_ankles", "source"]
WarmStart = Literal["previous", "extrapolate"]


@dataclass(frozen=True)
class RetargetConfig:
    """How `retarget_clip` maps clip joint positions onto the humanoid."""

    backend: Backend = "fast"
    """IK backend. "fast": one stacked position task for the 21 bodies (one mj_jacBody per body)
    plus mink's PostureTask, the joint box limits of mink.ConfigurationLimit passed to DAQP as
    simple bounds. "mink": one mink.FrameTask per body (orientation cost 0) and mink.solve_ik with
    ConfigurationLimit as general inequalities. Both minimise the same objective."""
    solver: str = "daqp"
    """QP solver (qpsolvers name; the "fast" backend always calls DAQP directly)."""
    body_weights: tuple[float, ...] = DEFAULT_BODY_WEIGHTS
    """Position cost per canonical body (21 values, canonical order), per metre of error."""
    posture_cost: float = 0.02
    """Cost per radian of the PostureTask pulling the hinges toward the home pose (regulariser)."""
    damping: float = 1e-3
    """Levenberg-Marquardt damping added to the QP Hessian diagonal (all 54 dofs)."""
    limit_gain: float = 0.95
    """mink.ConfigurationLimit gain: a step may cover this fraction of the distance to a limit."""
    max_iters: int = 20
    """Most IK iterations on a frame after the first."""
    first_frame_max_iters: int = 200
    """Most IK iterations on the first frame (it starts from the home pose)."""
    tol_step_m: float = 1e-4
    """Converged when no body origin moved more than this in the last iteration (m)."""
    tol_error_m: float = 1e-3
    """Converged when every body origin is within this of its target (m)."""
    warm_start: WarmStart = "extrapolate"
    """Initial guess of frame t: "previous" = frame t-1's solution; "extrapolate" = constant
    velocity from frames t-2, t-1 (then clipped into the joint ranges)."""
    scale_from: ScaleFrom = "legs"
    """Source-to-humanoid scale: "legs" = humanoid leg length (hip-knee-ankle) over the clip's
    median leg length; "legs_trunk" = the mean of the leg and trunk (pelvis-spine-chest-neck)
    ratios; "none" = 1."""
    proportions: Proportions = "humanoid"
    """"humanoid": the skeleton rebuilt with the humanoid's bone lengths along the source's bone
    directions. Legs are rooted at the hips: the humanoid's hip centre sits on the source's (the
    pelvis placed from it) and each ankle at its hip plus the source's hip -> ankle vector, so leg
    extension, knee bend and foot placement are the source's whatever the rigs' hip placement;
    hips, clavicles and shoulders at the humanoid's rest offsets in the source's pelvis / chest
    frame; trunk and arms from their parents along the source's directions.
    "source_ankles": recipe 1 (before issue 11): the same, but pelvis and ankles at the scaled
    source positions, so legs crouch or stretch by the rigs' pelvis-to-hip difference.
    "source": the uniformly scaled source positions as they are (see sim.retarget.targets)."""
    stance_dilate_frames: int = 2
    """"humanoid" legs: a foot's contact labels are widened by this many frames on each side
    before they weight the planted-ankle placement against the source's leg directions."""
    stance_sigma_frames: float = 1.5
    """Gaussian smoothing (frames) of that stance weight, so the ankle eases between the two."""
    degenerate_bone_fraction: float = 0.25
    """A source bone whose median length is below this fraction of the humanoid's is degenerate
    (CMU BVH clavicles sit on the chest): its joint target is moved onto the parent-child line at
    the humanoid's proportion."""
    toe_flatten_heights_m: tuple[float, float] = (0.03, 0.08)
    """Toe hinges cancel the foot's pitch (toes flat on the ground at push-off) when the ball of
    the foot is below the first height, not at all above the second, linearly between
    (sim.retarget.toes). (0, 0) switches it off."""
    toe_release_rate_rad_s: float | None = None
    """After lift-off a flattened toe eases back toward its flat-toe angle at most at this rate
    (rad/s) instead of snapping back as the ball leaves the ground (sim.retarget.toes); None = no
    limit, the default: a tracker trained on references with 6 rad/s did not track the held-out
    walks better, and the shipped one, trained on snapping toes, tracks them worse with it
    (the superseded page tracker_retrain_toes.md: `git show 5db27c9:benchmarks/results/tracker_retrain_toes.md`)."""
    ground_correction: bool = True
    """Shift the root vertically per frame so the lowest foot geom of a contact foot touches z=0."""
    max_ground_offset_m: float = 0.08
    """Bound of the ground correction (m): it repairs foot-geometry mismatch between skeletons
    (a few cm), never a clip's real float or sink, which stays for sim.metrics to see."""
    ground_smooth_sigma_frames: float = 1.5
    """Gaussian smoothing (frames) of the per-frame ground offset."""
    qvel_smooth_window: int = 5
    """Savitzky-Golay window (frames, odd) smoothing qvel; 1 = no smoothing."""
    qvel_smooth_order: int = 2
    """Savitzky-Golay polynomial order."""

    def __post_init__(self) -> None:
        if self.backend not in ("fast", "mink"):
            raise RetargetError(f"config backend must be 'fast' or 'mink', got {self.backend!r}")
        if self.warm_start not in ("previous", "extrapolate"):
            raise RetargetError(f"config warm_start must be 'previous' or 'extrapolate', got {self.warm_start!r}")
        if self.scale_from not in ("legs", "legs_trunk", "none"):
            raise RetargetError(f"config scale_from must be 'legs', 'legs_trunk' or 'none', got {self.scale_from!r}")
        if self.proportions not in ("humanoid", "source_ankles", "source"):
            raise RetargetError(
                f"config proportions must be 'humanoid', 'source_ankles' or 'source', got {self.proportions!r}"
            )
        if len(self.body_weights) != 21 or min(self.body_weights) < 0:
            raise RetargetError(f"config body_weights needs 21 values >= 0, got {len(self.body_weights)}")
        for name in ("posture_cost", "damping", "tol_step_m", "tol_error_m", "max_ground_offset_m",
                     "ground_smooth_sigma_frames", "degenerate_bone_fraction", "stance_dilate_frames",
                     "stance_sigma_frames"):
            if not getattr(self, name) >= 0:
                raise RetargetError(f"config {name} must be >= 0, got {getattr(self, name)}")
        low, high = self.toe_flatten_heights_m
        if not (low == high == 0 or 0 <= low < high):
            raise RetargetError(f"config toe_flatten_heights_m must be (low, high) with 0 <= low < high, or (0, 0); got {self.toe_flatten_heights_m}")
        if self.toe_release_rate_rad_s is not None and not self.toe_release_rate_rad_s > 0:
            raise RetargetError(f"config toe_release_rate_rad_s must be > 0 or None (no limit), got {self.toe_release_rate_rad_s}")
        if not 0 < self.limit_gain <= 1:
            raise RetargetError(f"config limit_gain must be in (0, 1], got {self.limit_gain}")
        if self.max_iters < 1 or self.first_frame_max_iters < 1:
            raise RetargetError("config max_iters and first_frame_max_iters must be >= 1")
        if self.qvel_smooth_window < 1 or self.qvel_smooth_window % 2 == 0:
            raise RetargetError(f"config qvel_smooth_window must be odd and >= 1, got {self.qvel_smooth_window}")
        if self.qvel_smooth_window > 1 and not 0 <= self.qvel_smooth_order < self.qvel_smooth_window:
            raise RetargetError("config qvel_smooth_order must be in [0, qvel_smooth_window)")

    def to_dict(self) -> dict:
        """JSON-able form (recorded in clip.meta["retarget"]["config"]; tuples as lists)."""
        return to_dict(self)

    @classmethod
    def from_dict(cls, values: dict) -> RetargetConfig:
        """Inverse of `to_dict`; unknown keys or wrongly typed values are a RetargetError."""
        return from_dict(cls, values, "retarget config", RetargetError)
