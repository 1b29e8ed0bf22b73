"""`python -m imitation.perform`: motion the simulated humanoid performed, composed by COSMO in a closed loop.

    python -m imitation.perform --start CLIP:FRAME --end CLIP:FRAME --refs 3 --seed 0 --out performed.npz

Takes every option of `python -m cosmo.generate` and the closed loop's (PerformConfig). COSMO composes
the sequence piece by piece (imitation.perform.loop): each transition is planned from the state the
humanoid actually reached, the tracker (`--tracker`, default models/performer) performs it in MuJoCo, and
a piece that falls or strays is drawn again or the humanoid backed up. The output is what the humanoid
performed (docs/DESIGN.md's clip format: its 21 canonical body origins, qpos, qvel, 30 fps; method
'<method>-performed'); the kinematic plan it followed is written beside it as OUT.plan.npz. `python -m
sim.export OUT --out OUT.bvh` takes it to BVH. The meta records each piece's deviation from the
open-loop plan (cosmo.generate's output for the same arguments and seed), the draws and backups, the
tracker, the goal error at s_L and the time taken.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosmo.data.clip import Clip, save_clip
from cosmo.data.contacts import foot_contacts
from cosmo.generate import GenerateConfig, finish, setup
from cosmo.models.features import root_xy
from cosmo.models.loaded import sha256
from imitation.errors import ImitationError
from imitation.perform.config import PerformConfig
from imitation.perform.loop import Attempt, ClosedLoop, LoopRecord, Reached
from sim import humanoid
from sim.retarget.kinematics import body_positions
from sim.retarget.velocity import clip_qvel

PLAN_SUFFIX = ".plan.npz"
"""Beside OUT.npz, the kinematic plan the humanoid followed: OUT.plan.npz."""


class PerformError(ImitationError):
    """The closed loop could not perform even the first piece."""


@dataclass(frozen=True)
class Performed:
    """What `perform` made."""

    clip: Clip
    """The performed motion (module docstring)."""
    plan: Clip
    """The closed-loop kinematic plan the tracker followed (positions, its retargeted qpos)."""
    open_loop: Clip
    """cosmo.generate's output for the same arguments and seed."""

    @property
    def whole(self) -> bool:
        return bool(self.clip.meta["performed"]["whole"])


def plan_path(out: Path) -> Path:
    """Where the plan of output `out` (.npz) goes."""
    out = Path(out)
    return out.with_name(out.name[: -len(".npz")] + PLAN_SUFFIX) if out.name.endswith(".npz") else out.with_name(out.name + PLAN_SUFFIX)


def deviation(performed_w: np.ndarray, plan_w: np.ndarray) -> dict:
    """Performed frames (T, 21, 3, on the composition's skeleton) against the open-loop plan's: root-relative
    MPJPE and the pelvis' ground distance, mean over the frames (mm)."""
    rel_p = performed_w - performed_w[:, :1]
    rel_k = plan_w - plan_w[:, :1]
    return {
        "root_relative_mpjpe_mm": float(np.linalg.norm(rel_p - rel_k, axis=-1).mean() * 1000),
        "root_path_mm": float(np.linalg.norm(root_xy(performed_w) - root_xy(plan_w), axis=-1).mean() * 1000),
    }


def performed_meta(loop: ClosedLoop, reached: Reached, accepted: list[Attempt], whole: bool, config: PerformConfig, seconds: float) -> dict:
    """The `performed` record of the output's meta."""
    record: LoopRecord = loop.record
    length = len(loop.open_loop_w)
    pieces, start = [], 0
    for k, attempt in enumerate(accepted):
        end = loop.ends[k]
        frames = slice(start, end + 1)
        pieces.append({"piece": k, "frames": [start, end], "draws": attempt.draws, "max_distance_m": attempt.max_distance_m,
                       **deviation(reached.on_skeleton_w[frames], loop.open_loop_w[frames])})
        start = end + 1
    tracker = Path(config.tracker)
    return {
        "whole": whole,
        "frames_requested": length,
        "frames_performed": int(reached.frame + 1),
        "tracker": {"run": str(tracker), "sha256": sha256(tracker / "final_model.zip")},
        "config": {k: str(v) if isinstance(v, Path) else v for k, v in vars(config).items()},
        "goal_error": accepted[-1].goal if whole else None,
        "plan_deviation": {**deviation(reached.on_skeleton_w, loop.open_loop_w[: reached.frame + 1]), "pieces": pieces},
        "attempts": record.attempts,
        "redraws": record.redraws,
        "backups": record.backups,
        "frames_redrawn_share": float(sum(p["frames"][1] - p["frames"][0] + 1 for p in pieces if p["draws"] > 1) / length),
        "frames_backed_up_share": float(record.frames_backed_up / length),
        "history": record.pieces,
        "seconds": seconds,
    }


def perform(args: GenerateConfig, config: PerformConfig) -> Performed:
    """Compose and perform one request (module docstring)."""
    from imitation.evaluate import load_policy

    t0 = time.perf_counter()
    policy = load_policy(Path(config.tracker))
    s = setup(args)
    composer = s.composer()
    rng = np.random.default_rng(s.args.seed)
    plan = composer.draw(rng)
    composition = composer.realize(plan)
    open_w, open_meta = finish(composition.positions, s.meta(composition.meta, t0), s.args, s.start, composition.positions[-1])
    open_loop = Clip(open_w.astype(np.float32), 30.0, s.args.method, open_meta, contacts=foot_contacts(open_w, 30.0))
    open_w = open_w.astype(np.float32).astype(np.float64)  # as the clip file holds it

    loop = ClosedLoop(s, policy, config, open_w, open_meta, composition.meta["seams"])
    reached, accepted, whole = loop.run(plan, rng)
    if not accepted:
        first = [p for p in loop.record.pieces if p["piece"] == 0][-1]["draws"]
        raise PerformError(f"the tracker {config.tracker} performed no draw of the first piece ({len(first)} draws: "
                           f"{[d['why'] for d in first]}); nothing was written")
    meta = {**open_meta, "performed": performed_meta(loop, reached, accepted, whole, config, time.perf_counter() - t0)}
    model = humanoid.load_model(scene=True)
    positions = body_positions(model, reached.qpos)
    clip = Clip(positions.astype(np.float32), 30.0, f"{s.args.method}-performed", meta, qpos=reached.qpos,
                qvel=clip_qvel(model, reached.qpos, 30.0), contacts=foot_contacts(positions, 30.0))
    planned = loop.pinned.clip(reached.reference_w, {**open_meta, "role": "the closed-loop plan imitation.perform followed"}, s.args.method)
    planned = Clip(planned.positions, planned.fps, planned.method, planned.meta, qpos=reached.reference_qpos,
                   qvel=reached.reference_qvel, contacts=planned.contacts)
    return Performed(clip, planned, open_loop)


def write(performed: Performed, out: Path) -> tuple[Path, Path]:
    """The performed clip at `out` and its plan beside it (each written atomically, the plan first)."""
    plan = save_clip(plan_path(out), performed.plan)
    return save_clip(out, performed.clip), plan
