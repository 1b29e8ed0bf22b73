"""The clip-wide statistics a physics-checked composition fixes at its first verdict.

imitation.generate (the physics-checked generation) accepts a composition reference by reference: a draw of R_k is
kept when the tracker performs the clip up to R_k's end, and R_k+1 is then drawn again until the
clip passes further. That only judges what it keeps if drawing R_k+1 again leaves the accepted
frames as they were. The composition's layout does (cosmo.compose keeps accepted spans), but four
later stages read statistics over the whole clip, and each moved the accepted frames:
  * the clean-up's foot lock: each foot joint's planted height and the ankle's range
    (cosmo.cleanup.foot_lock.FootLockStatistics): 2-19 cm on the demo's pair;
  * the foot-contact labels: each foot joint's planted height (cosmo.data.contacts.planted_heights);
  * the retargeting: scale, degenerate joints and the flat-foot pitch (sim.retarget.statistics):
    up to 0.08 rad of qpos on frames the new draw never touched.
`PinnedStatistics.of` takes them from the first composition the check judges; every later
verdict and the output use them, and the output clip carries the retargeting's in its meta, so
that `sim.retarget`, `imitation.train --clip` and `imitation.evaluate` retarget it as it was judged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosmo.cleanup.foot_lock import FootLockStatistics
from cosmo.data.clip import Clip
from cosmo.data.contacts import foot_contacts, planted_heights
from sim.retarget.config import RetargetConfig
from sim.retarget.statistics import PINNED_KEY, ClipStatistics, clip_statistics

FPS = 30.0


@dataclass(frozen=True)
class PinnedStatistics:
    """The statistics every verdict of one physics-checked generation and its output are made with."""

    foot_lock: FootLockStatistics | None
    """The clean-up's foot lock's (None when the variant's clean-up has no foot lock)."""
    contacts_planted_z: np.ndarray
    """(2, 2) the contact labels' planted heights (m; cosmo.data.contacts.planted_heights)."""
    retarget: ClipStatistics
    """The retargeting's, with the default RetargetConfig (the one the tracking env retargets with)."""

    @classmethod
    def of(cls, positions: np.ndarray, cleanup_record: dict | None) -> PinnedStatistics:
        """The statistics of a cleaned-up composition `positions` (T, 21, 3), the foot lock's from
        its clean-up record (clean_up's; None for a variant without clean-up)."""
        from sim import humanoid
        from sim.retarget.kinematics import rest_body_positions

        pos = np.asarray(positions, dtype=np.float32).astype(np.float64)  # as the clip file holds them
        feet = None if cleanup_record is None or "foot_statistics" not in cleanup_record else cleanup_record["foot_statistics"]
        rest_w = rest_body_positions(humanoid.load_model())
        return cls(
            foot_lock=None if feet is None else FootLockStatistics.from_dict(feet),
            contacts_planted_z=planted_heights(pos),
            retarget=clip_statistics(pos, rest_w, RetargetConfig()),
        )

    def to_dict(self) -> dict:
        return {
            "foot_lock": None if self.foot_lock is None else self.foot_lock.to_dict(),
            "contacts_planted_z": self.contacts_planted_z.tolist(),
            "retarget": self.retarget.to_dict(),
        }

    def clip(self, positions: np.ndarray, meta: dict, method: str) -> Clip:
        """The clip of cleaned-up `positions`: contacts labelled from the pinned planted heights,
        and the retargeting's statistics pinned in its meta (sim.retarget.statistics)."""
        pos = np.asarray(positions, dtype=np.float32)
        contacts = foot_contacts(pos.astype(np.float64), FPS, planted_z=self.contacts_planted_z)
        return Clip(pos, FPS, method, {**meta, PINNED_KEY: self.retarget.to_dict()}, contacts=contacts)
