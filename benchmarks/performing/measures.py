"""What the performed-motion benchmark measures on each clip, cached beside it.

- the independent verdict: models/judge (it took no part in making anything) rolled out from frame 0,
  once from the exact state and `perturbed` times from states whose hinge velocities are perturbed by
  0.02 rad/s (seeds 1..perturbed), each time whether it reaches the clip's last frame;
- root force (sim.metrics: mean |residual root force| / body weight, the clip retargeted when it has no
  qpos of its own), foot skate (mm/frame, on the joints), mean jerk over every frame and the seam jerk at
  the composition's junctions (benchmarks.lib.generation_metrics: mm/frame^3; the same statistic for
  every row, mocap at the junction frames of the default layout).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from benchmarks.lib.generation_metrics import jerk_mm, junctions_of, seam_jerk
from benchmarks.plausibility.stages import digest
from cosmo.data.atomic import atomic_path
from cosmo.data.clip import Clip
from imitation.clip_source import ensure_retargeted


class Judge:
    """models/judge loaded once: exact and perturbed rollouts from frame 0."""

    def __init__(self, run: Path, perturbed: int, noise_radps: float = 0.02):
        from imitation.evaluate import load_policy

        self.run, self.perturbed, self.noise_radps = Path(run), perturbed, noise_radps
        self.policy = load_policy(self.run)
        self.exact = self.policy.train_config.env.for_evaluation()
        self.noisy = self.policy.train_config.env.for_evaluation(start_velocity_noise_radps=noise_radps)
        self.key = digest(self.run / "final_model.zip", perturbed, noise_radps)

    def rollouts(self, clip: Clip) -> dict:
        """{frames, exact: frames tracked, exact_whole, perturbed: [frames tracked], perturbed_whole: share}."""
        from imitation.env import TrackingEnv
        from imitation.judge import frames_from_zero

        clip = ensure_retargeted(clip)
        out: dict = {}
        for name, config, seeds in (("exact", self.exact, [0]), ("perturbed", self.noisy, list(range(1, self.perturbed + 1)))):
            if not seeds:
                out[name] = []
                continue
            env = TrackingEnv(clip=clip, config=config)
            try:
                self.policy.require_fits(env)
                last = env.reference.n_frames - 1
                out[name] = [frames_from_zero(env, self.policy, last, seed)[0] for seed in seeds]
            finally:
                env.close()
        out["frames"] = clip.n_frames - 1
        out["exact_whole"] = out["exact"][0] >= out["frames"]
        out["exact"] = out["exact"][0]
        out["perturbed_whole"] = float(np.mean([f >= out["frames"] for f in out["perturbed"]])) if out["perturbed"] else None
        return out


def kinematic_measures(clip: Clip) -> dict:
    """Root force, foot skate, jerk and seam jerk of one clip (module docstring)."""
    from sim.metrics.report import MetricsConfig, clip_metrics

    m = clip_metrics(ensure_retargeted(clip), MetricsConfig(limit_demand=False))
    positions = np.asarray(clip.positions, np.float64)
    return {
        "root_force_ratio": m["humanoid"]["root_force_ratio"],
        "skate_mm_per_frame": m["joints"]["skate_mm_per_frame"],
        "jerk_mm": float(jerk_mm(positions).mean()),
        "seam_jerk_mm": seam_jerk(positions, junctions_of(clip.meta, clip.n_frames)),
    }


def measured(clip: Clip, clip_path: Path, judge: Judge) -> dict:
    """The clip's measures, from the cache beside `clip_path` or made now (written atomically)."""
    path = clip_path.with_name(f"{clip_path.stem}.measures-{judge.key}.json")
    if path.is_file():
        return json.loads(path.read_text())
    record = {"judge": judge.rollouts(clip), **kinematic_measures(clip)}
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(record, indent=1, default=float) + "\n")
    return record
