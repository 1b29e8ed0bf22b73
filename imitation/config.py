"""Typed configs of the tracking environment, PPO, training and evaluation (one docstring a field).

The command lines build them with `cosmo.dataclass_cli` (`--timesteps`, `--env.future-frames`,
`--ppo.learning-rate`, ...); a training run writes the resolved `TrainConfig` to its folder
(`config.json`), and evaluation and `--resume` read it back from there. The measurements behind
the defaults: experiments/settings.md.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args

from cosmo.dataclass_cli import renamed
from imitation.errors import ImitationConfigError
from imitation.reward import RewardConfig

ActionMode = Literal["residual", "absolute"]
Activation = Literal["relu", "elu", "tanh", "silu"]
ModelChoice = Literal["final", "best", "latest"]
Split = Literal["train", "fit", "val", "ref", "all"]
LearningRateSchedule = Literal["constant", "linear", "linear-wall"]
ClipSampling = Literal["length", "failure"]
StartSampling = Literal["uniform", "failure"]
FailureStats = Literal["env", "worker"]
ContactCheck = Literal["substep", "control_step"]


def require_choice(value: object, choices: Any, what: str) -> None:
    """An ImitationConfigError naming `what` and the valid choices (the arguments of the Literal
    type `choices`) unless `value` is one of them."""
    valid = get_args(choices)
    if value not in valid:
        quoted = [repr(v) for v in valid]
        listed = quoted[0] if len(quoted) == 1 else f"{', '.join(quoted[:-1])} or {quoted[-1]}"
        raise ImitationConfigError(f"{what} must be {listed}, got {value!r}")


@dataclass(frozen=True)
class EnvConfig:
    """The tracking environment (imitation.env.TrackingEnv)."""

    future_frames: tuple[int, ...] = (1, 3)
    """Reference frames in the observation, as frame offsets. Each is the number of frames ahead of the
    current one (>= 1)."""
    action_mode: ActionMode = "residual"
    """How an action becomes PD targets. "residual": PD targets = the next reference frame's hinge
    angles + residual_scale_rad x action; "absolute": the action in [-1, 1] spans each actuator's
    ctrlrange. Targets are clipped into ctrlrange either way."""
    residual_scale_rad: float = 0.3
    """Residual of an action of 1 (rad), for action_mode "residual".
    Measured: experiments/settings.md."""
    velocity_feedforward: bool = False
    """Lead the PD targets by the reference's velocity (residual mode). Action_mode "residual": lead
    each PD target by lead_s x the reference's hinge velocity at the target frame, lead_s = (actuator
    kv + joint damping) / kp (0.1 s for the humanoid's servos), so that the servo is damped towards the
    reference's velocity instead of towards rest: force =
    kp (q_ref - q) + (kv + damping)(qdot_ref - qdot) + kp x residual, within the same forcerange
    (measured: experiments/settings.md)."""
    random_start: bool = True
    """Reset at a random reference frame (else at frame 0). Reference state initialisation: the frame is
    drawn uniformly."""
    termination_distance_m: float = 0.5
    """Early-termination distance to the reference (m). An episode terminates early when the mean
    distance of the 21 bodies to the reference exceeds this."""
    terminate_on_ground_contact: bool = True
    """End an episode when a non-foot geom touches the floor. Early termination when a geom other than
    the feet' (ankle, toe) touches the floor."""
    physics_hz: int = 300
    """Physics rate (Hz). The model's timestep is set to 1 / physics_hz; the model file says 300 Hz. The
    control rate is the clip's frame rate: each step runs physics_hz / fps substeps (a whole number)
    (measured: experiments/settings.md)."""
    contact_check: ContactCheck = "control_step"
    """When the forbidden ground contact is checked. "substep": after every physics substep, a Python
    loop over them; "control_step": once per control step, the substeps run in C by
    mujoco.mj_step(model, data, nstep)."""
    clip_sampling: ClipSampling = "length"
    """How an episode's clip is drawn (several clips, random starts). "length": in proportion to its
    starting frames (every frame of the library equally likely); "failure": that, times the clip's
    running early-termination rate plus failure_floor (PHC's prioritised sampling, hard clips more
    often)."""
    failure_floor: float = 0.1
    """"failure" sampling: floor added to every failure rate. It is added to every clip's failure rate,
    so mastered clips keep being drawn."""
    failure_ema: float = 0.05
    """"failure" sampling: EMA weight of the newest episode. The weight of the newest episode in a
    clip's running failure rate."""
    failure_stats: FailureStats = "env"
    """Whose episodes the "failure" sampling rates count. The running failure rates of "failure" clip
    and start sampling: "env" (each environment its own) or "worker" (one table for the environments of
    a worker process, as PHC keeps one for all its envs)
    (why: experiments/settings.md)."""
    start_sampling: StartSampling = "uniform"
    """How an episode's start frame is drawn within its clip. With random starts: "uniform", or
    "failure": the clip cut into bins of start_bin_frames, each drawn in proportion to its frames times
    (failure_floor + its running rate of episodes started in it that terminated early within
    start_horizon_frames; EMA weight failure_ema), then a frame uniformly within it."""
    start_bin_frames: int = 30
    """"failure" start sampling: frames per bin."""
    start_horizon_frames: int = 60
    """"failure" start sampling: failure horizon (frames). An episode counts as a failure of its start
    bin if it terminates early within this many frames of its start."""
    push_interval_s: float | None = None
    """Mean time between random kicks (s); none: no kicks. Robustness training: a random horizontal kick
    to the root's velocity about every this many seconds (each wait uniform in [0.5, 1.5] x this).
    Evaluations never kick."""
    push_velocity_mps: float = 0.4
    """Largest velocity change of a kick (m/s). The change of the root's horizontal velocity: direction
    uniform, magnitude uniform in [0, this]."""
    start_velocity_noise_radps: float = 0.0
    """Hinge-velocity noise at reset (standard deviation, rad/s). Gaussian noise added to every hinge's
    velocity at reset (the root's velocity is kept); 0: each episode starts exactly in the reference's
    state. Evaluations set their own (imitation.evaluate --start-velocity-noise-radps)."""
    reward: RewardConfig = field(default_factory=RewardConfig)
    """DeepMimic reward weights and scales."""

    def for_evaluation(self, random_start: bool = False, start_velocity_noise_radps: float = 0.0) -> EnvConfig:
        """This config as evaluations use it: the given random_start and start noise, and no kicks."""
        return dataclasses.replace(self, random_start=random_start, push_interval_s=None,
                                   start_velocity_noise_radps=start_velocity_noise_radps)

    def __post_init__(self) -> None:
        if self.push_interval_s is not None and not self.push_interval_s > 0:
            raise ImitationConfigError(f"env push_interval_s must be > 0 (or none: no kicks), got {self.push_interval_s}")
        if not self.push_velocity_mps >= 0:
            raise ImitationConfigError(f"env push_velocity_mps must be >= 0, got {self.push_velocity_mps}")
        if not (math.isfinite(self.start_velocity_noise_radps) and self.start_velocity_noise_radps >= 0):
            raise ImitationConfigError(f"env start_velocity_noise_radps must be finite and >= 0 (0: no noise), got {self.start_velocity_noise_radps}")
        if self.physics_hz < 1:
            raise ImitationConfigError(f"env physics_hz must be >= 1, got {self.physics_hz}")
        require_choice(self.contact_check, ContactCheck, "env contact_check")
        require_choice(self.clip_sampling, ClipSampling, "env clip_sampling")
        require_choice(self.start_sampling, StartSampling, "env start_sampling")
        require_choice(self.failure_stats, FailureStats, "env failure_stats")
        if self.start_bin_frames < 1 or self.start_horizon_frames < 1:
            raise ImitationConfigError(f"env start_bin_frames and start_horizon_frames must be >= 1, got "
                                       f"{self.start_bin_frames} and {self.start_horizon_frames}")
        if not self.failure_floor > 0 or not 0 < self.failure_ema <= 1:
            raise ImitationConfigError("env failure_floor must be > 0 and failure_ema in (0, 1]")
        if not self.future_frames or min(self.future_frames) < 1:
            raise ImitationConfigError(f"env future_frames must be offsets >= 1, got {list(self.future_frames)}")
        require_choice(self.action_mode, ActionMode, "env action_mode")
        if self.velocity_feedforward and self.action_mode != "residual":
            raise ImitationConfigError(f"env velocity_feedforward leads the reference's targets: it needs action_mode 'residual', got {self.action_mode!r}")
        if not self.residual_scale_rad > 0:
            raise ImitationConfigError(f"env residual_scale_rad must be > 0, got {self.residual_scale_rad}")
        if not self.termination_distance_m > 0:
            raise ImitationConfigError(f"env termination_distance_m must be > 0, got {self.termination_distance_m}")

    @property
    def horizon(self) -> int:
        """Frames of look-ahead the observation needs (the largest future offset)."""
        return max(self.future_frames)


@dataclass(frozen=True)
class PPOConfig:
    """stable-baselines3 PPO and VecNormalize settings."""

    learning_rate: float = 1e-4
    """Initial Adam learning rate. At the start of training, see learning_rate_schedule
    (measured: experiments/settings.md)."""
    learning_rate_schedule: LearningRateSchedule = "linear"
    """How the learning rate decays. "constant"; "linear": from learning_rate to 0 over --timesteps; or
    "linear-wall": to 0 at whichever of --timesteps and --max-wall-s the run reaches first (the smaller
    of the two remaining fractions; needs --max-wall-s). A resumed run continues the decay over its new
    limits (measured: experiments/settings.md)."""
    desired_kl: float | None = None
    """Target KL of an adaptive learning rate; none: off. KL-adaptive learning rate (rsl_rl's "adaptive"
    schedule): after every update a factor on the scheduled rate is divided by 1.5 if the mean
    approximate KL from the rollout's policy exceeds 2 x desired_kl and multiplied by 1.5 below half of
    it, within [0.001, 1]. None: the schedule alone (measured: experiments/settings.md)."""
    n_steps: int = 128
    """Steps collected per environment between updates. The rollout is n_steps x envs samples: 2048 with
    the default 16 environments."""
    batch_size: int = 512
    """Minibatch size (samples)."""
    n_epochs: int = 10
    """Passes over each rollout. Measured: experiments/settings.md."""
    gamma: float = 0.95
    """Discount factor. DeepMimic: 0.95; 30 Hz control, a horizon of about 20 steps = 0.7 s."""
    gae_lambda: float = 0.95
    """GAE lambda."""
    clip_range: float = 0.2
    """PPO clipping of the probability ratio."""
    ent_coef: float = 0.0
    """Entropy bonus."""
    vf_coef: float = 0.5
    """Value loss weight."""
    max_grad_norm: float = 0.5
    """Gradient norm clipping."""
    policy_layers: tuple[int, ...] = (512, 256)
    """Hidden layer widths of the policy MLP."""
    value_layers: tuple[int, ...] = (512, 256)
    """Hidden layer widths of the value MLP."""
    activation: Activation = "relu"
    """Hidden activation of both MLPs."""
    log_std_init: float = -1.5
    """Initial log standard deviation of the Gaussian policy. -1.5: sigma 0.22 of an action unit
    (measured: experiments/settings.md)."""
    normalize_observations: bool = True
    """Running mean/std normalisation of observations. VecNormalize, saved with the run."""
    normalize_rewards: bool = False
    """VecNormalize reward scaling. The tracking reward is already in [0, 1]."""
    clip_observations: float = 10.0
    """Clip normalised observations to +-this."""

    def __post_init__(self) -> None:
        if self.n_steps < 2 or self.batch_size < 2 or self.n_epochs < 1:
            raise ImitationConfigError("ppo n_steps and batch_size must be >= 2 and n_epochs >= 1")
        if not 0 < self.gamma <= 1 or not 0 <= self.gae_lambda <= 1:
            raise ImitationConfigError(f"ppo gamma must be in (0, 1] and gae_lambda in [0, 1], got {self.gamma}, {self.gae_lambda}")
        require_choice(self.learning_rate_schedule, LearningRateSchedule, "ppo learning_rate_schedule")
        require_choice(self.activation, Activation, "ppo activation")
        if not self.learning_rate > 0:
            raise ImitationConfigError(f"ppo learning_rate must be > 0, got {self.learning_rate}")
        if self.desired_kl is not None and not (math.isfinite(self.desired_kl) and self.desired_kl > 0):
            raise ImitationConfigError(f"ppo desired_kl must be > 0 (or none: the schedule alone), got {self.desired_kl}")
        if min(self.policy_layers + self.value_layers, default=1) < 1:
            raise ImitationConfigError("ppo layer widths must be >= 1")


@dataclass(frozen=True)
class TrainConfig:
    """`python -m imitation.train`: one PPO tracking run on one clip, or one policy for many clips."""

    clip: Path | None = None
    """Clip file (.npz) to track. Retargeted onto the humanoid first when it has no qpos. One of --clip
    or --clips is required unless --resume, which reads them from the run folder."""
    clips: tuple[Path, ...] = ()
    """Many clips to train one policy on. Motion dataset files (filtered by --content, --style,
    --split), folders of clip files, clip files or clip libraries; retargeted once into the run's
    library."""
    content: tuple[str, ...] = ()
    """--clips datasets: content labels to keep. Several, or comma-separated: walk,walk-turn-left."""
    style: tuple[str, ...] = ()
    """--clips datasets: style labels to keep. Several, or comma-separated; none: every style."""
    split: Split = "train"
    """--clips datasets: the split to train on. "train" (D_T), "fit" (D_T without its validation takes),
    "val" (those takes: one whole take of every content and style of D_T,
    cosmo.data.split.validation_takes), "ref" (D_R, the held-out bank) or "all"."""
    mirror: bool = False
    """--clips: also train on each clip's left-right mirror image. Named NAME_mirror
    (imitation.library.mirrored), retargeted like the others: twice the motion, both handednesses of
    every gait."""
    speeds: tuple[float, ...] = ()
    """--clips: also train on copies played at these speed factors. Every clip played this many times as
    fast, one copy per factor (imitation.library.time_scaled: the same path at that cadence; named
    NAME_x<factor>, retargeted like the others; with --mirror their mirror images too). None: the clips
    at their own speed."""
    content_speeds: tuple[str, ...] = ()
    """--clips: more speed factors for the clips of one content only, each CONTENT=FACTOR (e.g.
    run=1.2 run=1.3): those clips also played FACTOR times as fast (named NAME_x<factor>), beside
    --speeds' copies of every clip; with --mirror their mirror images too. The content is the
    dataset's label (imitation.library.with_content_speeds). None: no extra copies."""
    eval_clips: int = 8
    """--clips: number of clips the periodic evaluation tracks. The library's clips, evenly spread, each
    tracked from frame 0 (each --eval-episodes times)."""
    target_return: float | None = None
    """Evaluation return at which to stop early (none: off). Stop once an evaluation from frame 0 tracks
    every frame of the evaluated clip(s) with at least this normalized return (none: train for
    --timesteps)."""
    init: Path | None = None
    """Start from a trained policy (a run folder, e.g. models/tracker). Its weights and observation
    normalisation are loaded; its env and ppo settings are the defaults of this run's."""
    retarget_workers: int = 2
    """Processes that retarget --clips without qpos."""
    out: Path | None = None
    """Run folder (none: runs/<clip stem> under the current directory)."""
    timesteps: int = 5_000_000
    """Total environment samples to train for. With --resume: the total, counting earlier ones."""
    max_wall_s: float | None = None
    """Wall-time limit of this process (s); none: no limit. Stop after this many seconds of wall time in
    this process, even before --timesteps, writing the final model, statistics and checkpoint (--resume
    continues, and may give a new limit). None: no limit. The learning-rate schedule still runs over
    --timesteps unless it is "linear-wall"."""
    envs: int = 16
    """Parallel environments. An imitation.vec_env.WorkerVecEnv over --workers processes, the policy acting
    in them (imitation.ppo); a DummyVecEnv in-process when 1."""
    workers: int = 2
    """Processes that step the environments. Each holds envs / workers of them, pinned to a CPU, and steps
    them as one batch."""
    seed: int = 0
    """Seed of PPO, the environments and the evaluation env. Env i gets seed + i."""
    resume: bool = False
    """Continue the run in --out from its latest checkpoint. The run keeps its saved config."""
    checkpoint_every: int = 100_000
    """Samples between checkpoints. A checkpoint holds the model and the VecNormalize statistics."""
    eval_every: int = 20_000
    """Samples between evaluations. Each is deterministic, from the clip start, on a separate env; each
    adds a point to learning_curve.csv and best/ keeps the best model."""
    eval_episodes: int = 1
    """Episodes per evaluation. From frame 0 with a deterministic policy, 1 is enough."""
    torch_threads: int = 2
    """Torch threads of the learner in the PPO update. The environment processes are idle then;
    collection runs the policy on one thread, beside the environment processes."""
    progress_bar: bool = True
    """Show a progress bar (tqdm/rich)."""
    tensorboard: bool = True
    """Write tensorboard logs to <run>/tb."""
    env: EnvConfig = field(default_factory=EnvConfig)
    """Environment settings."""
    ppo: PPOConfig = field(default_factory=PPOConfig)
    """PPO settings."""

    def speeds_by_content(self) -> dict[str, tuple[float, ...]]:
        """content_speeds parsed: {content: its factors, in the given order}."""
        out: dict[str, tuple[float, ...]] = {}
        for item in self.content_speeds:
            content, sep, factor = str(item).partition("=")
            try:
                value = float(factor)
            except ValueError:
                value = None
            if not sep or not content or value is None:
                raise ImitationConfigError(f"a content speed is CONTENT=FACTOR (e.g. run=1.2), got {item!r}")
            if value in out.get(content, ()):
                raise ImitationConfigError(f"content speed {item!r} is given twice")
            out[content] = (*out.get(content, ()), value)
        return out

    def __post_init__(self) -> None:
        if self.timesteps < 1 or self.envs < 1 or self.workers < 1:
            raise ImitationConfigError(f"timesteps, envs and workers must be >= 1, got {self.timesteps}, {self.envs}, {self.workers}")
        if self.checkpoint_every < 1 or self.eval_every < 1 or self.eval_episodes < 1:
            raise ImitationConfigError("checkpoint_every, eval_every and eval_episodes must be >= 1")
        if self.max_wall_s is not None and not self.max_wall_s > 0:
            raise ImitationConfigError(f"max_wall_s must be > 0 seconds (or none), got {self.max_wall_s}")
        if self.ppo.learning_rate_schedule == "linear-wall" and self.max_wall_s is None:
            raise ImitationConfigError("ppo learning_rate_schedule 'linear-wall' decays over the --max-wall-s limit: give one, "
                                       "or choose 'linear' or 'constant'")
        if self.torch_threads < 1:
            raise ImitationConfigError(f"torch_threads must be >= 1, got {self.torch_threads}")
        if self.clip is not None and self.clips:
            raise ImitationConfigError("give --clip (one clip) or --clips (many), not both")
        if self.eval_clips < 1 or self.retarget_workers < 1:
            raise ImitationConfigError("eval_clips and retarget_workers must be >= 1")
        if any(not (math.isfinite(v) and v > 0) for v in self.speeds) or len(set(self.speeds)) != len(self.speeds) or 1.0 in self.speeds:
            raise ImitationConfigError(f"speeds must be distinct factors > 0 other than 1 (the clips themselves), got {list(self.speeds)}")
        speeds_by_content = self.speeds_by_content()
        if any(not (math.isfinite(v) and v > 0) or v == 1.0 or v in self.speeds for vs in speeds_by_content.values() for v in vs):
            raise ImitationConfigError(f"content speeds must be factors > 0 other than 1 and other than --speeds {list(self.speeds)}, "
                                       f"got {list(self.content_speeds)}")
        if (self.speeds or self.content_speeds) and not self.clips:
            raise ImitationConfigError("speeds time-scale the --clips library; give --clips")
        if self.ppo.normalize_rewards and self.envs > 1:
            raise ImitationConfigError("ppo normalize_rewards is not supported with envs > 1: the policy acts in the environment "
                                       "workers (imitation.ppo), which do not normalise rewards; use --envs 1 or leave it off")
        require_choice(self.split, Split, "split")
        object.__setattr__(self, "content", _split_commas(self.content))
        object.__setattr__(self, "style", _split_commas(self.style))


def _split_commas(values: tuple[str, ...]) -> tuple[str, ...]:
    """("walk,run", "wave") -> ("walk", "run", "wave")."""
    return tuple(v.strip() for value in values for v in value.split(",") if v.strip())


@renamed(start_noise_radps="start_velocity_noise_radps")  # one name with EnvConfig's (issue 49)
@dataclass(frozen=True)
class EvalConfig:
    """`python -m imitation.evaluate RUN`: deterministic rollouts of a trained policy."""

    clip: Path | None = None
    """Evaluate on this clip file or clip library instead of the run's own clips (any clip;
    retargeted on the fly when it has no qpos)."""
    episodes: int = 1
    """Episodes to roll out per clip (from frame 0 they are all the same; use --random-start or
    --start-velocity-noise-radps to vary)."""
    random_start: bool = False
    """Start each episode at a random reference frame (RSI) instead of frame 0."""
    start_velocity_noise_radps: float = 0.0
    """Add Gaussian noise of this standard deviation (rad/s) to every hinge's velocity at each start
    (EnvConfig.start_velocity_noise_radps), so that episodes from frame 0 differ: with --episodes N,
    the success rate over N starts that differ by a negligible amount instead of one draw."""
    model: ModelChoice = "final"
    """Which weights: "final" (end of training), "best" (best evaluation), "latest" (checkpoint)."""
    deterministic: bool = True
    """Use the policy's mean action."""
    seed: int = 0
    """Seed of the start frames (with --random-start) and of a stochastic policy."""
    video: Path | None = None
    """Write an .mp4 of the policy's humanoid (left) and the reference (right), first episode."""
    video_width: int = 480
    """Width of each of the two video panels (pixels)."""
    video_height: int = 480
    """Height of the video (pixels)."""
    json: Path | None = None
    """Write the metrics (per episode and mean) to this JSON file."""
    simulated: Path | None = None
    """Write the first episode's simulated motion as a clip file (.npz: qpos, qvel, the humanoid's body positions)."""

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ImitationConfigError(f"episodes must be >= 1, got {self.episodes}")
        if not (math.isfinite(self.start_velocity_noise_radps) and self.start_velocity_noise_radps >= 0):
            raise ImitationConfigError(f"start_velocity_noise_radps must be finite and >= 0 (0: exact starts), got {self.start_velocity_noise_radps}")
        require_choice(self.model, ModelChoice, "model")
        if self.video_width < 16 or self.video_height < 16:
            raise ImitationConfigError("video_width and video_height must be >= 16 pixels")
