"""`retarget_clip`: a clip's joint positions -> the humanoid's qpos/qvel (clip.meta["retarget"]).

Steps: targets (scale about the first-frame ground-projected pelvis, degenerate bones fixed; the
clip-wide statistics from the clip, or pinned by its meta: sim.retarget.statistics) ->
per-frame IK, warm-started, to convergence (sim.retarget.ik) -> hinges clipped into range (the
limits are QP bounds, so this only removes solver round-off) -> toes flat on the ground at
push-off (sim.retarget.toes; optionally eased back after lift-off) -> ground correction
(sim.retarget.ground) -> qvel by mj_differentiatePos, Savitzky-Golay smoothed.

The clip's `positions` are kept as they are; the retargeted trajectory and everything needed to
rebuild the exact IK targets (scale, origin, degenerate joints, per-frame ground offset) go into
the output clip, so rerunning on the output gives the same qpos.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from cosmo.data.clip import Clip
from cosmo.data.contacts import foot_contacts
from cosmo.data.skeletons import N_JOINTS
from sim import humanoid
from sim.retarget.config import RetargetConfig
from sim.retarget.errors import RetargetError
from sim.retarget.ground import ground_offset
from sim.retarget.ik import IKSolver, IKStats
from sim.retarget.kinematics import body_positions, foot_lowest_z, rest_body_positions
from sim.retarget.statistics import PINNED_KEY, ClipStatistics, clip_statistics, pinned_statistics
from sim.retarget.targets import TargetFrame, ground_origin, heading_yaw, make_targets, stance_weights
from sim.retarget.toes import flatten_toes
from sim.retarget.velocity import qvel_from_qpos

#: Version of the retargeting recipe, recorded in clip.meta["retarget"].
RETARGET_VERSION = 2
#: Ground offsets are stored (and applied) rounded to this, so the meta rebuilds them exactly.
OFFSET_QUANTUM_M = 1e-6


@dataclass
class RetargetResult:
    """Everything `retarget_clip` produced."""

    clip: Clip
    """The input clip with qpos, qvel, contacts (computed if absent) and meta["retarget"]."""
    targets_w: np.ndarray
    """(T, 21, 3) the IK targets, after scaling and ground correction (m, world)."""
    body_pos_w: np.ndarray
    """(T, 21, 3) the humanoid's canonical body origins along the result (m, world)."""
    target_frame: TargetFrame
    """Scale, origin, degenerate joints and ground offset that made `targets_w`."""
    stats: IKStats
    """Iterations per frame and timings of the IK."""

    @property
    def residual_m(self) -> np.ndarray:
        """(T, 21) distance between each body origin and its target (m)."""
        return np.linalg.norm(self.body_pos_w - self.targets_w, axis=-1)


def check_positions(positions: np.ndarray) -> np.ndarray:
    """Positions as float64 (T, 21, 3); a clear error for a wrong shape or NaN/inf."""
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[1:] != (N_JOINTS, 3) or pos.shape[0] < 1:
        raise RetargetError(f"clip positions must have shape [T, {N_JOINTS}, 3], got {list(pos.shape)}")
    if not np.all(np.isfinite(pos)):
        t, j, _ = np.argwhere(~np.isfinite(pos))[0]
        raise RetargetError(f"clip positions have NaN/inf (first at frame {t}, joint {j})")
    return pos


def clip_contacts(clip: Clip, pos_w: np.ndarray) -> tuple[np.ndarray, str]:
    """(The clip's foot contacts (T, 2), where they came from): its own labels, else computed."""
    if clip.contacts is not None:
        return np.asarray(clip.contacts, dtype=bool), "clip"
    return foot_contacts(pos_w, clip.fps), "cosmo.data.contacts.foot_contacts"


