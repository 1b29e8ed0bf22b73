"""`TrackingEnv`: DeepMimic-style tracking of one retargeted clip by the MuJoCo humanoid.

Registered as ``imitation/Tracking-v0`` (``gymnasium.make("imitation/Tracking-v0", clip_path=...,
config=EnvConfig(...))``).

Physics: assets/scene.xml (the humanoid on the floor), EnvConfig.physics_hz (300 Hz, the model's
own rate, by default); one control step per clip frame, so 10 physics substeps per step for a
30 fps clip at 300 Hz. Nothing acts on the humanoid but its 48
position actuators (PD servos with the model's kp/kv and force limits) and the contacts: no root
forces, no assistance of any kind.

Observation (float32, unbounded Box): see imitation.observation: the humanoid's own body state in
its heading frame, the phase, and the reference frames t + k for k in `config.future_frames`.

Action (float32 Box [-1, 1]^48, actuator order = sim.humanoid actuators): PD targets. Residual
mode (default): target = reference hinge angles of the next frame + residual_scale_rad x action
(with `velocity_feedforward`, the reference angles led by the servos' damping lag: reference_targets);
absolute mode: the action spans each actuator's ctrlrange linearly. Targets are clipped into
ctrlrange.

Episode: reset at the reference qpos/qvel of a uniformly drawn frame (reference state
initialisation; frame 0 when `random_start` is off or with ``options={"start_frame": i}``); with
``options={"start_frame": i, "physics_state": s}`` it continues from a saved simulated state
(TrackingEnv.physics_state) at reference frame i instead, as imitation.perform's closed loop does.
Terminated early when a non-foot geom touches the floor (checked after every physics substep),
when the mean body distance to the reference exceeds `termination_distance_m`, or when the physics
goes unstable; truncated when the reference clip ends.

Reward: imitation.reward (DeepMimic, total in [0, 1]) against the reference frame the step
reaches. The reference is the humanoid itself posed at the clip's qpos (body origins, rotations,
centre of mass by MuJoCo kinematics), not the clip's mocap joint positions, so a perfect tracker
scores 1 whatever the retargeting residual.

Kicks (EnvConfig.push_interval_s, training only): a random horizontal velocity added to the root
at random frames, before the step's physics; info["pushed"] says whether the step began with one.

info, every step: frame, pushed, mean_body_distance_m, and reward_<term> for total, pose, velocity,
end_effector, com. At the episode's end also info["tracking"]: the episode's TrackingMetrics as a
dict (imitation.metrics).
"""

from __future__ import annotations

import functools
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

from cosmo.data.clip import Clip
from imitation.clip_source import ensure_retargeted, is_clip_library, load_tracking_clips
from imitation.config import EnvConfig
from imitation.errors import ClipTooShortError, ImitationError
from imitation.kinematics import BodyState, body_state_at, read_body_state, read_body_states, refresh_kinematics
from imitation.metrics import TrackingMetrics, mean_body_distance, tracking_metrics
from imitation.observation import build_observation, observation_size
from imitation.reference import ReferenceMotion, reference_from_clip
from imitation.reward import TERM_NAMES, TrackingState, tracking_reward
from sim import humanoid
from sim.retarget import RetargetConfig

FLOOR_GEOM = "floor"
#: What TrackingEnv.physics_state saves and a reset with options["physics_state"] restores.
PHYSICS_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
_INSTABILITY_WARNINGS = np.array(
    [int(w) for w in (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL)]
)


def control_substeps(fps: float, timestep_s: float) -> int:
    """Physics steps per clip frame; an error unless the frame time is a whole number of them."""
    ratio = 1.0 / (fps * timestep_s)
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-6 * ratio:
        raise ImitationError(
            f"a {fps:g} fps clip needs a whole number of {timestep_s:g} s physics steps per frame "
            f"({ratio:.4f}); resample the clip to a rate that divides {1.0 / timestep_s:g} Hz"
        )
    return n


