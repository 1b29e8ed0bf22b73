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
from imitation.errors import RunFolderError
from imitation.run_folder import RunFolder, read_run_config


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
        from stable_baselines3 import PPO

        from imitation.evaluate import load_obs_normalizer

        if candidates < 1:
            raise ValueError(f"candidates must be >= 1, got {candidates}")
        run = RunFolder(Path(tracker).resolve())
        train_config, _ = read_run_config(run)
        model_path, stats_path = run.model_files("final")
        self.tracker = run.root
        self.candidates = candidates
        self.env_config = dataclasses.replace(train_config.env, random_start=False)
        self.model = PPO.load(str(model_path), device="cpu")
        self.stats = load_obs_normalizer(stats_path)

    def verdict(self, clip: Clip, until_frame: int | None = None) -> Verdict:
        """Roll the policy out on `clip` from frame 0 up to `until_frame` (default: the clip's last frame)."""
        env = TrackingEnv(clip=clip, config=self.env_config)
        try:
            if env.observation_space.shape != self.model.observation_space.shape:
                raise RunFolderError(
                    f"{self.tracker} expects observations of shape {self.model.observation_space.shape}, "
                    f"its environment gives {env.observation_space.shape}"
                )
            last = env.reference.n_frames - 1
            until = last if until_frame is None else int(np.clip(until_frame, 1, last))
            obs, _ = env.reset(seed=0, options={"start_frame": 0})
            rewards, termination, frame = [], "", 0
            while frame < until:
                action, _ = self.model.predict(self.stats.normalize_obs(obs[None]), deterministic=True)
                obs, reward, terminated, truncated, info = env.step(action[0])
                rewards.append(reward)
                if terminated:
                    termination = info["tracking"]["termination"]
                    break
                frame = int(info["frame"])
                if truncated:
                    termination = "clip_end"
                    break
            return Verdict(frame, until, termination, float(np.mean(rewards)) if rewards else 0.0)
        finally:
            env.close()
