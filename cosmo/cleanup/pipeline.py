"""`clean_up`: the three clean-up parts in order, over a typed config (package docstring)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from cosmo.cleanup.bones import bone_length_std_mm, end_state_lengths, project_bone_lengths, project_keeping_feet
from cosmo.cleanup.foot_lock import FootLockStatistics, foot_lock_statistics, lock_feet
from cosmo.cleanup.seams import inertialize_seams
from cosmo.cleanup.smoothing import low_pass
from cosmo.cleanup.trunk import interpolate_trunks
from cosmo.cleanup.warp import transition_spans, warp_transitions
from cosmo.errors import ConfigError


@dataclass(frozen=True)
class CleanupConfig:
    """Which clean-up parts run, and their settings."""

    warp: bool = True
    """Turn and shift every transition, blended across it, so that it meets the pieces either side
    (cosmo.cleanup.warp): the global network does not always reach its goal's heading."""
    trunk: bool = True
    """Interpolate each transition's trunk (the spine, chest, neck and head directions in the
    pelvis' heading frame) between the pieces either side (cosmo.cleanup.trunk): the global
    network's independent per-joint error bends the trunk's short segments by tens of degrees
    (its neck-to-head segment tilts up to 70 deg from vertical and straightens within a second), which a simulated humanoid
    cannot follow."""
    smooth: bool = True
    """Low-pass every joint trajectory (zero-phase Butterworth, the end frames kept): first, against
    the local network's frame-to-frame jitter, and again last, to round off the foot locks'
    blends (a held foot is constant, so the filter leaves it held)."""
    cutoff_hz: float = 6.0
    """Cut-off of the low-pass (Hz)."""
    seams: bool = True
    """Inertialize every junction between composed pieces (position and velocity made continuous),
    each into the transition beside it."""
    seam_state_context: bool = True
    """With seams: also inertialize s_0 | T_1 and T_N+1 | s_L, from the recorded frames before s_0 and
    after s_L (when the composition's meta has them, state_context), so that T_1 sets off at s_0's
    recorded velocity. Without it those two seams are left as composed: one frame of s_0 has no
    velocity, and T_1's first step moved the hips at 0.41 m/s after s_0's 0.77."""
    seam_blend_frames: int = 10
    """Frames over which a seam's offset decays to zero."""
    bones: bool = True
    """Project every frame onto one skeleton (the start state's bone lengths, moving to the end
    state's when they differ)."""
    bones_keep_feet: bool = True
    """With bones: place each leg by two-bone IK onto its generated ankle (bones.project_keeping_feet)
    instead of walking down from the pelvis, which moves the feet of a reference whose performer's
    legs differ from the start state's. In the physical benchmark it cut COSMO's residual root force
    from 0.288 to 0.275 m·g on its own."""
    feet: bool = True
    """Hold planted ankles and toes still and re-solve the legs by two-bone IK."""
    foot_blend_frames: int = 4
    """Frames of smoothstep blend into and out of a foot lock."""
    clearance_m: float = 0.06
    """Least toe height at mid-swing between two locks (0: no lift)."""
    lock_speed_mps: float = 1.5
    """A low joint slower than this counts as planted for locking (generated planted feet drift:
    at 1 m/s a low toe is still a foot on the floor that slides). Faster thresholds skate less by
    the kinematic measure but hold lifting and landing feet too, which the humanoid cannot follow:
    at 4 m/s (the first default) the shipped tracker performed 2 % of the composed pieces for 2 s,
    at 1.5 m/s 10 % (benchmarks/results/cleanup_ablation.md)."""
    reference_lock_speed_mps: float = 0.5
    """On the reference pieces (recorded motion, re-styled), a low joint counts as planted only
    below this speed (lock_speed_mps on the transitions): their feet meet the floor as recorded, and
    a lifting or landing foot held there asks the humanoid for force its feet cannot give."""
    min_lock_frames: int = 3
    """Shorter runs of planted frames are not locked."""
    min_swing_s: float = 0.2
    """A foot lifted for less than this between two planted runs slid, it did not step: the two runs
    are locked as one footprint (at the reference's, where one run is a reference's) instead of a
    hop between them. Where a seam joins a transition's footprint to the next reference's a few
    centimetres away, the seam's blend drags the planted foot across, and locked as two footprints
    the foot hopped between them (a real walk's swing takes 0.35-0.45 s). 0: every gap is a step."""

    def __post_init__(self) -> None:
        for name in ("seam_blend_frames", "foot_blend_frames", "min_lock_frames"):
            if getattr(self, name) < 1:
                raise ConfigError(f"CleanupConfig.{name} must be >= 1, got {getattr(self, name)}")
        if self.min_swing_s < 0:
            raise ConfigError(f"CleanupConfig.min_swing_s must be >= 0, got {self.min_swing_s}")
        for name in ("lock_speed_mps", "reference_lock_speed_mps"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"CleanupConfig.{name} must be > 0, got {getattr(self, name)}")

    @classmethod
    def off(cls) -> CleanupConfig:
        """Nothing runs (the paper's generator)."""
        return cls(warp=False, trunk=False, smooth=False, seams=False, bones=False, feet=False)


