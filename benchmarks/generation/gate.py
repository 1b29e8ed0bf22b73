"""The plausibility gate that diversity is counted behind, and diversity over the samples that pass.

The paper's diversity (the std of every root-relative joint coordinate) and APD reward any
variation, broken bodies and drift included. Every sample is first judged, with bounds taken from
real motion of the same run:

  * bone-length std <= 5 mm (a body that keeps its bones),
  * foot skate <= 1.3x real motion's mean and penetration <= 5 mm (feet that stay on the ground),

and diversity is measured over the samples that pass only, root-relative (each frame in its own
ground frame, so drift does not count).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from benchmarks.lib.generation_metrics import root_relative
from cosmo.cleanup.bones import bone_length_std_mm
from sim.metrics.kinematic import joint_metrics

BONE_STD_MAX_MM = 5.0
SKATE_FACTOR = 1.3
PENETRATION_MAX_MM = 5.0


def plausibility(positions: np.ndarray, fps: float = 30.0) -> dict[str, float]:
    """Bone-length std, foot skate and penetration of one (T, 21, 3) sequence."""
    m = joint_metrics(positions, fps)
    return {"bone_std_mm": bone_length_std_mm(positions), "skate_mm_per_frame": m["skate_mm_per_frame"], "penetration_mm": m["penetration_mm"]}


@dataclass(frozen=True)
class Gate:
    """Per-sample bounds of plausible motion."""

    skate_max_mm_per_frame: float
    """SKATE_FACTOR x the mean foot skate of the real motion the gate was made from."""
    bone_std_max_mm: float = BONE_STD_MAX_MM
    penetration_max_mm: float = PENETRATION_MAX_MM

    @classmethod
    def from_real(cls, real: list[np.ndarray]) -> Gate:
        if not real:
            raise ValueError("the plausibility gate needs real motion to take its skate bound from; got no clips")
        return cls(SKATE_FACTOR * float(np.mean([plausibility(p)["skate_mm_per_frame"] for p in real])))

    def passes(self, p: dict[str, float]) -> bool:
        return p["bone_std_mm"] <= self.bone_std_max_mm and p["skate_mm_per_frame"] <= self.skate_max_mm_per_frame and p["penetration_mm"] <= self.penetration_max_mm

    def as_dict(self) -> dict[str, float]:
        return {"bone_std_max_mm": self.bone_std_max_mm, "skate_max_mm_per_frame": self.skate_max_mm_per_frame, "penetration_max_mm": self.penetration_max_mm}


def apd_root_relative(seqs: list[np.ndarray]) -> float | None:
    """Mean pairwise joint distance between root-relative sequences (m); None for fewer than two."""
    if len(seqs) < 2:
        return None
    rel = [root_relative(s) for s in seqs]
    d = [np.linalg.norm(rel[i] - rel[j], axis=-1).mean() for i in range(len(rel)) for j in range(i + 1, len(rel))]
    return float(np.mean(d))


def gated_diversity(samples_by_pair: list[list[np.ndarray]], gate: Gate) -> dict:
    """Diversity of the plausible samples: `samples_by_pair` holds the K samples of each (s_0, s_L) pair.
    The std pools every plausible sample (root-relative); APD is within a pair, over pairs with at
    least two plausible samples. None where nothing (or too little) passes."""
    judged, kept, apds = [], [], []
    for seqs in samples_by_pair:
        checks = [plausibility(s) for s in seqs]
        ok = [s for s, c in zip(seqs, checks) if gate.passes(c)]
        judged += checks
        kept += ok
        a = apd_root_relative(ok)
        if a is not None:
            apds.append(a)
    if not judged:
        raise ValueError("gated_diversity got no samples")
    pooled = np.concatenate([root_relative(s) for s in kept]) if kept else None
    return {
        "samples": len(judged),
        "plausible_fraction": len(kept) / len(judged),
        "mean_bone_std_mm": float(np.mean([c["bone_std_mm"] for c in judged])),
        "mean_skate_mm_per_frame": float(np.mean([c["skate_mm_per_frame"] for c in judged])),
        "diversity_std_plausible_cm": None if pooled is None else float(pooled.reshape(len(pooled), -1).std(axis=0).mean() * 100),
        "apd_root_relative_plausible_cm": float(np.mean(apds) * 100) if apds else None,
        "pairs_with_two_plausible": len(apds),
    }