def _named_clips(clip_path: str | Path | None, clip: Clip | None, clips: list[Clip] | None, clip_names: list[str] | None,
                 retarget_config: RetargetConfig | None) -> list[tuple[str, Clip]]:
    """(name, retargeted clip) of exactly one of a clip or library file, a Clip, or a list of Clips."""
    if sum(x is not None for x in (clip_path, clip, clips)) != 1:
        raise ImitationError(
            "TrackingEnv needs exactly one of clip_path= (a clip or clip-library file), clip= (a Clip) "
            "or clips= (a list of Clips)"
        )
    if clip_path is not None:
        return load_tracking_clips(clip_path, retarget_config)
    if clip is not None:
        return [("clip", ensure_retargeted(clip, retarget_config))]
    if not clips:
        raise ImitationError("clips= must hold at least one Clip")
    names = clip_names if clip_names is not None else [f"clip_{i}" for i in range(len(clips))]
    if len(names) != len(clips):
        raise ImitationError(f"clip_names has {len(names)} names for {len(clips)} clips")
    return [(n, ensure_retargeted(c, retarget_config)) for n, c in zip(names, clips)]


def _check_clips(named: list[tuple[str, Clip]], config: EnvConfig) -> None:
    """An error naming the clips too short for the observation's horizon."""
    min_frames = config.horizon + 2
    short = [(n, c.n_frames) for n, c in named if c.n_frames < min_frames]
    if short:
        raise ClipTooShortError(
            f"clip(s) {short[:5]} have too few frames: the observation looks {config.horizon} frame(s) ahead "
            f"(future_frames={list(config.future_frames)}), so a clip needs at least {min_frames}"
        )


def _floor_contact_pairs(model: mujoco.MjModel) -> tuple[int, np.ndarray]:
    """The floor's geom id, and bad_pair (ngeom * ngeom,): bad_pair[g1 * ngeom + g2] when the contact
    pair (g1, g2) is the floor and a humanoid geom other than a foot's."""
    floor_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR_GEOM)
    if floor_id < 0:
        raise ImitationError(f"the scene has no geom named {FLOOR_GEOM!r}")
    feet = np.concatenate(list(humanoid.foot_geom_ids(model).values()))
    forbidden = np.zeros(model.ngeom, dtype=bool)
    forbidden[humanoid.humanoid_geom_ids(model)] = True
    forbidden[feet] = False
    is_floor = np.arange(model.ngeom) == floor_id
    return floor_id, (np.outer(is_floor, forbidden) | np.outer(forbidden, is_floor)).ravel()


