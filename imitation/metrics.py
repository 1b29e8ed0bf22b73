"""Tracking metrics of one episode (docs/DESIGN.md, "Tracking"), as pure functions.

  normalized return   mean per-step reward (each in [0, 1]) x fraction of the clip tracked
                      = sum of rewards / number of steps from the start frame to the clip end
  normalized length   steps taken / steps from the start frame to the clip end
  success             the episode reached the clip end (no early termination) and the mean body
                      distance to the reference never exceeded SUCCESS_DISTANCE_M
  G-MPJPE (mm)        mean world-frame distance of the 21 body origins to the reference's, over
                      the frames reached by stepping (the start frame, equal by construction, is
                      left out)
  acceleration error  mean norm of the difference of the bodies' second differences
  (mm/frame^2)        (p[t+1] - 2 p[t] + p[t-1]), over the tracked frames including the start
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from imitation.reward import TERM_NAMES

SUCCESS_DISTANCE_M = 0.5


@dataclass(frozen=True)
class TrackingMetrics:
    """One episode's tracking metrics (module docstring)."""

    normalized_return: float
    normalized_length: float
    success: bool
    g_mpjpe_mm: float
    accel_error_mm_per_frame2: float
    max_mean_body_distance_m: float
    mean_reward_terms: dict[str, float]
    start_frame: int
    n_steps: int
    n_possible_steps: int
    termination: str
    """'clip_end', 'ground_contact', 'distance' or 'unstable'."""

    def as_dict(self) -> dict:
        return asdict(self)


def mean_body_distance(sim_pos_w: np.ndarray, ref_pos_w: np.ndarray) -> np.ndarray:
    """Mean over the bodies (last-but-one axis) of the distance (m)."""
    return np.linalg.norm(sim_pos_w - ref_pos_w, axis=-1).mean(axis=-1)


def g_mpjpe_mm(sim_pos_w: np.ndarray, ref_pos_w: np.ndarray) -> float:
    """Global mean per-joint position error (mm) of (N, J, 3) world positions; nan when N = 0."""
    if sim_pos_w.shape[0] == 0:
        return float("nan")
    return float(1e3 * np.linalg.norm(sim_pos_w - ref_pos_w, axis=-1).mean())


def accel_error_mm_per_frame2(sim_pos_w: np.ndarray, ref_pos_w: np.ndarray) -> float:
    """Mean acceleration error (mm/frame^2) of (N, J, 3) positions; nan when N < 3."""
    if sim_pos_w.shape[0] < 3:
        return float("nan")
    acc_sim = sim_pos_w[2:] - 2.0 * sim_pos_w[1:-1] + sim_pos_w[:-2]
    acc_ref = ref_pos_w[2:] - 2.0 * ref_pos_w[1:-1] + ref_pos_w[:-2]
    return float(1e3 * np.linalg.norm(acc_sim - acc_ref, axis=-1).mean())


def tracking_metrics(
    rewards: dict[str, np.ndarray],
    sim_pos_w: np.ndarray,
    ref_pos_w: np.ndarray,
    start_frame: int,
    n_possible_steps: int,
    termination: str,
) -> TrackingMetrics:
    """Metrics of an episode of n steps: `rewards` maps each term of TERM_NAMES to (n,) values;
    sim_pos_w / ref_pos_w are (n + 1, 21, 3), the start frame first."""
    n = int(sim_pos_w.shape[0]) - 1
    if n_possible_steps < 1:
        raise ValueError(f"an episode needs at least one possible step, got {n_possible_steps}")
    if ref_pos_w.shape != sim_pos_w.shape or any(rewards[k].shape != (n,) for k in TERM_NAMES):
        raise ValueError("rewards, sim and reference positions of an episode must cover the same steps")
    distance = mean_body_distance(sim_pos_w, ref_pos_w)
    max_distance = float(distance.max())
    return TrackingMetrics(
        normalized_return=float(rewards["total"].sum() / n_possible_steps),
        normalized_length=n / n_possible_steps,
        success=termination == "clip_end" and max_distance <= SUCCESS_DISTANCE_M,
        g_mpjpe_mm=g_mpjpe_mm(sim_pos_w[1:], ref_pos_w[1:]),
        accel_error_mm_per_frame2=accel_error_mm_per_frame2(sim_pos_w, ref_pos_w),
        max_mean_body_distance_m=max_distance,
        mean_reward_terms={k: float(rewards[k].mean()) if n else float("nan") for k in TERM_NAMES},
        start_frame=int(start_frame),
        n_steps=n,
        n_possible_steps=int(n_possible_steps),
        termination=termination,
    )
