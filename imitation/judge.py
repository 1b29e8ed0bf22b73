"""A physics verdict on one clip: does a tracking policy perform it from frame 0?

    judge = TrackerJudge(Path("models/tracker"))
    verdict = judge.verdict(clip, until_frame=150)   # Verdict(frames_tracked=..., passed=...)

The policy (a run folder of python -m imitation.train, e.g. the shipped general tracker) is loaded
once; each verdict retargets the clip onto the humanoid when it has no qpos, rolls the policy out
deterministically from frame 0 with the observation normalisation it was trained with, and stops at
`until_frame` or at the first early termination (the tracking env's: the humanoid more than
termination_distance_m from the reference, a non-foot body on the ground, unstable physics).
imitation.generate (the physics-checked generation) draws references again until such a verdict passes.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosmo.data.clip import Clip
from imitation.clip_source import ensure_retargeted
from imitation.env import TrackingEnv

EARLY = ("distance", "ground_contact", "unstable")
"""Terminations that end an episode before the clip does."""


def track(env: TrackingEnv, policy, start_frame: int, until_frame: int, clip: int | None = None, seed: int = 0) -> tuple[int, str, list[float]]:
    """A deterministic rollout of `policy` (imitation.evaluate.LoadedPolicy) on the env's clip `clip`
    (its only one when None) from `start_frame` until the reference reaches `until_frame`, the clip
    ends or the episode terminates early: (steps taken, the terminating step included; '' (reached
    until_frame), 'clip_end' or the early termination; the steps' rewards). `seed`: the reset's (it
    draws the start state's perturbation when the env's config has one)."""
    options = {"start_frame": start_frame} if clip is None else {"clip": clip, "start_frame": start_frame}
    obs, _ = env.reset(seed=seed, options=options)
    rewards, frame = [], start_frame
    while frame < until_frame:
        obs, reward, terminated, truncated, info = env.step(policy.act(obs))
        rewards.append(reward)
        if terminated:
            return len(rewards), info["tracking"]["termination"], rewards
        frame = int(info["frame"])
        if truncated:
            return len(rewards), "clip_end", rewards
    return len(rewards), "", rewards


def frames_from_zero(env: TrackingEnv, policy, until_frame: int, seed: int = 0) -> tuple[int, str, list[float]]:
    """track from frame 0, as (the last reference frame reached without early termination, why it
    stopped, the steps' rewards): an early termination's own step does not count."""
    steps, termination, rewards = track(env, policy, 0, until_frame, seed=seed)
    return (steps - 1 if termination in EARLY else steps), termination, rewards


@dataclass(frozen=True)
class Verdict:
    """How far a deterministic rollout from frame 0 tracked a clip."""

    frames_tracked: int
    """The last reference frame reached without early termination (until_frame when it got there)."""
    until_frame: int
    """The frame the rollout had to reach (at most the clip's last)."""
    termination: str
    """Why it stopped: '' (reached until_frame), 'clip_end', 'distance', 'ground_contact' or 'unstable' (followed
    by "(perturbed start, seed N)" when a perturbed rollout stopped first)."""
    mean_reward: float
    """Mean per-step tracking reward over the steps taken (0-1), of the rollout from the exact state."""
    perturbed_frames: tuple[int, ...] = ()
    """Frames tracked by each rollout from a perturbed frame-0 state (TrackerJudge.perturbed); `frames_tracked`
    is the least of all rollouts, so a draw passes only when every one does."""

    @property
    def passed(self) -> bool:
        return self.frames_tracked >= self.until_frame

    def as_dict(self) -> dict:
        return {**dataclasses.asdict(self), "perturbed_frames": list(self.perturbed_frames), "passed": self.passed}


class TrackerJudge:
    """A tracking policy loaded once, giving Verdicts on clips (module docstring). With `perturbed` > 0,
    each verdict also rolls the policy out that many times more from frame-0 states whose hinge
    velocities are perturbed by `start_noise_radps` (EnvConfig.start_velocity_noise_radps; resets
    seeded 1..perturbed, so a verdict is still deterministic), and a clip passes only when every
    rollout does: one exact rollout can pass on a knife edge (the demo's clip, passed exactly, finished
    none of 10 rollouts perturbed by 0.02 rad/s)."""

    def __init__(self, tracker: Path, candidates: int = 16, perturbed: int = 0, start_noise_radps: float = 0.02):
        from imitation.evaluate import load_policy

        if candidates < 1:
            raise ValueError(f"candidates must be >= 1, got {candidates}")
        if perturbed < 0:
            raise ValueError(f"perturbed rollouts must be >= 0, got {perturbed}")
        if perturbed > 0 and not start_noise_radps > 0:
            raise ValueError(f"perturbed rollouts need a start noise > 0 rad/s, got {start_noise_radps}")
        self.candidates, self.perturbed, self.start_noise_radps = candidates, perturbed, start_noise_radps
        self.policy = load_policy(tracker)
        self.env_config = self.policy.train_config.env.for_evaluation()
        self.perturbed_config = self.policy.train_config.env.for_evaluation(start_velocity_noise_radps=start_noise_radps)

    def verdict(self, clip: Clip, until_frame: int | None = None) -> Verdict:
        """Roll the policy out on `clip` from frame 0 up to `until_frame` (default: the clip's last frame)."""
        clip = ensure_retargeted(clip)  # once, for the exact and the perturbed rollouts
        env = TrackingEnv(clip=clip, config=self.env_config)
        try:
            self.policy.require_fits(env)
            last = env.reference.n_frames - 1
            until = last if until_frame is None else int(np.clip(until_frame, 1, last))
            frames, termination, rewards = frames_from_zero(env, self.policy, until)
        finally:
            env.close()
        perturbed, worst, reason = [], frames, termination
        if self.perturbed and frames >= until:  # a draw that fails exactly fails anyway
            noisy = TrackingEnv(clip=clip, config=self.perturbed_config)
            try:
                for seed in range(1, self.perturbed + 1):
                    n, why, _ = frames_from_zero(noisy, self.policy, until, seed)
                    perturbed.append(n)
                    if perturbed[-1] < worst:
                        worst, reason = perturbed[-1], f"{why} (perturbed start, seed {seed})"
                    if perturbed[-1] < until:
                        break
            finally:
                noisy.close()
        return Verdict(worst, until, reason, float(np.mean(rewards)) if rewards else 0.0, tuple(perturbed))