class TrackingEnv(gym.Env):
    """Track one clip with the MuJoCo humanoid (module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self,
        clip_path: str | Path | None = None,
        config: EnvConfig | None = None,
        clip: Clip | None = None,
        retarget_config: RetargetConfig | None = None,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 480),
        clips: list[Clip] | None = None,
        clip_names: list[str] | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ImitationError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.config = config if config is not None else EnvConfig()
        named = _named_clips(clip_path, clip, clips, clip_names, retarget_config)
        self.clip_names = [n for n, _ in named]
        self.clips = [c for _, c in named]
        self.clip = self.clips[0]
        self.clip_path = Path(clip_path) if clip_path is not None else None
        self.render_mode = render_mode
        self.render_size = render_size

        self._load_model()
        _check_clips(named, self.config)
        shared = shared_library_references(self.clip_path) if self.clip_path is not None else None
        self.references: list[ReferenceMotion] = shared if shared is not None else reference_motions(self.clips, self.model)
        #: (T, nu) per clip: the reference's PD targets before the residual (EnvConfig.velocity_feedforward)
        self.reference_targets: list[np.ndarray] = [
            reference_targets(r, self.model) if self.config.velocity_feedforward else r.ctrl for r in self.references
        ]
        self.reference: ReferenceMotion = self.references[0]
        self.clip_index = 0
        #: starting frames per clip (all but the last): the length weight of clip sampling
        self._starts = np.array([r.n_frames - 1 for r in self.references], dtype=np.float64)
        self._failure = np.zeros(len(self.references))  # running failure rate per clip (EMA)
        bin_frames = self.config.start_bin_frames  # running early-failure rate per start bin of each clip (EMA)
        self._start_failure = [np.zeros(-(-int(n) // bin_frames)) for n in self._starts]
        self._episodes = 0
        self.floor_id, self._bad_pair = _floor_contact_pairs(self.model)

        nu = self.model.nu
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(nu,), dtype=np.float32)
        n_obs = observation_size(len(self.config.future_frames))
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(n_obs,), dtype=np.float32)
        self._future = np.asarray(self.config.future_frames, dtype=np.int64)

        self.frame = 0
        self.start_frame = 0
        self._next_push_frame: int | None = None
        self._sim_state: BodyState | None = None
        self._episode: dict[str, list] = {}
        self._renderer = None

    def _load_model(self) -> None:
        """The humanoid in its scene at the physics rate, and the ids and ranges stepping reads."""
        self.model = humanoid.load_model(scene=True)
        self.model.opt.timestep = 1.0 / self.config.physics_hz
        self.data = mujoco.MjData(self.model)
        rates = sorted({float(c.fps) for c in self.clips})
        if len(rates) > 1:
            raise ImitationError(f"every clip of an environment needs the same frame rate; got {rates} fps")
        self.n_substeps = control_substeps(self.clip.fps, self.model.opt.timestep)
        self.body_ids = humanoid.body_ids(self.model)
        self.parents = np.asarray(humanoid.CANONICAL_PARENTS, dtype=np.int64)
        self.hinge_dofs = self.model.jnt_dofadr[humanoid.hinge_joint_ids(self.model)].astype(np.int64)
        self.ctrl_low = self.model.actuator_ctrlrange[:, 0].copy()
        self.ctrl_high = self.model.actuator_ctrlrange[:, 1].copy()

    # ----------------------------------------------------------------- episode
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.clip_index = self._choose_clip(options)
        self.reference = self.references[self.clip_index]
        self.clip = self.clips[self.clip_index]
        self._episodes += 1
        last = self.reference.n_frames - 1
        if options is not None and "start_frame" in options:
            start = int(options["start_frame"])
            if not 0 <= start < last:
                raise ImitationError(f"start_frame must be in [0, {last - 1}] for this {last + 1}-frame clip, got {start}")
        elif self.config.random_start and self.config.start_sampling == "failure":
            start = self._draw_start(last)
        elif self.config.random_start:
            start = int(self.np_random.integers(0, last))
        else:
            start = 0
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.reference.qpos[start]
        self.data.qvel[:] = self.reference.qvel[start]
        if self.config.start_velocity_noise_radps > 0:
            self.data.qvel[self.hinge_dofs] += self.np_random.normal(0.0, self.config.start_velocity_noise_radps, len(self.hinge_dofs))
        self.data.ctrl[:] = np.clip(self.reference_targets[self.clip_index][start], self.ctrl_low, self.ctrl_high)
        if options is not None and "physics_state" in options:
            self._set_physics_state(options["physics_state"])
        mujoco.mj_forward(self.model, self.data)
        self.frame = self.start_frame = start
        self._next_push_frame = self._draw_push_frame() if self.config.push_interval_s is not None else None
        self._sim_state = self._read_state()
        self._episode = {name: [] for name in TERM_NAMES}
        self._episode["sim_pos_w"] = [self._sim_state.pos_w]
        self._episode["ref_pos_w"] = [self.reference.pos_w[start]]
        info = {"frame": start, "mean_body_distance_m": 0.0, "clip": self.clip_names[self.clip_index]}
        return self._observation(), info

    def body_positions_w(self) -> np.ndarray:
        """(21, 3) the canonical body origins of the current simulated state (world, m)."""
        return self._sim_state.pos_w.copy()

    def physics_state(self) -> np.ndarray:
        """The full integration state (mj_getState, mjSTATE_INTEGRATION: time, qpos, qvel, actuator
        activations, warm start, controls...) to continue this episode from with
        ``reset(options={"start_frame": frame, "physics_state": state})``."""
        state = np.empty(mujoco.mj_stateSize(self.model, PHYSICS_STATE))
        mujoco.mj_getState(self.model, self.data, state, PHYSICS_STATE)
        return state

    def _set_physics_state(self, state: np.ndarray) -> None:
        """Replace the reset's reference state by `state` (physics_state()'s form); an error names a wrong size."""
        state = np.asarray(state, dtype=np.float64)
        size = mujoco.mj_stateSize(self.model, PHYSICS_STATE)
        if state.shape != (size,) or not np.all(np.isfinite(state)):
            raise ImitationError(f"options['physics_state'] must be {size} finite numbers (TrackingEnv.physics_state()), got shape {list(state.shape)}")
        mujoco.mj_setState(self.model, self.data, state, PHYSICS_STATE)

    def _choose_clip(self, options: dict | None) -> int:
        """The clip of the next episode: options["clip"] (index or name); else, with several
        clips, drawn (random_start: by EnvConfig.clip_sampling) or taken in turn (no random start,
        so that evaluations from frame 0 visit every clip)."""
        n = len(self.references)
        if options is not None and "clip" in options:
            choice = options["clip"]
            if isinstance(choice, str):
                if choice not in self.clip_names:
                    raise ImitationError(f"unknown clip {choice!r}; this environment has {self.clip_names[:10]}...")
                return self.clip_names.index(choice)
            if not 0 <= int(choice) < n:
                raise ImitationError(f"clip index must be in [0, {n - 1}], got {choice}")
            return int(choice)
        if n == 1:
            return 0
        if not self.config.random_start:
            return self._episodes % n
        return int(self.np_random.choice(n, p=self.clip_probabilities()))

    def clip_probabilities(self) -> np.ndarray:
        """(N,) the draw probabilities: by starting frames ("length"), times the clip's running
        failure rate plus a floor ("failure", prioritised as in PHC)."""
        weights = self._starts.copy()
        if self.config.clip_sampling == "failure":
            weights *= self.config.failure_floor + self._failure
        return weights / weights.sum()

    def start_probabilities(self, clip: int = 0) -> np.ndarray:
        """(B,) the draw probabilities of clip `clip`'s start bins (EnvConfig.start_sampling "failure"):
        each bin's starting frames times its running early-failure rate plus failure_floor."""
        bin_frames = self.config.start_bin_frames
        n = int(self._starts[clip])
        frames = np.minimum(bin_frames, n - bin_frames * np.arange(len(self._start_failure[clip])))
        weights = frames * (self.config.failure_floor + self._start_failure[clip])
        return weights / weights.sum()

    def _draw_start(self, last: int) -> int:
        """A start frame in [0, last): a bin by start_probabilities, then a frame within it."""
        b = int(self.np_random.choice(len(self._start_failure[self.clip_index]), p=self.start_probabilities(self.clip_index)))
        lo = b * self.config.start_bin_frames
        return int(self.np_random.integers(lo, min(lo + self.config.start_bin_frames, last)))

    def _draw_push_frame(self) -> int:
        """The frame of the next kick: uniformly 0.5-1.5 push intervals after the current frame."""
        assert self.config.push_interval_s is not None
        wait_s = self.config.push_interval_s * self.np_random.uniform(0.5, 1.5)
        return self.frame + max(1, int(round(wait_s * self.clip.fps)))

    def _maybe_push(self) -> bool:
        """EnvConfig.push_interval_s: at the drawn frame, add a random horizontal velocity to the
        root (world x, y; a uniform direction, a magnitude uniform up to push_velocity_mps)."""
        if self._next_push_frame is None or self.frame < self._next_push_frame:
            return False
        angle = self.np_random.uniform(0.0, 2.0 * np.pi)
        speed = self.np_random.uniform(0.0, self.config.push_velocity_mps)
        self.data.qvel[0:2] += speed * np.array([np.cos(angle), np.sin(angle)])
        self._next_push_frame = self._draw_push_frame()
        return True

    def share_failure_statistics(self, other: TrackingEnv) -> None:
        """Keep the running failure rates (per clip and per start bin) in `other`'s arrays, so that
        both environments' episodes update, and draw from, one table (EnvConfig.failure_stats
        "worker"); `other` must hold the same clips."""
        if other.clip_names != self.clip_names or not np.array_equal(other._starts, self._starts):
            raise ImitationError("environments share failure statistics only over the same clips "
                                 f"({len(self.clip_names)} and {len(other.clip_names)} clips, or other lengths)")
        self._failure = other._failure
        self._start_failure = other._start_failure

    def _record_outcome(self, failed: bool) -> None:
        rate = self.config.failure_ema
        self._failure[self.clip_index] = (1.0 - rate) * self._failure[self.clip_index] + rate * float(failed)
        failed_soon = failed and self.frame - self.start_frame < self.config.start_horizon_frames
        bins = self._start_failure[self.clip_index]
        b = self.start_frame // self.config.start_bin_frames
        bins[b] = (1.0 - rate) * bins[b] + rate * float(failed_soon)

    def step(self, action):
        obs, rewards, terminated, truncated, infos = step_tracking_envs([self], np.asarray(action)[None])
        return obs[0], float(rewards[0]), bool(terminated[0]), bool(truncated[0]), infos[0]

    def _conclude(self, sim: BodyState, values: dict[str, float], distance: float, ground_contact: bool,
                  unstable: bool) -> tuple[bool, bool, dict]:
        """The bookkeeping of a step whose state `sim` the reward terms `values` and the mean body
        distance were computed of: (terminated, truncated, info)."""
        t = self.frame
        self._sim_state = sim
        if unstable:
            termination = "unstable"
        elif ground_contact and self.config.terminate_on_ground_contact:
            termination = "ground_contact"
        elif distance > self.config.termination_distance_m:
            termination = "distance"
        elif t >= self.reference.n_frames - 1:
            termination = "clip_end"
        else:
            termination = ""
        terminated = termination not in ("", "clip_end")
        truncated = termination == "clip_end"
        if unstable:
            values = {k: 0.0 for k in values}
        for name in TERM_NAMES:
            self._episode[name].append(values[name])
        self._episode["sim_pos_w"].append(sim.pos_w)
        self._episode["ref_pos_w"].append(self.reference.pos_w[t])
        info: dict = {"frame": t, "mean_body_distance_m": distance}
        info.update({f"reward_{k}": v for k, v in values.items()})
        info["clip"] = self.clip_names[self.clip_index]
        if terminated or truncated:
            info["tracking"] = self.episode_metrics(termination).as_dict()
            info["tracking"]["clip"] = self.clip_names[self.clip_index]
            self._record_outcome(failed=terminated)
        return terminated, truncated, info

    def episode_metrics(self, termination: str) -> TrackingMetrics:
        """Tracking metrics of the episode so far (imitation.metrics)."""
        return tracking_metrics(
            {k: np.asarray(self._episode[k], dtype=np.float64) for k in TERM_NAMES},
            np.asarray(self._episode["sim_pos_w"]),
            np.asarray(self._episode["ref_pos_w"]),
            start_frame=self.start_frame,
            n_possible_steps=self.reference.n_frames - 1 - self.start_frame,
            termination=termination,
        )

    # ----------------------------------------------------------------- internals
    def _simulate(self, ctrl: np.ndarray) -> bool:
        """Run one control step; True when a forbidden geom touched the floor (EnvConfig.contact_check:
        after every physics substep, or once at the end of the control step with the substeps in C)."""
        self.data.ctrl[:] = ctrl
        if self.config.contact_check == "control_step":
            mujoco.mj_step(self.model, self.data, self.n_substeps)
            return self._forbidden_contact()
        touched = False
        for _ in range(self.n_substeps):
            mujoco.mj_step(self.model, self.data)
            if not touched:
                touched = self._forbidden_contact()
        return touched

    def _forbidden_contact(self) -> bool:
        n = self.data.ncon
        if n == 0:
            return False
        geoms = self.data.contact.geom[:n]
        return bool(self._bad_pair[geoms[:, 0] * self.model.ngeom + geoms[:, 1]].any())

    def _read_state(self) -> BodyState:  # one state; step_tracking_envs reads a batch
        return read_body_state(self.model, self.data, self.body_ids, int(self.body_ids[0]), self.hinge_dofs)

    def _future_frames(self) -> np.ndarray:
        """The reference frames the observation looks at (frame + future_frames, held at the end)."""
        return np.minimum(self.frame + self._future, self.reference.n_frames - 1)

    def _observation(self) -> np.ndarray:
        assert self._sim_state is not None
        idx = self._future_frames()
        phase = self.frame / (self.reference.n_frames - 1)
        return build_observation(self._sim_state, phase, self.reference.pos_w[idx], self.reference.mat_w[idx])

    # ----------------------------------------------------------------- rendering
    def render(self):
        """render_mode "rgb_array": (H, W, 3) uint8 of the current state from the "track" camera
        (offscreen; headless machines need MUJOCO_GL=egl or osmesa set before mujoco is imported)."""
        if self.render_mode != "rgb_array":
            return None
        from sim.play import make_renderer

        if self._renderer is None:
            self._renderer = make_renderer(self.model, width=self.render_size[0], height=self.render_size[1])
        mujoco.mj_camlight(self.model, self.data)
        self._renderer.update_scene(self.data, camera="track")
        return self._renderer.render().copy()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def reference_motions(clips: list[Clip], model: mujoco.MjModel) -> list[ReferenceMotion]:
    """The precomputed reference of each (retargeted) clip on the humanoid `model`."""
    body_ids, parents = humanoid.body_ids(model), np.asarray(humanoid.CANONICAL_PARENTS, dtype=np.int64)
    hinge_dofs = model.jnt_dofadr[humanoid.hinge_joint_ids(model)].astype(np.int64)
    qpos_adr = humanoid.actuator_qpos_adr(model)
    return [reference_from_clip(c, model, body_ids, parents, hinge_dofs, qpos_adr) for c in clips]


