"""Typed configs of the tracking environment, PPO, training and evaluation (one docstring a field).

Defaults of PPO and the action scale were picked by 60k-sample runs on the Bandai walk (2 envs,
this 2-core machine; eval return from the clip start at 60k samples, learning rate 1e-4 / 5 epochs:
0.090, 3e-4 / 5 epochs: 0.113, 3e-4 / 10 epochs: 0.117 (ahead all along), log_std_init -1.0
instead of -1.5: 0.109, residual scale 0.15 rad instead of 0.3: 0.084). Short runs: they rank
the early learning speed, not the final tracking quality. The learning rate then changed on a
long run (benchmarks/results/ppo_settings.md, same walk): constant 3e-4 tracked the whole clip
from frame 0 at best with return 0.60 and its training return declined after 1.3M samples (2.25M
run); 1e-4 decayed linearly to 0 over the run reached return 0.70 with the whole clip tracked at
0.6M samples.

The command lines build them with `cosmo.dataclass_cli` (`--timesteps`, `--env.future-frames`,
`--ppo.learning-rate`, ...); a training run writes the resolved `TrainConfig` to its folder
(`config.json`), and evaluation and `--resume` read it back from there.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args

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
    """Reference frames in the observation, as offsets (frames ahead of the current one, >= 1)."""
    action_mode: ActionMode = "residual"
    """"residual": PD targets = the next reference frame's hinge angles + residual_scale_rad x
    action; "absolute": the action in [-1, 1] spans each actuator's ctrlrange. Targets are clipped
    into ctrlrange either way."""
    residual_scale_rad: float = 0.3
    """Residual of an action of 1 (rad), for action_mode "residual"."""
    velocity_feedforward: bool = False
    """Action_mode "residual": each PD target also leads the reference by lead_s x the reference's
    hinge velocity at the target frame, lead_s = (actuator kv + joint damping) / kp (0.1 s for the
    humanoid's servos), so that the servo is damped towards the reference's velocity instead of towards
    rest: force = kp (q_ref - q) + (kv + damping)(qdot_ref - qdot) + kp x residual, within the same
    forcerange. Without it the damping alone holds a joint moving at qdot about 0.1 s x qdot behind
    its target, 0.3 rad (the whole residual range) at 3 rad/s, which the knees of the D_T walks exceed
    on 25-54 % of their frames, by style (benchmarks/results/servo_lag.md)."""
    random_start: bool = True
    """Reference state initialisation: reset at a uniformly drawn frame (else at frame 0)."""
    termination_distance_m: float = 0.5
    """Early termination when the mean distance of the 21 bodies to the reference exceeds this (m)."""
    terminate_on_ground_contact: bool = True
    """Early termination when a geom other than the feet' (ankle, toe) touches the floor."""
    physics_hz: int = 300
    """Physics rate (the model's timestep is set to 1 / physics_hz; the model file says 300 Hz); the
    control rate is the clip's frame rate, so each step runs physics_hz / fps substeps (a whole
    number). 150 Hz was measured and not taken: it gave 2-10 % more PPO samples/s in two
    runs of benchmarks/results/env_speed.md and halves the accuracy of the PD-driven physics."""
    contact_check: ContactCheck = "control_step"
    """When the forbidden ground contact is checked: "substep" (after every physics substep, a
    Python loop over them) or "control_step" (once per control step, the substeps run in C by
    mujoco.mj_step(model, data, nstep))."""
    clip_sampling: ClipSampling = "length"
    """With several clips and random starts, how an episode's clip is drawn: "length" (in
    proportion to its starting frames: every frame of the library equally likely) or "failure"
    (that, times the clip's running early-termination rate plus failure_floor: PHC's prioritised
    sampling, hard clips more often)."""
    failure_floor: float = 0.1
    """"failure" sampling: added to every clip's failure rate, so mastered clips keep being drawn."""
    failure_ema: float = 0.05
    """"failure" sampling: weight of the newest episode in a clip's running failure rate."""
    failure_stats: FailureStats = "env"
    """Over whose episodes the running failure rates of "failure" clip and start sampling are kept:
    "env" (each environment its own) or "worker" (the environments of one worker process share one
    table, as PHC keeps one for all of its envs). With 16 envs on the 273 D_T walks and turns a
    4.5M-sample training ends about 60k episodes: some 14 per clip and environment, 1-2 per start
    bin, so at failure_ema 0.05 a clip failed every time reads 0.51 at the end ("env"); a worker of
    8 envs sees 8 times as many episodes of each clip and bin. "worker" needs the batched step
    (TrainConfig.batched_step)."""
    start_sampling: StartSampling = "uniform"
    """With random starts, how an episode's start frame is drawn within its clip: "uniform", or
    "failure": the clip cut into bins of start_bin_frames, each drawn in proportion to its frames
    times (failure_floor + its running rate of episodes started in it that terminated early within
    start_horizon_frames; EMA weight failure_ema), then a frame uniformly within it. The stretches
    the policy falls in are practised more: a 480-frame clip that it always falls in 30 frames
    into is otherwise started there on 6 % of the episodes."""
    start_bin_frames: int = 30
    """"failure" start sampling: frames per bin."""
    start_horizon_frames: int = 60
    """"failure" start sampling: an episode counts as a failure of its start bin if it terminates
    early within this many frames of its start."""
    push_interval_s: float | None = None
    """Robustness training: a random horizontal kick to the root's velocity about every this many
    seconds (each wait drawn uniformly in [0.5, 1.5] x this from the episode's start or the last
    kick); None: no kicks. Evaluations never kick (EnvConfig.for_evaluation): they judge the policy on
    the clip alone."""
    push_velocity_mps: float = 0.4
    """Largest change of the root's horizontal velocity a kick gives (m/s; direction uniform,
    magnitude uniform in [0, this])."""
    start_velocity_noise_radps: float = 0.0
    """Standard deviation (rad/s) of Gaussian noise added to every hinge's velocity at reset (the
    root's velocity is kept); 0: each episode starts exactly in the reference's state. Evaluations set
    it themselves (EnvConfig.for_evaluation; imitation.evaluate --start-noise-radps): one deterministic
    rollout from frame 0 is a single draw of an outcome that can turn on less than this, so rollouts
    from starts perturbed by a negligible amount tell how often a policy finishes a clip."""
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
                                       f"{self.start_bin_frames} and {self.start_horizon_frames}")  # fmt: skip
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
    """Adam learning rate (at the start of training, see learning_rate_schedule)."""
    learning_rate_schedule: LearningRateSchedule = "linear"
    """"constant"; "linear": decays linearly from learning_rate to 0 over the run's --timesteps
    (stable-baselines3's progress_remaining; a resumed run continues the decay over its new total);
    or "linear-wall": decays linearly to 0 at whichever end the run reaches first, its --timesteps or
    its --max-wall-s limit (the remaining fraction is the smaller of the samples' and the wall
    clock's; a resumed run decays from where it stands over its new limit). Needs --max-wall-s: a
    budgeted run then ends annealed instead of stopping mid-schedule."""
    desired_kl: float | None = None
    """KL-adaptive learning rate (as rsl_rl's "adaptive" schedule and rl_games' do, which PHC and
    MimicKit's Isaac Lab configs train with): after every update the policy's mean approximate KL
    divergence from the one that collected the rollout, over the whole rollout, scales a factor on the
    scheduled learning rate: divided by 1.5 above 2 x desired_kl, multiplied by 1.5 below half of it,
    kept within [0.001, 1] (the schedule's rate is the most it reaches). None: the schedule alone.
    Without it the recipe's updates move the policy by an approximate KL of 0.2-1.9 per rollout, with
    55-85 % of the samples outside PPO's clip range (the seed-1 runs' tensorboard logs,
    train/approx_kl and train/clip_fraction), where PPO is usually run near 0.01. Probe (seed 1, the
    273 D_T walks and turns, the recipe base's env settings, constant lr 1e-4, 300k samples each): at
    0.02 the factor settled at 0.198 within 4 updates, the updates' KL at 0.03-0.034 and the clipped
    share at 0.24-0.31 (without: 0.15-0.43 and 0.55-0.69), and it learned as fast per sample: training
    return 0.312 against 0.322, frame-0 return on the 8 evaluation clips 0.149 against 0.137."""
    n_steps: int = 128
    """Steps collected per environment between updates (the rollout is n_steps x envs samples:
    2048 with the default 16 environments)."""
    batch_size: int = 512
    """Minibatch size (samples)."""
    n_epochs: int = 10
    """Passes over each rollout. 5 epochs give 15-20 % more samples/s but learn the walk markedly slower
    per sample (benchmarks/results/env_speed_curves.md, 400k samples each: with 150 Hz, training
    return 0.19 against 0.30 for 10 epochs at 300 Hz)."""
    gamma: float = 0.95
    """Discount factor (DeepMimic: 0.95; 30 Hz control, a horizon of about 20 steps = 0.7 s)."""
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
    """Initial log standard deviation of the Gaussian policy (-1.5: sigma 0.22 of an action unit)."""
    normalize_observations: bool = True
    """Running mean/std normalisation of observations (VecNormalize, saved with the run)."""
    normalize_rewards: bool = False
    """VecNormalize reward scaling (the tracking reward is already in [0, 1])."""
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
    """Clip file (.npz) to track; retargeted onto the humanoid first when it has no qpos.
    One of --clip or --clips is required unless --resume, which reads them from the run folder."""
    clips: tuple[Path, ...] = ()
    """Many clips for one policy: motion dataset files (filtered by --content, --style, --split),
    folders of clip files, clip files or clip libraries; retargeted once into the run's library."""
    content: tuple[str, ...] = ()
    """--clips datasets: content labels to keep (several, or comma-separated: walk,walk-turn-left)."""
    style: tuple[str, ...] = ()
    """--clips datasets: style labels to keep (several, or comma-separated; none: every style)."""
    split: Split = "train"
    """--clips datasets: "train" (D_T), "fit" (D_T without its validation takes), "val" (those takes:
    one whole take of every content and style of D_T, cosmo.data.split.validation_takes), "ref" (D_R,
    the held-out bank) or "all"."""
    mirror: bool = False
    """--clips: also train on every clip's left-right mirror image (imitation.library.mirrored,
    named NAME_mirror, retargeted like the others): twice the motion, both handednesses of every gait."""
    speeds: tuple[float, ...] = ()
    """--clips: also train on every clip played this many times as fast, one copy per factor
    (imitation.library.time_scaled: the same path at that cadence; named NAME_x<factor>, retargeted
    like the others; with --mirror their mirror images too). None: the clips at their own speed."""
    eval_clips: int = 8
    """--clips: how many of the library's clips (evenly spread) the periodic evaluation tracks
    from frame 0 (each --eval-episodes times)."""
    target_return: float | None = None
    """Stop once an evaluation from frame 0 tracks every frame of the evaluated clip(s) with at
    least this normalized return (none: train for --timesteps)."""
    init: Path | None = None
    """Start from a trained policy (a run folder, e.g. models/tracker): its weights and observation
    normalisation; its env and ppo settings are the defaults of this run's."""
    retarget_workers: int = 2
    """Processes that retarget --clips without qpos."""
    out: Path | None = None
    """Run folder (default: runs/<clip stem> under the current directory)."""
    timesteps: int = 5_000_000
    """Total environment samples to train for (with --resume: the total, counting earlier ones)."""
    max_wall_s: float | None = None
    """Stop training after this many seconds of wall time in this process, even before --timesteps
    (the final model, statistics and checkpoint are written as at the end; --resume continues from
    there; --resume may give it a new limit). None: no limit. The learning-rate schedule still runs
    over --timesteps."""
    envs: int = 16
    """Parallel environments (imitation.vec_env.WorkerVecEnv over --workers processes; DummyVecEnv
    in-process when 1)."""
    workers: int = 2
    """Processes that step the environments (each holds envs / workers of them, pinned to a CPU)."""
    env_groups: int = 1
    """Groups of environments stepped in turn (imitation.pipelined_ppo, double-buffered sampling):
    with 2 the policy acts on one group's observations while the workers step the other. 1: the
    synchronous collection of stable-baselines3. Not the default: on 2 cores it was 2 % faster on
    average over eight paired runs (from -15 % to +21 %; benchmarks/results/env_speed.md), because
    the learner then takes its CPU from a worker; with the batched step it was 6 % slower (1038 against
    1099 samples/s, 2026-12-18). Capped at the environments of one worker."""
    batched_step: bool = True
    """Step each worker's environments as one batch (imitation.tracking_vec_env.TrackingVecEnv:
    the physics env by env, the PD targets, reward and observation once for all of them): the same
    observations, rewards and episodes as stepping them one at a time (False), with less Python
    per step. Only with --envs > 1 (one env runs in-process, unbatched)."""
    act_in_workers: bool = True
    """Collect each rollout inside the environment workers with the policy acting there
    (imitation.worker_actor_ppo.WorkerActorPPO: one message per worker and rollout instead of a
    round trip per control step), or with the learner acting on every step (False, PipelinedPPO).
    Observations are normalised with the statistics of the rollout's start (updated after it with
    the same observations); its 400k-sample learning curve on the walk matches the learner's
    (benchmarks/results/env_speed_curves_act_in_workers.md). Only with --envs > 1; with --env-groups > 1 it
    replaces the double-buffered collection."""
    seed: int = 0
    """Seed of PPO, the environments (env i gets seed + i) and the evaluation environment."""
    resume: bool = False
    """Continue the run in --out from its latest checkpoint, with its saved config."""
    checkpoint_every: int = 100_000
    """Samples between checkpoints (model + VecNormalize statistics)."""
    eval_every: int = 20_000
    """Samples between evaluations (deterministic, from the clip start, on a separate env); each
    adds a point to learning_curve.csv and best/ keeps the best model."""
    eval_episodes: int = 1
    """Episodes per evaluation (from frame 0 with a deterministic policy, 1 is enough)."""
    torch_threads: int = 2
    """torch threads of the learner during the PPO update (the environment processes are idle
    then); collection runs the policy on one thread, beside the environment processes."""
    progress_bar: bool = True
    """Show a progress bar (tqdm/rich)."""
    tensorboard: bool = True
    """Write tensorboard logs to <run>/tb."""
    env: EnvConfig = field(default_factory=EnvConfig)
    """Environment settings."""
    ppo: PPOConfig = field(default_factory=PPOConfig)
    """PPO settings."""

    def __post_init__(self) -> None:
        if self.timesteps < 1 or self.envs < 1 or self.workers < 1 or self.env_groups < 1:
            raise ImitationConfigError(f"timesteps, envs, workers and env_groups must be >= 1, got {self.timesteps}, {self.envs}, "
                                       f"{self.workers}, {self.env_groups}")  # fmt: skip
        if self.checkpoint_every < 1 or self.eval_every < 1 or self.eval_episodes < 1:
            raise ImitationConfigError("checkpoint_every, eval_every and eval_episodes must be >= 1")
        if self.max_wall_s is not None and not self.max_wall_s > 0:
            raise ImitationConfigError(f"max_wall_s must be > 0 seconds (or none), got {self.max_wall_s}")
        if self.ppo.learning_rate_schedule == "linear-wall" and self.max_wall_s is None:
            raise ImitationConfigError("ppo learning_rate_schedule 'linear-wall' decays over the --max-wall-s limit: give one, "
                                       "or choose 'linear' or 'constant'")  # fmt: skip
        if self.torch_threads < 1:
            raise ImitationConfigError(f"torch_threads must be >= 1, got {self.torch_threads}")
        if self.clip is not None and self.clips:
            raise ImitationConfigError("give --clip (one clip) or --clips (many), not both")
        if self.eval_clips < 1 or self.retarget_workers < 1:
            raise ImitationConfigError("eval_clips and retarget_workers must be >= 1")
        if any(not (math.isfinite(v) and v > 0) for v in self.speeds) or len(set(self.speeds)) != len(self.speeds) or 1.0 in self.speeds:
            raise ImitationConfigError(f"speeds must be distinct factors > 0 other than 1 (the clips themselves), got {list(self.speeds)}")
        if self.speeds and not self.clips:
            raise ImitationConfigError("speeds time-scale the --clips library; give --clips")
        if self.env.failure_stats == "worker" and self.envs > 1 and not self.batched_step:
            raise ImitationConfigError("env failure_stats 'worker' pools the failure rates of each worker's batch of environments: "
                                       "it needs batched_step (or failure_stats 'env')")  # fmt: skip
        require_choice(self.split, Split, "split")
        object.__setattr__(self, "content", _split_commas(self.content))
        object.__setattr__(self, "style", _split_commas(self.style))


def _split_commas(values: tuple[str, ...]) -> tuple[str, ...]:
    """("walk,run", "wave") -> ("walk", "run", "wave")."""
    return tuple(v.strip() for value in values for v in value.split(",") if v.strip())


@dataclass(frozen=True)
class EvalConfig:
    """`python -m imitation.evaluate RUN`: deterministic rollouts of a trained policy."""

    clip: Path | None = None
    """Evaluate on this clip file or clip library instead of the run's own clips (any clip;
    retargeted on the fly when it has no qpos)."""
    episodes: int = 1
    """Episodes to roll out per clip (from frame 0 they are all the same; use --random-start or
    --start-noise-radps to vary)."""
    random_start: bool = False
    """Start each episode at a random reference frame (RSI) instead of frame 0."""
    start_noise_radps: float = 0.0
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
        if not (math.isfinite(self.start_noise_radps) and self.start_noise_radps >= 0):
            raise ImitationConfigError(f"start_noise_radps must be finite and >= 0 (0: exact starts), got {self.start_noise_radps}")
        require_choice(self.model, ModelChoice, "model")
        if self.video_width < 16 or self.video_height < 16:
            raise ImitationConfigError("video_width and video_height must be >= 16 pixels")
