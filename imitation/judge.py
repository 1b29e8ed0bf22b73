"""A physics verdict on one clip: does a tracking policy perform it from frame 0?

    judge = TrackerJudge(Path("models/tracker"))
    verdict = judge.verdict(clip, until_frame=150)   # Verdict(frames_tracked=..., passed=...)

The policy (a run folder of python -m imitation.train, e.g. the shipped general tracker) is loaded
once; each verdict retargets the clip onto the humanoid when it has no qpos, rolls the policy out
deterministically from frame 0 with the observation normalisation it was trained with, and stops at
`until_frame` or at the first early termination (the tracking env's: the humanoid more than
termination_distance_m from the reference, a non-foot body on the ground, unstable physics).
cosmo.generate's --physics-check draws references again until such a verdict passes.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosmo.data.clip import Clip
from imitation.env import TrackingEnv

EARLY = ("distance", "ground_contact", "unstable")
"""Terminations that end an episode before the clip does."""


def track(env: TrackingEnv, policy, start_frame: int, until_frame: int, clip: int | None = None) -> tuple[int, str, list[float]]:
    """A deterministic rollout of `policy` (imitation.evaluate.LoadedPolicy) on the env's clip `clip`
    (its only one when None) from `start_frame` until the reference reaches `until_frame`, the clip
    ends or the episode terminates early: (steps taken, the terminating step included; '' (reached
    until_frame), 'clip_end' or the early termination; the steps' rewards)."""
    options = {"start_frame": start_frame} if clip is None else {"clip": clip, "start_frame": start_frame}
    obs, _ = env.reset(seed=0, options=options)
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


@dataclass(frozen=True)
class Verdict:
    """How far a deterministic rollout from frame 0 tracked a clip."""

    frames_tracked: int
    """The last reference frame reached without early termination (until_frame when it got there)."""
    until_frame: int
    """The frame the rollout had to reach (at most the clip's last)."""
    termination: str
    """Why it stopped: '' (reached until_frame), 'clip_end', 'distance', 'ground_contact' or 'unstable'."""
    mean_reward: float
    """Mean per-step tracking reward over the steps taken (0-1)."""

    @property
    def passed(self) -> bool:
        return self.frames_tracked >= self.until_frame

    def as_dict(self) -> dict:
        return {**dataclasses.asdict(self), "passed": self.passed}


class TrackerJudge:
    """A tracking policy loaded once, giving Verdicts on clips (module docstring)."""

    def __init__(self, tracker: Path, candidates: int = 16):
        from imitation.evaluate import load_policy

        if candidates < 1:
            raise ValueError(f"candidates must be >= 1, got {candidates}")
        self.candidates = candidates
        self.policy = load_policy(tracker)
        self.env_config = self.policy.train_config.env.for_evaluation()

    def verdict(self, clip: Clip, until_frame: int | None = None) -> Verdict:
        """Roll the policy out on `clip` from frame 0 up to `until_frame` (default: the clip's last frame)."""
        env = TrackingEnv(clip=clip, config=self.env_config)
        try:
            self.policy.require_fits(env)
            last = env.reference.n_frames - 1
            until = last if until_frame is None else int(np.clip(until_frame, 1, last))
            steps, termination, rewards = track(env, self.policy, 0, until)
            frames = steps - 1 if termination in EARLY else steps
            return Verdict(frames, until, termination, float(np.mean(rewards)) if rewards else 0.0)
        finally:
            env.close()
