"""The DeepMimic tracking reward (Peng et al. 2018), as pure functions of sim and reference states.

    r = (w_p r_pose + w_v r_vel + w_e r_ee + w_c r_com) / (w_p + w_v + w_e + w_c)

    r_pose = exp(-k_p sum_j angle(q_sim_j, q_ref_j)^2)   j: every body's rotation relative to its
             parent (quaternion from MuJoCo's xquat; the 48 hinges are grouped into the 20 bodies
             they rotate), plus the pelvis' world rotation when `pose_include_root` (rad)
    r_vel  = exp(-k_v sum_i (dq_sim_i - dq_ref_i)^2)     i: the 48 hinge velocities (rad/s)
    r_ee   = exp(-k_e sum_e ||p_sim_e - p_ref_e||^2)     e: wrists and toes, positions relative to
             the pelvis origin, world-aligned axes (m): the root's own drift is left to r_com
    r_com  = exp(-k_c ||com_sim - com_ref||^2)           whole-body centre of mass, world frame (m)

Every term lies in [0, 1] and the weights are normalised by their sum, so the total does too.
The defaults are DeepMimic's weights (0.65, 0.1, 0.15, 0.1) and scales (2, 0.1, 40, 10).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosmo.data.rotations import quat_conj, quat_mul
from imitation.errors import ImitationConfigError

#: Canonical indices (sim.humanoid.CANONICAL_BODIES) of the end effectors: wrists and toes.
END_EFFECTORS: tuple[int, ...] = (8, 12, 16, 20)


@dataclass(frozen=True)
class RewardConfig:
    """Weights and scales of the four DeepMimic terms (module docstring)."""

    pose_weight: float = 0.65
    """Weight of the joint-rotation term."""
    velocity_weight: float = 0.1
    """Weight of the hinge-velocity term."""
    end_effector_weight: float = 0.15
    """Weight of the wrist/toe position term."""
    com_weight: float = 0.1
    """Weight of the centre-of-mass term."""
    pose_scale: float = 2.0
    """k_p, per rad^2 of summed squared joint-rotation angles."""
    velocity_scale: float = 0.1
    """k_v, per (rad/s)^2 of summed squared hinge-velocity errors."""
    end_effector_scale: float = 40.0
    """k_e, per m^2 of summed squared wrist/toe position errors. The positions are pelvis-relative."""
    com_scale: float = 10.0
    """k_c, per m^2 of squared centre-of-mass error (world)."""
    pose_include_root: bool = True
    """Include the pelvis' world rotation in the pose term. Its rotation (tilt and heading) counts as
    one more joint."""

    def __post_init__(self) -> None:
        weights = (self.pose_weight, self.velocity_weight, self.end_effector_weight, self.com_weight)
        scales = (self.pose_scale, self.velocity_scale, self.end_effector_scale, self.com_scale)
        if min(weights) < 0 or sum(weights) <= 0:
            raise ImitationConfigError(f"reward weights must be >= 0 with a positive sum, got {weights}")
        if min(scales) < 0:
            raise ImitationConfigError(f"reward scales must be >= 0, got {scales}")

    @property
    def normalized_weights(self) -> tuple[float, float, float, float]:
        """(pose, velocity, end_effector, com) weights divided by their sum."""
        w = np.array([self.pose_weight, self.velocity_weight, self.end_effector_weight, self.com_weight])
        return tuple(float(x) for x in w / w.sum())  # type: ignore[return-value]


@dataclass(frozen=True)
class RewardTerms:
    """One step's reward: the weighted total and the four unweighted terms, each in [0, 1]; floats
    for one state, (B,) arrays for a batch of B."""

    total: float | np.ndarray
    pose: float | np.ndarray
    velocity: float | np.ndarray
    end_effector: float | np.ndarray
    com: float | np.ndarray

    def as_dict(self) -> dict[str, float | np.ndarray]:
        return {
            "total": self.total,
            "pose": self.pose,
            "velocity": self.velocity,
            "end_effector": self.end_effector,
            "com": self.com,
        }


TERM_NAMES: tuple[str, ...] = ("total", "pose", "velocity", "end_effector", "com")


@dataclass(frozen=True)
class TrackingState:
    """What the reward reads of one humanoid state (sim or reference), canonical body order; a
    batch of B states has (B, ...) on every field."""

    body_quat_w: np.ndarray
    """(21, 4) world body rotations, wxyz (MuJoCo xquat)."""
    body_pos_w: np.ndarray
    """(21, 3) world body origins (m)."""
    hinge_vel: np.ndarray
    """(48,) hinge velocities (rad/s), qvel order."""
    com_w: np.ndarray
    """(3,) whole-body centre of mass, world (m)."""


def local_rotations(body_quat_w: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """(..., J, 4) rotation of each body relative to its parent; the root (parent -1) keeps its
    world rotation."""
    parent_q = body_quat_w[..., np.maximum(parents, 0), :]
    local = quat_mul(quat_conj(parent_q), body_quat_w)
    return np.where((parents < 0)[:, None], body_quat_w, local)


def rotation_angle(q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
    """Geodesic angle (rad, in [0, pi]) between unit quaternions, batched over the last axis."""
    dot = np.abs(np.sum(q_a * q_b, axis=-1))
    return 2.0 * np.arccos(np.minimum(dot, 1.0))


def pose_error(sim_local: np.ndarray, ref_local: np.ndarray, include_root: bool) -> np.ndarray:
    """Sum of squared joint-rotation angles (rad^2) between (..., J, 4) local rotations (root first)."""
    angles = rotation_angle(sim_local, ref_local)
    if not include_root:
        angles = angles[..., 1:]
    return np.sum(angles * angles, axis=-1)


def velocity_error(sim_hinge_vel: np.ndarray, ref_hinge_vel: np.ndarray) -> np.ndarray:
    """Sum of squared hinge-velocity differences ((rad/s)^2) over the last axis."""
    d = sim_hinge_vel - ref_hinge_vel
    return np.sum(d * d, axis=-1)


def end_effector_error(sim_pos_w: np.ndarray, ref_pos_w: np.ndarray, effectors: tuple[int, ...] = END_EFFECTORS) -> np.ndarray:
    """Sum over the end effectors of squared distances (m^2) of their root-relative positions,
    of (..., J, 3) body positions."""
    idx = list(effectors)
    d = (sim_pos_w[..., idx, :] - sim_pos_w[..., :1, :]) - (ref_pos_w[..., idx, :] - ref_pos_w[..., :1, :])
    return np.sum(d * d, axis=(-2, -1))


def com_error(sim_com_w: np.ndarray, ref_com_w: np.ndarray) -> np.ndarray:
    """Squared centre-of-mass distance (m^2) of (..., 3) positions."""
    d = sim_com_w - ref_com_w
    return np.sum(d * d, axis=-1)


def tracking_reward(
    sim: TrackingState,
    ref: TrackingState,
    parents: np.ndarray,
    config: RewardConfig,
    ref_local: np.ndarray | None = None,
) -> RewardTerms:
    """The DeepMimic reward of one step (module docstring), of one state (float terms) or of a
    batch ((B,) terms). `ref_local` may pass the reference's precomputed local rotations
    ((..., J, 4)); they are computed from `ref.body_quat_w` otherwise."""
    sim_local = local_rotations(sim.body_quat_w, parents)
    if ref_local is None:
        ref_local = local_rotations(ref.body_quat_w, parents)
    pose = np.exp(-config.pose_scale * pose_error(sim_local, ref_local, config.pose_include_root))
    vel = np.exp(-config.velocity_scale * velocity_error(sim.hinge_vel, ref.hinge_vel))
    ee = np.exp(-config.end_effector_scale * end_effector_error(sim.body_pos_w, ref.body_pos_w))
    com = np.exp(-config.com_scale * com_error(sim.com_w, ref.com_w))
    wp, wv, we, wc = config.normalized_weights
    total = wp * pose + wv * vel + we * ee + wc * com
    if np.ndim(total) == 0:
        return RewardTerms(total=float(total), pose=float(pose), velocity=float(vel), end_effector=float(ee), com=float(com))
    return RewardTerms(total=total, pose=pose, velocity=vel, end_effector=ee, com=com)