def shared_library_references(path: Path) -> list[ReferenceMotion] | None:
    """The references of a clip-library file, computed once per process and shared, read-only, by
    every environment made from the same file (None for a single-clip file: it is small). Without
    it each environment holds its own copy, about 6 kB a frame: 0.6 GB per env for the 546 clips of
    the recipe's mirror fine-tune."""
    if not is_clip_library(path):
        return None
    stat = Path(path).stat()
    return _library_references(str(Path(path).resolve()), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=2)
def _library_references(path: str, mtime_ns: int, size: int) -> list[ReferenceMotion]:
    """(mtime and size key the cache: a rewritten file is read again.)"""
    references = reference_motions([c for _, c in load_tracking_clips(path)], humanoid.load_model(scene=True))
    for reference in references:
        for value in vars(reference).values():
            if isinstance(value, np.ndarray):
                value.flags.writeable = False
    return references


def servo_lead_s(model: mujoco.MjModel) -> np.ndarray:
    """(nu,) seconds by which each position servo's damping holds a joint moving at a steady velocity
    behind its target: (actuator kv + the joint's passive damping) / kp."""
    kp = model.actuator_gainprm[:, 0]
    kv = -model.actuator_biasprm[:, 2]  # a position actuator's bias is -kp q - kv qdot
    return (kv + model.dof_damping[humanoid.actuator_qvel_adr(model)]) / kp