def initial_targets(
    pos_w: np.ndarray, rest_w: np.ndarray, config: RetargetConfig, contacts: np.ndarray,
    statistics: ClipStatistics | None = None,
) -> tuple[TargetFrame, np.ndarray]:
    """The IK targets before the ground correction (sim.retarget.targets), and how they were made.
    `contacts` (T, 2): the clip's foot contacts (they anchor the "humanoid" legs' planted feet).
    `statistics`: the clip-wide statistics to use (sim.retarget.statistics); default the clip's own."""
    stats = statistics if statistics is not None else clip_statistics(pos_w, rest_w, config)
    frame = TargetFrame(
        scale=stats.scale,
        origin_w=ground_origin(pos_w),
        degenerate_joints=stats.degenerate_joints,
        proportions=config.proportions,
        foot_pitch_offset_rad=stats.foot_pitch_offset_rad,
        ground_offset_m=None,
        stance_weight=(
            stance_weights(contacts, config.stance_dilate_frames, config.stance_sigma_frames)
            if config.proportions == "humanoid" else None
        ),
    )
    return frame, make_targets(pos_w, rest_w, frame)


def retarget_clip(
    clip: Clip,
    config: RetargetConfig = RetargetConfig(),
    model: mujoco.MjModel | None = None,
    progress=None,
) -> RetargetResult:
    """Retarget `clip` onto the humanoid (module docstring). `progress(n)` ticks per IK frame."""
    t_start = time.perf_counter()
    pos = check_positions(clip.positions)
    if model is None:
        model = humanoid.load_model(scene=True)
    rest_w = rest_body_positions(model)

    contacts, contacts_source = clip_contacts(clip, pos)
    pinned = pinned_statistics(clip.meta, config)
    frame, targets = initial_targets(pos, rest_w, config, contacts, pinned)

    solver = IKSolver(model, config)
    qpos = solver.solve_sequence(targets, heading_yaw(targets[0]), progress)
    clipped = np.abs(qpos - np.stack([solver.clip_to_limits(q) for q in qpos]))
    qpos = np.stack([solver.clip_to_limits(q) for q in qpos])
    if config.toe_flatten_heights_m != (0.0, 0.0):
        qpos = flatten_toes(model, qpos, *config.toe_flatten_heights_m, config.toe_release_rate_rad_s, clip.fps)

    if config.ground_correction:
        offset = ground_offset(
            foot_lowest_z(model, qpos), contacts, config.max_ground_offset_m, config.ground_smooth_sigma_frames
        )
        offset = np.round(offset / OFFSET_QUANTUM_M) * OFFSET_QUANTUM_M
    else:
        offset = np.zeros(pos.shape[0])
    qpos[:, 2] += offset
    frame = replace(frame, ground_offset_m=offset)
    targets = make_targets(pos, rest_w, frame)

    qvel = qvel_from_qpos(model, qpos, 1.0 / clip.fps, config.qvel_smooth_window, config.qvel_smooth_order)
    body_w = body_positions(model, qpos)
    residual = np.linalg.norm(body_w - targets, axis=-1)
    stats = solver.stats.summary()
    meta = dict(clip.meta)
    meta["retarget"] = {
        "version": RETARGET_VERSION,
        "model": humanoid.HUMANOID_XML.name,
        "nq": int(model.nq),
        "nv": int(model.nv),
        "config": config.to_dict(),
        "targets": frame.to_dict(),
        "contacts_source": contacts_source,
        "statistics_source": f"clip meta[{PINNED_KEY!r}]" if pinned is not None else "the clip",
        "residual_mean_mm": float(1e3 * residual.mean()),
        "residual_max_mm": float(1e3 * residual.max()),
        "residual_per_body_mm": [float(x) for x in 1e3 * residual.mean(axis=0)],
        "ground_offset_mean_abs_mm": float(1e3 * np.abs(offset).mean()),
        "limit_clip_max_deg": float(np.degrees(clipped.max())),
        "iterations_mean": stats["iterations_mean"],
        "iterations_max": stats["iterations_max"],
        "converged_fraction": stats["converged_fraction"],
        "seconds": time.perf_counter() - t_start,
    }
    out = Clip(
        positions=clip.positions,
        fps=clip.fps,
        method=clip.method,
        meta=meta,
        qpos=qpos,
        qvel=qvel,
        contacts=contacts,
    )
    return RetargetResult(clip=out, targets_w=targets, body_pos_w=body_w, target_frame=frame, stats=solver.stats)
