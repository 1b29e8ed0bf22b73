"""Joint limits where they can fail: what the source motion asks of the humanoid's joint ranges.

The retargeter bounds every IK step inside the hinge ranges (and clips after), so a retargeted
qpos never violates them: checking qpos against the ranges measures the retargeter, not the
motion. Here the clip's joint positions are fitted *without* any bound or clip: the same IK
targets as sim.retarget's default recipe, except that a source knee bent backward stays on its
own side (the retargeter mirrors it onto the front); each frame is solved first with the hinge
ranges, then, from that pose, by the same IK with the ranges switched off. (Starting every frame
from its bounded fit finds the unbounded pose nearest the humanoid's ranges: a fit left to run
free from frame to frame can slip through a straight elbow or knee into the mirror-image branch,
a 180-degree twist of the parent with the hinge bent backward, which reaches the same points
and would read as a huge excess.) How far that unconstrained fit's hinges lie beyond the humanoid's ranges is what
the motion asks that the humanoid cannot give: ~0 for ordinary motion, tens of degrees for a
knee bent backward or an arm twisted through the trunk.

Reported per clip: the fraction of frames with any hinge more than `tolerance_deg` beyond its
range, the mean excess over those (frame, hinge) samples, the worst hinge and its largest
excess, and per hinge its largest excess and fraction of frames beyond.

For policies, `at_limit_mask` marks simulated frames where a hinge sits at (or past) a range
bound: MuJoCo's limit constraint is active there and pushes back with a force no actuator makes
(imitation.evaluate reports the fraction of such frames).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from sim import humanoid
from sim.metrics.humanoid import hinge_positions, limited_hinge_names
from sim.retarget.config import RetargetConfig
from sim.retarget.ik import IKSolver
from sim.retarget.kinematics import rest_body_positions
from sim.retarget.pipeline import check_positions, initial_targets
from sim.retarget.statistics import ClipStatistics
from sim.retarget.targets import heading_yaw, make_targets

#: An excess up to this counts as within range: the posture regulariser and round-off of an
#: unconstrained fit leave a joint that the motion holds right at its bound a hair outside it.
DEMAND_TOLERANCE_DEG = 2.0


@dataclass(frozen=True)
class LimitDemand:
    """How far beyond the humanoid's ranges a clip's motion asks its hinges (module docstring)."""

    fraction: float
    """Fraction of frames with any hinge more than the tolerance beyond its range."""
    mean_excess_deg: float
    """Mean excess over the (frame, hinge) samples beyond the tolerance (0 when none)."""
    max_excess_deg: float
    """Largest excess of any hinge on any frame."""
    worst_joint: str | None
    """The hinge with the largest excess (None when every hinge stays within the tolerance)."""
    per_joint_max_deg: dict[str, float]
    """Largest excess per hinge (only the hinges that go beyond the tolerance)."""
    per_joint_fraction: dict[str, float]
    """Fraction of frames beyond the tolerance per hinge (same hinges)."""
    tolerance_deg: float
    """The tolerance used."""

    def to_dict(self) -> dict:
        return {
            "fraction": self.fraction,
            "mean_excess_deg": self.mean_excess_deg,
            "max_excess_deg": self.max_excess_deg,
            "worst_joint": self.worst_joint,
            "per_joint_max_deg": self.per_joint_max_deg,
            "per_joint_fraction": self.per_joint_fraction,
            "tolerance_deg": self.tolerance_deg,
        }


def excess_deg(angles_rad: np.ndarray, ranges_rad: np.ndarray) -> np.ndarray:
    """(T, H) how far (deg) each hinge angle (T, H) lies outside its range (H, 2); 0 inside.

    A hinge angle is periodic: it is first wrapped to within 180 deg of its range's centre (an
    unbounded fit of nonsense poses can wind a hinge through whole turns), so no excess exceeds
    180 deg minus half the range."""
    centre = 0.5 * (ranges_rad[:, 0] + ranges_rad[:, 1])
    angles_rad = centre + (np.asarray(angles_rad, dtype=np.float64) - centre + np.pi) % (2.0 * np.pi) - np.pi
    below = np.maximum(ranges_rad[:, 0] - angles_rad, 0.0)
    above = np.maximum(angles_rad - ranges_rad[:, 1], 0.0)
    return np.degrees(below + above)


def summarize_excess(excess: np.ndarray, names: tuple[str, ...], tolerance_deg: float) -> LimitDemand:
    """LimitDemand of per-frame hinge excesses (T, H) (deg) of hinges `names`."""
    beyond = excess > tolerance_deg
    n = max(excess.shape[0], 1)
    joints = np.flatnonzero(beyond.any(axis=0))
    worst = int(np.argmax(excess.max(axis=0))) if excess.size else 0
    return LimitDemand(
        fraction=float(beyond.any(axis=1).sum() / n),
        mean_excess_deg=float(excess[beyond].mean()) if beyond.any() else 0.0,
        max_excess_deg=float(excess.max()) if excess.size else 0.0,
        worst_joint=names[worst] if beyond.any() else None,
        per_joint_max_deg={names[j]: float(excess[:, j].max()) for j in joints},
        per_joint_fraction={names[j]: float(beyond[:, j].sum() / n) for j in joints},
        tolerance_deg=tolerance_deg,
    )


def unconstrained_fit(
    positions_w: np.ndarray, contacts: np.ndarray, model: mujoco.MjModel, config: RetargetConfig = RetargetConfig(),
    statistics: ClipStatistics | None = None,
) -> np.ndarray:
    """(T, nq) the IK fit of the clip's positions with no hinge bound or clip (module docstring);
    `statistics`: the clip-wide ones a clip pins (sim.retarget.statistics), default its own."""
    pos = check_positions(positions_w)
    rest_w = rest_body_positions(model)
    frame, _ = initial_targets(pos, rest_w, config, contacts, statistics)
    targets = make_targets(pos, rest_w, frame, knees_flexion_only=False)
    bounded = IKSolver(model, config).solve_sequence(targets, heading_yaw(targets[0]))
    free = IKSolver(model, config, joint_limits=False)
    out = np.empty_like(bounded)
    for t, q in enumerate(bounded):  # each frame from its bounded fit: the nearest unbounded pose
        free.reset(q)
        free.solve_frame(targets[t], config.max_iters)
        out[t] = free.qpos
    return out


def limit_demand(
    positions_w: np.ndarray, contacts: np.ndarray, model: mujoco.MjModel | None = None,
    tolerance_deg: float = DEMAND_TOLERANCE_DEG, statistics: ClipStatistics | None = None,
) -> LimitDemand:
    """How far the clip's motion (positions (T, 21, 3), foot contacts (T, 2)) asks the humanoid's
    hinges beyond their ranges, before any bound or clip (`statistics`: as unconstrained_fit)."""
    if model is None:
        model = humanoid.load_model(scene=True)
    qpos = unconstrained_fit(positions_w, contacts, model, statistics=statistics)
    angles, ranges = hinge_positions(model, qpos)
    return summarize_excess(excess_deg(angles, ranges), limited_hinge_names(model), tolerance_deg)


#: A hinge this close to a range bound (or past it) is at its limit: MuJoCo's soft limit lets a
#: joint pushed into its bound sit a hair past it.
AT_LIMIT_MARGIN_DEG = 0.25


def at_limit_mask(angles_rad: np.ndarray, ranges_rad: np.ndarray, margin_deg: float = AT_LIMIT_MARGIN_DEG) -> np.ndarray:
    """(T, H) bool: hinge angle (T, H) within `margin_deg` of a bound of its range (H, 2), or past it."""
    angles_rad = np.asarray(angles_rad, dtype=np.float64)
    margin = np.radians(margin_deg)
    return (angles_rad <= ranges_rad[:, 0] + margin) | (angles_rad >= ranges_rad[:, 1] - margin)


def joint_limit_use(model: mujoco.MjModel, qpos: np.ndarray) -> dict:
    """Of simulated frames (T, nq): the fraction with a hinge at or past a range bound, and the
    hinge most often there (None if none ever is)."""
    angles, ranges = hinge_positions(model, np.asarray(qpos, dtype=np.float64))
    at = at_limit_mask(angles, ranges)
    counts = at.sum(axis=0)
    return {
        "joint_limit_fraction": float(at.any(axis=1).mean()) if len(at) else 0.0,
        "joint_limit_worst": limited_hinge_names(model)[int(np.argmax(counts))] if counts.any() else None,
    }