def reference_targets(reference: ReferenceMotion, model: mujoco.MjModel) -> np.ndarray:
    """(T, nu) PD targets that lead the reference's hinge angles by servo_lead_s x their velocity:
    with them the servo's force is kp (q_ref - q) + (kv + damping)(qdot_ref - qdot)."""
    return reference.ctrl + servo_lead_s(model) * reference.qvel[:, humanoid.actuator_qvel_adr(model)]


def step_tracking_envs(envs: list[TrackingEnv], actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[dict]]:
    """Step every environment of `envs` (one model, one EnvConfig) with its row of `actions`
    (len(envs), nu): (observations, rewards, terminated, truncated, infos), each env's exactly what
    its own step() gives. The physics runs env by env (in C); the PD targets, the stability check,
    the reward, the distance and the observation are computed once for the whole batch
    (imitation.reward and imitation.observation are batched), which is most of the env's Python
    time. TrackingEnv.step is this with one env."""
    first = envs[0]
    config = first.config
    n = len(envs)
    actions = np.asarray(actions, dtype=np.float64)
    if actions.shape != (n,) + first.action_space.shape:
        raise ImitationError(f"actions must have shape {(n,) + first.action_space.shape} (one row per environment), got {actions.shape}")
    if any(env._sim_state is None for env in envs):
        raise ImitationError("call reset() before step()")
    action = np.clip(actions, -1.0, 1.0)
    if config.action_mode == "residual":
        targets = np.array([env.reference_targets[env.clip_index][env.frame + 1] for env in envs]) + config.residual_scale_rad * action
    else:
        targets = first.ctrl_low + 0.5 * (action + 1.0) * (first.ctrl_high - first.ctrl_low)
    ctrl = np.clip(targets, first.ctrl_low, first.ctrl_high)
    pushed = [env._maybe_push() for env in envs]
    contacts = [env._simulate(c) for env, c in zip(envs, ctrl)]
    datas = [env.data for env in envs]
    for env in envs:
        refresh_kinematics(env.model, env.data)
        env.frame += 1
    warned = np.array([d.warning.number for d in datas])[:, _INSTABILITY_WARNINGS].any(axis=1)
    unstable = warned | ~np.isfinite(np.array([d.qpos for d in datas])).all(axis=1)
    sim = read_body_states(first.model, datas, first.body_ids, int(first.body_ids[0]), first.hinge_dofs)
    refs = [(env.reference, env.frame) for env in envs]
    ref_pos_w = np.array([r.pos_w[t] for r, t in refs])
    terms = tracking_reward(
        TrackingState(sim.quat_w, sim.pos_w, sim.hinge_vel, sim.com_w),
        TrackingState(
            np.array([r.quat_w[t] for r, t in refs]),
            ref_pos_w,
            np.array([r.hinge_vel[t] for r, t in refs]),
            np.array([r.com_w[t] for r, t in refs]),
        ),
        first.parents,
        config.reward,
        ref_local=np.array([r.local_quat[t] for r, t in refs]),
    )
    distance = mean_body_distance(sim.pos_w, ref_pos_w)
    future = [env._future_frames() for env in envs]
    obs = build_observation(
        sim,
        np.array([t / (r.n_frames - 1) for r, t in refs]),
        np.array([r.pos_w[idx] for (r, _), idx in zip(refs, future)]),
        np.array([r.mat_w[idx] for (r, _), idx in zip(refs, future)]),
    )
    rewards = np.where(unstable, 0.0, terms.total)
    batch_terms = terms.as_dict()
    terminated = np.zeros(n, dtype=bool)
    truncated = np.zeros(n, dtype=bool)
    infos = []
    for i, env in enumerate(envs):
        terminated[i], truncated[i], info = env._conclude(
            body_state_at(sim, i), {k: float(batch_terms[k][i]) for k in TERM_NAMES}, float(distance[i]), contacts[i], bool(unstable[i])
        )
        info["pushed"] = pushed[i]
        infos.append(info)
    return obs, rewards, terminated, truncated, infos