def state_context(meta: dict) -> tuple[np.ndarray, np.ndarray] | None:
    """The recorded frames before s_0 and after s_L that a composition's meta keeps (compose), or
    None when it has none."""
    ctx = meta.get("state_context_w")
    if ctx is None:
        return None
    return np.asarray(ctx["before_s0"], dtype=np.float64), np.asarray(ctx["after_sL"], dtype=np.float64)


def inertialize_with_context(positions: np.ndarray, seams: list[int], blend_frames: int, context_w: tuple[np.ndarray, np.ndarray] | None) -> np.ndarray:
    """Every seam inertialized into the transition beside it. With `context_w` (the recorded frames
    before s_0 and after s_L) the seams s_0 | T_1 and T_N+1 | s_L are too: T_1 then continues s_0's
    recorded velocity (and T_N+1 arrives at s_L's), which one frame of s_0 alone cannot give."""
    before, after = context_w if context_w is not None else (positions[:0], positions[:0])
    padded = np.concatenate([before, positions, after])
    k = len(before)
    shifted = [s + k for s in seams]
    into_transitions = {end + k for _, end in transition_spans(seams, len(positions))}
    out = inertialize_seams(padded, shifted, blend_frames, backwards_at=into_transitions)
    return out[k : k + len(positions)]


def clean_up(positions: np.ndarray, fps: float, seams: list[int], config: CleanupConfig,
             context_w: tuple[np.ndarray, np.ndarray] | None = None,
             foot_statistics: FootLockStatistics | None = None) -> tuple[np.ndarray, dict]:
    """(T, 21, 3) composed positions -> cleaned positions and a record for the clip's meta.

    seams: the first frame of every piece after the first (frames k-1 | k meet). context_w: the
    recorded frames before s_0 and after s_L (state_context), for the seams next to them.
    foot_statistics: the foot lock's clip-wide statistics (default this composition's own); the
    ones used are in the record's "foot_statistics"."""
    out = np.asarray(positions, dtype=np.float64)
    record: dict = {"config": asdict(config), "bone_length_std_mm_before": bone_length_std_mm(out)}
    if config.warp:
        out = warp_transitions(out, seams)
    if config.trunk:
        out = interpolate_trunks(out, seams)
    if config.smooth:
        out = low_pass(out, fps, config.cutoff_hz)
    if config.seams:
        out = inertialize_with_context(out, seams, config.seam_blend_frames, context_w if config.seam_state_context else None)
    project = project_keeping_feet if config.bones_keep_feet else project_bone_lengths
    if config.bones:
        out = project(out, end_state_lengths(out))
    if config.feet:
        trusted = np.ones(len(out), dtype=bool)  # the reference pieces: every frame outside the transitions
        for first, end in transition_spans(seams, len(out)):
            trusted[first:end] = False
        stats = foot_statistics if foot_statistics is not None else foot_lock_statistics(out, trusted)
        out, locked = lock_feet(out, fps, config.foot_blend_frames, config.lock_speed_mps, config.min_lock_frames, config.clearance_m,
                                trusted=trusted, trusted_lock_speed_mps=config.reference_lock_speed_mps,
                                min_swing_s=config.min_swing_s, statistics=stats)
        record["locked_frames"] = locked
        record["foot_statistics"] = stats.to_dict()
        record["foot_statistics_source"] = "this composition" if foot_statistics is None else "given (pinned)"
    if config.smooth:
        out = low_pass(out, fps, config.cutoff_hz)
        if config.bones:  # the filter is not length-preserving: back onto the skeleton
            out = project(out, end_state_lengths(out))
    record["bone_length_std_mm_after"] = bone_length_std_mm(out)
    return out, record
