"""The closed loop: COSMO's composition performed piece by piece, each planned from the state reached.

Pieces: piece k < N is the transition T_k+1 and the reference R_k+1; piece N the transition T_N+1 and
s_L. For piece k, from the simulated state at frame c (its first frame's predecessor; c = 0 for the
first: the humanoid posed at s_0):
  1. compose (cosmo.compose.Composer.realize) with every transition after an accepted piece filled from
     the frames the humanoid performed (put back on the composition's skeleton:
     imitation.perform.skeleton) rather than from the plan's own;
  2. put what was performed in place of frames 0..c, clean up as the variant does with the statistics of
     the open-loop plan (imitation.pinned) and keep frames 0..c of the reference already followed;
  3. retarget, and roll the tracker out deterministically from the saved simulated state at frame c
     (imitation.env.TrackingEnv.physics_state) to the piece's last frame;
  4. within the transition, every PerformConfig.replan_every_frames (a receding horizon): fill its remaining
     frames again from the last frames performed (the network's first frame blended onto them:
     imitation.perform.skeleton.blended_fill), the reference after it moved by how far the humanoid has
     fallen behind or aside of the plan (Reached.shift_xy; the transition into s_L makes it up), and go on
     from step 2.
The piece fails on an early termination, a mean body distance to its reference beyond
PerformConfig.max_deviation_m, or (the last piece) s_L missed beyond the goal bounds; it is then drawn
again (its reference's window, jitter and style donor: Composer.redraw), up to PerformConfig.candidates
times; when none passes, the piece before is given up (the humanoid backed up to that piece's start)
and drawn again, up to PerformConfig.backtracks times in all. Every piece is COSMO's own; nothing else
fills in.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from cosmo.compose import Composer, Plan
from cosmo.generate import Setup, finish, resolve_variant
from cosmo.models.features import heading_angle, root_xy, wrap_angle
from cosmo.models.transition import CONTEXT
from imitation.clip_source import ensure_retargeted
from imitation.env import TrackingEnv
from imitation.perform.config import PerformConfig
from imitation.perform.skeleton import blended_fill, onto_reference
from imitation.pinned import PinnedStatistics


@dataclass
class Reached:
    """The loop's state after its accepted pieces: what was performed up to frame `frame`."""

    frame: int
    """The last frame performed."""
    physics_state: np.ndarray | None
    """The simulated state at `frame` (TrackingEnv.physics_state); None before the first piece."""
    qpos: np.ndarray
    """(frame + 1, nq) performed."""
    qvel: np.ndarray
    """(frame + 1, nv) performed."""
    body_pos_w: np.ndarray
    """(frame + 1, 21, 3) the humanoid's canonical body origins (the retargeting's frame, m)."""
    on_skeleton_w: np.ndarray
    """(frame + 1, 21, 3) those put back on the composition's skeleton and frame (m)."""
    reference_w: np.ndarray
    """(frame + 1, 21, 3) the kinematic reference followed (the closed-loop plan)."""
    reference_qpos: np.ndarray
    """(frame + 1, nq) its retargeting."""
    reference_qvel: np.ndarray
    """(frame + 1, nv) its retargeting's qvel."""
    contexts: dict[int, np.ndarray]
    """{gap: (5, 21, 3)} the performed context each transition after an accepted piece was filled from."""
    plan: Plan
    """The draws, with the accepted references kept in place."""
    shift_xy: np.ndarray = field(default_factory=lambda: np.zeros(2))
    """(2,) how far (m, ground plane) the humanoid has fallen behind or aside of the plan, summed over the replan
    points so far: the references still to come are placed that much further (the transition into s_L makes it
    up)."""

    @classmethod
    def before_the_first_piece(cls, plan: Plan) -> Reached:
        """The loop's state before anything is performed (frame 0 is posed by the first piece's reset)."""
        empty = np.empty((0, 0))
        frames = np.empty((0, 21, 3))
        return cls(0, None, empty, empty, frames, frames, frames, empty, empty, {}, plan)


@dataclass
class Attempt:
    """One draw of one piece, rolled out."""

    passed: bool
    frames_performed: int
    """The last frame reached without early termination or excess deviation."""
    why: str
    """'' when passed; else 'distance', 'ground_contact', 'unstable', 'deviation' or 'goal'."""
    reached: Reached | None = None
    """The loop's state after this piece, when passed."""
    goal: dict | None = None
    """The last piece's goal error: root_m, heading_deg."""
    max_distance_m: float = 0.0
    """The largest mean body distance to the reference over the piece (m)."""
    draws: int = 1
    """How many draws of the piece were tried on this visit, this one included (ClosedLoop.run)."""


@dataclass
class LoopRecord:
    """What the loop did, for the output's meta."""

    pieces: list[dict] = field(default_factory=list)
    attempts: int = 0
    redraws: int = 0
    backups: int = 0
    frames_backed_up: int = 0
    """Frames performed, then given up by a backup."""


