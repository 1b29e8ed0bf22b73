"""PerformConfig: how imitation.perform's closed loop performs a composition (each field an option)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from imitation.errors import ImitationConfigError


@dataclass(frozen=True)
class PerformConfig:
    """How the closed loop performs each piece and when it draws one again (`python -m imitation.perform` options)."""

    tracker: Path = Path("models/performer")
    """The tracking policy's run folder that performs the motion (python -m imitation.train's). Default: the shipped
    performer, the general tracker's stage 3 (models/README.md), which performs generated motion further than the
    later stage the judge of real motion (models/tracker) is."""
    candidates: int = 8
    """The most draws of each piece (its reference's window, sideways jitter and style donor), each time it is drawn;
    the first is the open-loop plan's own."""
    backtracks: int = 3
    """How many times in all an accepted piece may be given up, and the humanoid backed up to the simulated state it
    started from, because no draw of the next piece is performed (the last piece, the transition into s_L, has no draw
    of its own). 0: never."""
    replan_every_frames: int = 5
    """Within a transition, fill its remaining frames again from the state the humanoid reached every this many
    frames (a receding horizon), so that a lag or a sway it cannot follow does not add up; 0: each transition is
    filled once, from the state reached at the end of the piece before."""
    follow_lag: float = 1.0
    """At each replan point the reference ahead moves by this share of how far the humanoid has fallen behind or
    aside of it (0: the plan stays where it was; 1: it follows the humanoid, and the transition into s_L makes up
    the rest)."""
    blend_frames: int = 10
    """A transition filled again leaves the state reached without a jump: the offset of its first frame is faded
    out over this many frames (imitation.perform.skeleton.blended_fill)."""
    cleanup_off: tuple[str, ...] = ("warp",)
    """Clean-up parts (cosmo.generate's --no-cleanup names) the closed-loop reference goes without, with the
    improved variant. 'warp' re-times each transition to meet its neighbours; in the loop a transition already
    leaves the state reached, and warping it again moves the frames after the splice away from it
    (experiments/results/closed_loop.md)."""
    termination_distance_m: float | None = None
    """The tracking env's early-termination distance to the reference (m) while the loop performs; None: the
    tracker's own (its training config's, 0.5 m by default). In the loop the reference ahead is planned again from
    the humanoid's state, so a wider bound lets it catch up with a reference it fell behind of; a fall still ends
    the piece (a non-foot geom on the floor)."""
    max_deviation_m: float = 0.45
    """A piece fails when the humanoid's mean body distance to the reference it follows exceeds this (m) on any frame
    (beyond the termination distance the env has ended the episode already)."""
    goal_root_m: float = 0.3
    """The last piece fails when the performed last frame's pelvis ends farther than this from s_L's (m, ground plane)."""
    goal_heading_deg: float = 15.0
    """... or its heading more than this from s_L's (degrees)."""

    def __post_init__(self) -> None:
        if self.candidates < 1:
            raise ImitationConfigError(f"--candidates must be >= 1, got {self.candidates}")
        if self.backtracks < 0:
            raise ImitationConfigError(f"--backtracks must be >= 0, got {self.backtracks}")
        from cosmo.generate import CLEANUP_PARTS

        unknown = sorted(set(self.cleanup_off) - set(CLEANUP_PARTS))
        if unknown:
            raise ImitationConfigError(f"--cleanup-off: unknown clean-up part(s) {unknown}; valid: {list(CLEANUP_PARTS)}")
        if not 0.0 <= self.follow_lag <= 1.0:
            raise ImitationConfigError(f"--follow-lag must be in [0, 1], got {self.follow_lag}")
        if self.blend_frames < 1:
            raise ImitationConfigError(f"--blend-frames must be >= 1, got {self.blend_frames}")
        if self.replan_every_frames < 0:
            raise ImitationConfigError(f"--replan-every-frames must be >= 0 (0: never), got {self.replan_every_frames}")
        if self.termination_distance_m is not None and not self.termination_distance_m > 0:
            raise ImitationConfigError(f"--termination-distance-m must be > 0, got {self.termination_distance_m}")
        for name in ("max_deviation_m", "goal_root_m", "goal_heading_deg"):
            if not getattr(self, name) > 0:
                raise ImitationConfigError(f"--{name.replace('_', '-')} must be > 0, got {getattr(self, name)}")
