"""Per-frame inverse kinematics with mink: body origins onto target points.

Each iteration solves one QP (a Gauss-Newton step of the weighted least squares)
    min_dq  sum_b w_b^2 |p_b(q) + J_b dq - target_b|^2 + c^2 |q + dq - q_home|^2_hinges + damping |dq|^2
    s.t.    gain * (q_min - q) <= dq <= gain * (q_max - q)        (mink.ConfigurationLimit)
and integrates q <- q (+) dq. Two backends minimise exactly that objective:
  * "fast": `BodyPositionsTask`, one stacked 63-row mink task (21 mj_jacBody calls), plus
    mink.PostureTask; the joint ranges of mink.ConfigurationLimit go to DAQP as simple bounds.
  * "mink": one mink.FrameTask per body (orientation cost 0; its target orientation follows the
    body so that the error is the plain position error) and mink.build_ik / qpsolvers, with the
    limits as general inequality rows.

Convergence (per frame): stop when no body origin moved more than `tol_step_m` (0.1 mm) in the
last iteration, or when every body origin is within `tol_error_m` (1 mm) of its target, or after
`max_iters` iterations (`first_frame_max_iters` on the first frame, which starts from home).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import daqp
import mink
import mujoco
import numpy as np
import qpsolvers

from sim import humanoid
from sim.humanoid import CANONICAL_PARENTS
from sim.retarget.config import RetargetConfig
from sim.retarget.errors import RetargetError

_INF = 1e30


class BodyPositionsTask(mink.Task):
    """Origins of several bodies onto world target points: one stacked (3B,) position task.

    Error e = p_b(q) - target_b (world frame), Jacobian = mj_jacBody's translational rows, so
    the QP term is sum_b w_b^2 |e_b + J_b dq|^2 (mink's task convention, gain 1).
    """

    def __init__(self, model: mujoco.MjModel, body_ids: np.ndarray, weights: np.ndarray):
        weights = np.asarray(weights, dtype=np.float64)
        if weights.shape != (len(body_ids),):
            raise RetargetError(f"need one weight per body: {len(body_ids)} bodies, {weights.shape} weights")
        super().__init__(cost=np.repeat(weights, 3), gain=1.0, lm_damping=0.0)
        self.k = 3 * len(body_ids)
        self.body_ids = np.asarray(body_ids, dtype=np.int64)
        self.target_w: np.ndarray | None = None
        self._jac = np.zeros((self.k, model.nv))

    def set_target(self, target_w: np.ndarray) -> None:
        """Target points (B, 3), world frame, metres."""
        target_w = np.asarray(target_w, dtype=np.float64)
        if target_w.shape != (len(self.body_ids), 3):
            raise RetargetError(f"targets must be ({len(self.body_ids)}, 3), got {target_w.shape}")
        self.target_w = target_w

    def compute_error(self, configuration: mink.Configuration) -> np.ndarray:
        if self.target_w is None:
            raise mink.TargetNotSet(self.__class__.__name__)
        return (configuration.data.xpos[self.body_ids] - self.target_w).ravel()

    def compute_jacobian(self, configuration: mink.Configuration) -> np.ndarray:
        model, data, jac = configuration.model, configuration.data, self._jac
        for k, body in enumerate(self.body_ids):
            mujoco.mj_jacBody(model, data, jac[3 * k : 3 * k + 3], None, int(body))
        return jac


@dataclass
class IKStats:
    """What the solver did: iterations per frame and where the time went."""

    iterations: list[int] = field(default_factory=list)
    """IK iterations (QP solves) per frame."""
    converged: list[bool] = field(default_factory=list)
    """Whether the frame met a convergence test before its iteration cap."""
    time_kinematics_s: float = 0.0
    """Integration and forward kinematics (mj_integratePos, mj_kinematics, mj_comPos)."""
    time_tasks_s: float = 0.0
    """Task errors and Jacobians (mj_jacBody calls, posture error)."""
    time_qp_s: float = 0.0
    """QP assembly (Hessian, bounds) and the DAQP solve."""
    time_total_s: float = 0.0
    """Wall time of the whole sequence (includes warm starts and bookkeeping)."""

    def summary(self) -> dict:
        it = np.asarray(self.iterations)
        n = max(len(it), 1)
        return {
            "frames": int(len(it)),
            "iterations_mean": float(it.mean()) if len(it) else 0.0,
            "iterations_max": int(it.max()) if len(it) else 0,
            "converged_fraction": float(np.mean(self.converged)) if self.converged else 0.0,
            "ms_per_frame": 1e3 * self.time_total_s / n,
            "ms_per_frame_kinematics": 1e3 * self.time_kinematics_s / n,
            "ms_per_frame_tasks": 1e3 * self.time_tasks_s / n,
            "ms_per_frame_qp": 1e3 * self.time_qp_s / n,
            "ms_per_frame_other": 1e3 * (self.time_total_s - self.time_kinematics_s - self.time_tasks_s - self.time_qp_s) / n,
        }


class IKSolver:
    """Holds the humanoid configuration, the mink tasks and limits; steps and solves frames."""

    def __init__(self, model: mujoco.MjModel, config: RetargetConfig, joint_limits: bool = True):
        """`joint_limits=False` drops the hinge ranges (no QP bounds, no clipping): the pose the
        targets ask for, wherever it lies (sim.metrics.limits measures how far beyond range)."""
        self.model = model
        self.config = config
        self.joint_limits = joint_limits
        self.body_ids = humanoid.body_ids(model)
        self.q_home = humanoid.home_qpos(model)
        self.configuration = mink.Configuration(model, self.q_home)
        self.data = self.configuration.data
        weights = np.asarray(config.body_weights, dtype=np.float64)
        self.posture_task = mink.PostureTask(model, cost=config.posture_cost)
        self.posture_task.set_target(self.q_home)
        self.limit = mink.ConfigurationLimit(model, gain=config.limit_gain)
        self.position_task = BodyPositionsTask(model, self.body_ids, weights)
        self.frame_tasks = [
            mink.FrameTask(int(b), "body", position_cost=float(w), orientation_cost=0.0)
            for b, w in zip(self.body_ids, weights)
        ]
        hinges = humanoid.hinge_joint_ids(model)
        self.hinge_qadr = model.jnt_qposadr[hinges].astype(np.int64)
        self.hinge_dadr = model.jnt_dofadr[hinges].astype(np.int64)
        self.hinge_range = model.jnt_range[hinges].copy()
        self._hinge_triangles = self._single_hinge_triangles()
        self._lb = np.full(model.nv, -_INF)
        self._ub = np.full(model.nv, _INF)
        self._no_rows = np.zeros((0, model.nv))
        self._sense = np.zeros(model.nv, dtype=np.int32)
        self.stats = IKStats()
        self._target: np.ndarray | None = None

    def _single_hinge_triangles(self) -> dict[int, tuple[int, int, int]]:
        """Joint id -> (body, parent, child) canonical indices, for bodies with exactly one hinge
        (knees, elbows) whose flexion is positive (the triangle's bend)."""
        out = {}
        for k, body in enumerate(self.body_ids):
            joints = np.flatnonzero(self.model.jnt_bodyid == body)
            children = [c for c, p in enumerate(CANONICAL_PARENTS) if p == k]
            if len(joints) == 1 and len(children) == 1 and CANONICAL_PARENTS[k] >= 0:
                if self.model.jnt_range[joints[0], 0] >= 0.0:  # flexion-only hinge
                    out[int(joints[0])] = (k, CANONICAL_PARENTS[k], children[0])
        return out

    # -- configuration ---------------------------------------------------------------------------
    @property
    def qpos(self) -> np.ndarray:
        return self.data.qpos

    def clip_to_limits(self, q: np.ndarray) -> np.ndarray:
        """Copy of q with every hinge inside its range."""
        q = q.copy()
        q[self.hinge_qadr] = np.clip(q[self.hinge_qadr], self.hinge_range[:, 0], self.hinge_range[:, 1])
        return q

    def reset(self, q: np.ndarray) -> None:
        """Set the configuration (hinges clipped into range) and run kinematics."""
        t0 = time.perf_counter()
        q = np.asarray(q, dtype=np.float64)
        self.data.qpos[:] = self.clip_to_limits(q) if self.joint_limits else q
        self.configuration.update()
        self.stats.time_kinematics_s += time.perf_counter() - t0

    def home_at(self, pelvis_w: np.ndarray, yaw: float) -> np.ndarray:
        """The home pose with the root at `pelvis_w` turned to heading `yaw` (rad)."""
        q = self.q_home.copy()
        q[0:3] = pelvis_w
        q[3:7] = (np.cos(0.5 * yaw), 0.0, 0.0, np.sin(0.5 * yaw))
        return q

    def initial_guess(self, target_w: np.ndarray, yaw: float) -> np.ndarray:
        """Start of the first frame: `home_at` the pelvis target, with every single-hinge joint
        (knees, elbows) bent to the angle of its target triangle. A straight knee sits on its
        range limit, where the QP cannot choose the bend and a swinging leg ends in a local
        minimum (hip at its limits, knee straight)."""
        q = self.home_at(target_w[0], yaw)
        for joint, (k, parent, child) in self._hinge_triangles.items():
            a = target_w[parent] - target_w[k]
            b = target_w[child] - target_w[k]
            cos = float(a @ b / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-12))
            q[self.model.jnt_qposadr[joint]] = np.pi - np.arccos(np.clip(cos, -1.0, 1.0))
        return self.clip_to_limits(q)

    def body_pos_w(self) -> np.ndarray:
        """(21, 3) world positions of the canonical body origins at the current configuration."""
        return self.data.xpos[self.body_ids].copy()

    # -- one iteration -----------------------------------------------------------------------------
    def set_target(self, target_w: np.ndarray) -> None:
        self._target = np.asarray(target_w, dtype=np.float64)
        self.position_task.set_target(self._target)

    def step(self) -> None:
        """One QP step toward the current targets, integrated into the configuration."""
        if self._target is None:
            raise RetargetError("IKSolver.step called before set_target")
        if self.config.backend == "fast":
            dq = self._step_fast()
        else:
            dq = self._step_mink()
        t0 = time.perf_counter()
        mujoco.mj_integratePos(self.model, self.data.qpos, dq, 1.0)
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        self.stats.time_kinematics_s += time.perf_counter() - t0

    def _step_fast(self) -> np.ndarray:
        t0 = time.perf_counter()
        jac_w, err_w, _ = self.position_task.compute_qp_residual(self.configuration)
        post_jac, post_err, _ = self.posture_task.compute_qp_residual(self.configuration)
        t1 = time.perf_counter()
        H = jac_w.T @ jac_w
        post_diag = np.diagonal(post_jac)  # the posture task's weighted Jacobian is diagonal
        H.flat[:: self.model.nv + 1] += post_diag * post_diag + self.config.damping
        c = -(err_w @ jac_w) - post_err * post_diag
        if self.joint_limits:
            q = self.data.qpos
            gain = self.config.limit_gain
            self._lb[self.hinge_dadr] = gain * (self.limit.lower[self.hinge_qadr] - q[self.hinge_qadr])
            self._ub[self.hinge_dadr] = gain * (self.limit.upper[self.hinge_qadr] - q[self.hinge_qadr])
            np.minimum(self._lb, 0.0, out=self._lb)  # a joint sitting a hair outside never blocks its way back
            np.maximum(self._ub, 0.0, out=self._ub)
        self._sense[:] = 0
        x, _, exitflag, _ = daqp.solve(H, c, self._no_rows, self._ub, self._lb, self._sense)
        self.stats.time_tasks_s += t1 - t0
        self.stats.time_qp_s += time.perf_counter() - t1
        if exitflag <= 0:
            raise RetargetError(f"DAQP found no IK step (exit flag {exitflag})")
        return np.asarray(x)

    def _step_mink(self) -> np.ndarray:
        t0 = time.perf_counter()
        xmat = self.data.xmat
        for task, body, target in zip(self.frame_tasks, self.body_ids, self._target):
            rot = mink.SO3.from_matrix(xmat[body].reshape(3, 3))
            task.set_target(mink.SE3.from_rotation_and_translation(rot, target))
        problem = mink.build_ik(
            self.configuration, [*self.frame_tasks, self.posture_task], dt=1.0,
            damping=self.config.damping, limits=[self.limit] if self.joint_limits else [],
        )
        t1 = time.perf_counter()
        result = qpsolvers.solve_problem(problem, solver=self.config.solver)
        self.stats.time_tasks_s += t1 - t0
        self.stats.time_qp_s += time.perf_counter() - t1
        if not result.found:
            raise RetargetError(f"QP solver {self.config.solver!r} found no IK step")
        return np.asarray(result.x)

    # -- one frame ---------------------------------------------------------------------------------
    def solve_frame(self, target_w: np.ndarray, max_iters: int) -> int:
        """Iterate toward `target_w` (21, 3) until converged (module docstring); returns iterations."""
        self.set_target(target_w)
        prev = self.data.xpos[self.body_ids].copy()
        tol_step, tol_err = self.config.tol_step_m, self.config.tol_error_m
        converged = float(np.max(np.linalg.norm(prev - self._target, axis=1))) < tol_err
        n = 0
        while not converged and n < max_iters:
            self.step()
            n += 1
            now = self.data.xpos[self.body_ids]
            moved = float(np.max(np.linalg.norm(now - prev, axis=1)))
            error = float(np.max(np.linalg.norm(now - self._target, axis=1)))
            converged = moved < tol_step or error < tol_err
            prev[:] = now
        self.stats.iterations.append(n)
        self.stats.converged.append(converged)
        return n

    def solve_sequence(self, targets_w: np.ndarray, init_yaw: float, progress=None) -> np.ndarray:
        """(T, nq) solution of every frame of `targets_w` (T, 21, 3), warm-started frame to frame.

        The first frame starts from home with the root at the first pelvis target, turned to
        `init_yaw`. `progress(n)` is called after each frame if given.
        """
        t_start = time.perf_counter()
        n_frames = targets_w.shape[0]
        out = np.empty((n_frames, self.model.nq))
        self.reset(self.initial_guess(targets_w[0], init_yaw))
        for t in range(n_frames):
            if t >= 2 and self.config.warm_start == "extrapolate":
                self.reset(self._extrapolate(out[t - 2], out[t - 1]))
            self.solve_frame(targets_w[t], self.config.first_frame_max_iters if t == 0 else self.config.max_iters)
            out[t] = self.data.qpos
            if progress is not None:
                progress(1)
        self.stats.time_total_s += time.perf_counter() - t_start
        return out

    def _extrapolate(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        v = np.empty(self.model.nv)
        mujoco.mj_differentiatePos(self.model, v, 1.0, q0, q1)
        q = q1.copy()
        mujoco.mj_integratePos(self.model, q, v, 1.0)
        return q