class ClosedLoop:
    """Performs one Setup's composition with a tracker (module docstring)."""

    def __init__(self, setup: Setup, policy, config: PerformConfig, open_loop_w: np.ndarray, open_loop_meta: dict, seams: list[int]):
        self.setup, self.policy, self.config = setup, policy, config
        self.composer: Composer = setup.composer()
        improved = resolve_variant(setup.args.method, setup.args.variant) == "improved"
        off = tuple(sorted(set(setup.args.no_cleanup) | set(config.cleanup_off))) if improved else ()
        self.args = replace(setup.args, no_cleanup=off)
        """The request with the clean-up parts the closed-loop reference goes without (PerformConfig.cleanup_off)."""
        self.env_config = policy.train_config.env.for_evaluation()
        if config.termination_distance_m is not None:
            self.env_config = replace(self.env_config, termination_distance_m=config.termination_distance_m)
        self.open_loop_w = open_loop_w
        self.pinned = PinnedStatistics.of(open_loop_w, open_loop_meta.get("cleanup"))
        self.n_refs = setup.cfg.refs
        self.ends = self.piece_ends(seams, len(open_loop_w))
        """The last frame of each piece (the layout's lengths do not change with the draws)."""
        self.record = LoopRecord()

    # ------------------------------------------------------------ pieces
    def piece_ends(self, seams: list[int], length: int) -> list[int]:
        """The last frame of each piece: R_k+1's last for k < N, the clip's last for piece N."""
        return [seams[2 * k + 2] - 1 for k in range(self.n_refs)] + [length - 1]

    def reference(self, raw_w: np.ndarray, composition_meta: dict, reached: Reached) -> tuple[np.ndarray, dict]:
        """The closed-loop kinematic reference after `reached` (step 2): the raw composition `raw_w` (L, 21, 3)
        with what was performed in place of frames 0..reached.frame, cleaned up, and the reference already
        followed kept on those frames: (positions (L, 21, 3), the cleaned-up meta)."""
        positions = raw_w.copy()
        c = reached.frame
        if reached.physics_state is not None:
            positions[: c + 1] = reached.on_skeleton_w
        cleaned, meta = finish(positions, composition_meta, self.args, self.setup.start, positions[-1], self.pinned.foot_lock)
        if reached.physics_state is not None:
            cleaned = np.concatenate([reached.reference_w, cleaned[c + 1 :]])
        return cleaned, meta

    def replan_points(self, k: int, seams: list[int], start: int) -> tuple[list[int], int]:
        """(The frames after `start` at which gap k's transition is filled again from the state reached, the
        gap's last frame): every PerformConfig.replan_every_frames, while at least that many frames are left."""
        every = self.config.replan_every_frames
        last = seams[2 * k + 1] - 1 if k < self.n_refs else len(self.open_loop_w) - 2
        if every == 0 or isinstance(self.setup.transition, str):  # copy-paste fills with recorded frames
            return [], last
        first = max(start + every, CONTEXT - 1)  # a context of CONTEXT performed frames
        return list(range(first, last - every + 1, every)), last

    def attempt(self, plan: Plan, reached: Reached, k: int) -> Attempt:
        """Piece k of `plan` from `reached` (steps 1-3), its transition filled again from the state reached at
        each replan point."""
        self.record.attempts += 1
        composition = self.composer.realize(plan, reached.contexts)
        raw, seams = composition.positions.copy(), composition.meta["seams"]
        points, gap_last = self.replan_points(k, seams, reached.frame)
        end, worst, current, shift = self.ends[k], 0.0, reached, reached.shift_xy.copy()
        ahead = slice(gap_last + 1, end + 1) if k < self.n_refs else slice(0, 0)  # R_k+1, placed after the humanoid
        raw[ahead, :, :2] += shift
        positions = None
        for a, b in zip([reached.frame, *points], [*points, end]):
            if a != reached.frame or reached.physics_state is not None:
                if a != reached.frame:
                    lag = self.config.follow_lag * (current.on_skeleton_w[a, 0, :2] - positions[a, 0, :2])
                    if k < self.n_refs:
                        shift += lag
                        raw[ahead, :, :2] += lag
                after = raw[gap_last + 1 : gap_last + 1 + CONTEXT] if k < self.n_refs else self.setup.end.context_w
                context = current.on_skeleton_w[a - CONTEXT + 1 : a + 1]
                fill = self.setup.transition.fill(context, after, gap_last - a)
                raw[a + 1 : gap_last + 1] = blended_fill(fill, context, self.config.blend_frames)
            positions, meta = self.reference(raw, composition.meta, current)
            current, why, frame, worst = self.roll(positions, meta, current, b, worst)
            if why:
                return Attempt(False, frame, why, max_distance_m=worst)
        new = replace(current, contexts=dict(reached.contexts), plan=plan, shift_xy=shift)
        goal = None
        if k == self.n_refs:
            goal = self.goal_error(new.on_skeleton_w[-1])
            if goal["root_m"] > self.config.goal_root_m or goal["heading_deg"] > self.config.goal_heading_deg:
                return Attempt(False, end, "goal", goal=goal, max_distance_m=worst)
        else:
            new.contexts[k + 1] = new.on_skeleton_w[-CONTEXT:]
            spans, frames = self.composer.layout(plan)
            new.plan = replace(plan, kept=tuple(zip(spans[: k + 1], frames[: k + 1])))
        return Attempt(True, end, "", new, goal, worst)

    def roll(self, positions: np.ndarray, meta: dict, reached: Reached, end: int, worst: float) -> tuple[Reached, str, int, float]:
        """Retarget the reference `positions` and roll the tracker out from `reached` to frame `end` (step 3):
        (the state reached, '' or why it failed, the last frame reached, the largest mean body distance)."""
        clip = ensure_retargeted(self.pinned.clip(positions, meta, self.setup.args.method))
        c = reached.frame
        first = reached.physics_state is None
        env = TrackingEnv(clip=clip, config=self.env_config)
        try:
            self.policy.require_fits(env)
            obs, _ = env.reset(options={"start_frame": c} if first else {"start_frame": c, "physics_state": reached.physics_state})
            qpos, qvel, body = ([env.data.qpos.copy()], [env.data.qvel.copy()], [env.body_positions_w()]) if first else ([], [], [])
            ref_body = [env.reference.pos_w[c]] if first else []
            frame = c
            while frame < end:
                obs, _, terminated, truncated, info = env.step(self.policy.act(obs))
                worst = max(worst, float(info["mean_body_distance_m"]))
                if terminated:
                    return reached, info["tracking"]["termination"], frame, worst
                if worst > self.config.max_deviation_m:
                    return reached, "deviation", frame, worst
                frame = int(info["frame"])
                qpos.append(env.data.qpos.copy())
                qvel.append(env.data.qvel.copy())
                body.append(env.body_positions_w())
                ref_body.append(env.reference.pos_w[frame])
                if truncated:
                    break
            state = env.physics_state()
        finally:
            env.close()
        body = np.asarray(body)
        done = slice(c, end + 1) if first else slice(c + 1, end + 1)
        on_skeleton = onto_reference(positions[done], body, np.asarray(ref_body), self.pinned.retarget.scale)

        def grown(before: np.ndarray, new: list | np.ndarray) -> np.ndarray:
            return np.asarray(new) if first else np.concatenate([before, new])

        return Reached(
            frame=end,
            physics_state=state,
            qpos=grown(reached.qpos, qpos),
            qvel=grown(reached.qvel, qvel),
            body_pos_w=grown(reached.body_pos_w, body),
            on_skeleton_w=grown(reached.on_skeleton_w, on_skeleton),
            reference_w=positions[: end + 1],
            reference_qpos=clip.qpos[: end + 1],
            reference_qvel=clip.qvel[: end + 1],
            contexts=reached.contexts,
            plan=reached.plan,
        ), "", end, worst

    def goal_error(self, last_w: np.ndarray) -> dict:
        """The performed last frame (21, 3, on the composition's skeleton) against s_L: pelvis ground distance
        (m) and heading difference (degrees)."""
        s_l = self.setup.end.state
        return {
            "root_m": float(np.linalg.norm(root_xy(last_w) - root_xy(s_l))),
            "heading_deg": float(np.degrees(abs(wrap_angle(heading_angle(last_w) - heading_angle(s_l))))),
        }

    # ------------------------------------------------------------ the loop
    def run(self, plan: Plan, rng: np.random.Generator) -> tuple[Reached, list[Attempt], bool]:
        """Perform every piece (module docstring): (the state reached where the loop ended, the accepted
        attempts that led there in piece order, whether every piece was performed)."""
        stack: list[Reached] = [Reached.before_the_first_piece(plan)]  # stack[k]: the state before piece k
        accepted: list[Attempt] = []
        visits = [0] * (self.n_refs + 1)
        backtracks = self.config.backtracks
        k = 0
        while k <= self.n_refs:
            base = stack[k]
            tries: list[dict] = []
            passed = None
            draws = 1 if k == self.n_refs else self.config.candidates
            for c in range(draws):
                plain = c == 0 and visits[k] == 0
                candidate = base.plan if plain or k == self.n_refs else self.composer.redraw(base.plan, k, rng)
                if not plain and k < self.n_refs:
                    self.record.redraws += 1
                result = self.attempt(candidate, base, k)
                tries.append({"frames_performed": result.frames_performed, "why": result.why, "max_distance_m": round(result.max_distance_m, 4),
                              **({"goal": result.goal} if result.goal else {})})
                if result.passed:
                    passed = replace(result, draws=len(tries))
                    break
            visits[k] += 1
            self.record.pieces.append({"piece": k, "from_frame": base.frame, "draws": tries, "passed": passed is not None})
            if passed is not None:
                stack[k + 1 :] = [passed.reached]
                accepted[k:] = [passed]
                k += 1
                continue
            if k > 0 and backtracks > 0:
                backtracks -= 1
                self.record.backups += 1
                self.record.frames_backed_up += stack[k].frame - stack[k - 1].frame
                self.record.pieces[-1]["backup"] = True
                del stack[k:]
                del accepted[k - 1 :]
                k -= 1
                continue
            return stack[-1], accepted, False
        return stack[-1], accepted, True
