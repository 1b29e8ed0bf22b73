"""Training callbacks: tracking statistics of the training episodes, the learning-curve CSV and the
VecNormalize statistics that go with the best model."""

from __future__ import annotations

import csv
import os
import time
from pathlib import Path

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback
from stable_baselines3.common.vec_env import VecNormalize

from cosmo.data.atomic import atomic_path

CURVE_COLUMNS: tuple[str, ...] = (
    "samples",
    "wall_s",
    "eval_normalized_return",
    "eval_normalized_length",
    "train_normalized_return",
    "train_normalized_length",
    "train_success_rate",
    "train_episodes",
)


class TrainingEpisodeStats(BaseCallback):
    """Collects info["tracking"] of the training environments' finished episodes (RSI starts) and
    logs their means to tensorboard at each rollout's end."""

    def __init__(self) -> None:
        super().__init__()
        self.pending: list[dict] = []
        self._since_log: list[dict] = []

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            if "tracking" in info:
                self.pending.append(info["tracking"])
                self._since_log.append(info["tracking"])
        return True

    def _on_rollout_end(self) -> None:
        if self._since_log:
            for key, value in summarize(self._since_log).items():
                self.logger.record(f"tracking_train/{key}", value)
            self._since_log = []

    def take(self) -> list[dict]:
        """The episodes finished since the last call."""
        out, self.pending = self.pending, []
        return out


def summarize(episodes: list[dict]) -> dict[str, float]:
    """Mean normalized return / length and success rate of tracking-metric dicts."""
    if not episodes:
        return {"normalized_return": float("nan"), "normalized_length": float("nan"), "success_rate": float("nan")}
    return {
        "normalized_return": float(np.mean([e["normalized_return"] for e in episodes])),
        "normalized_length": float(np.mean([e["normalized_length"] for e in episodes])),
        "success_rate": float(np.mean([e["success"] for e in episodes])),
    }


class LearningCurveWriter(BaseCallback):
    """Appends a row to the learning-curve CSV after each evaluation (use as EvalCallback's
    callback_after_eval). The evaluation env starts at frame 0 and its rewards are unnormalised,
    so an episode's return / (T - 1) is its normalized return and length / (T - 1) its normalized
    length. The training columns summarise the RSI training episodes since the previous row. With
    `target_return`, the first evaluation that tracks every frame with at least that normalized
    return stops the training (its samples are kept in `reached`). `start_samples`: where a resumed
    run restarts (its checkpoint); rows logged after it, by the training that crashed past that
    checkpoint, are dropped so that the resumed run does not log those samples twice."""

    def __init__(self, csv_path: Path, n_possible_steps: float, train_stats: TrainingEpisodeStats,
                 target_return: float | None = None, start_samples: int = 0) -> None:
        super().__init__()
        self.target_return = target_return
        self.reached: int | None = None
        self.csv_path = Path(csv_path)
        self.n_possible_steps = float(n_possible_steps)
        self.train_stats = train_stats
        self._t0 = time.perf_counter()
        self._wall_offset = 0.0
        if self.csv_path.is_file():  # resumed run: continue the clock and the file from the checkpoint
            rows = read_curve(self.csv_path)
            kept = [r for r in rows if r["samples"] <= start_samples]
            if len(kept) < len(rows):
                write_curve(self.csv_path, kept)
            if kept:
                self._wall_offset = kept[-1]["wall_s"]
        else:
            self.csv_path.parent.mkdir(parents=True, exist_ok=True)
            with self.csv_path.open("w", newline="") as fh:
                csv.writer(fh).writerow(CURVE_COLUMNS)

    def _on_step(self) -> bool:
        parent = self.parent
        if not isinstance(parent, EvalCallback):
            raise TypeError("LearningCurveWriter must be an EvalCallback's callback_after_eval")
        returns = np.asarray(parent.evaluations_results[-1], dtype=np.float64)
        lengths = np.asarray(parent.evaluations_length[-1], dtype=np.float64)
        episodes = self.train_stats.take()
        train = summarize(episodes)
        n_train = len(episodes)
        row = {
            "samples": int(self.num_timesteps),
            "wall_s": self._wall_offset + time.perf_counter() - self._t0,
            "eval_normalized_return": float(returns.mean() / self.n_possible_steps),
            "eval_normalized_length": float(lengths.mean() / self.n_possible_steps),
            "train_normalized_return": train["normalized_return"],
            "train_normalized_length": train["normalized_length"],
            "train_success_rate": train["success_rate"],
            "train_episodes": n_train,
        }
        self.logger.record("tracking_eval/normalized_return", row["eval_normalized_return"])
        self.logger.record("tracking_eval/normalized_length", row["eval_normalized_length"])
        with self.csv_path.open("a", newline="") as fh:
            csv.writer(fh).writerow([row[c] for c in CURVE_COLUMNS])
        if self.target_return is not None and reached_target(row, self.target_return):
            self.reached = row["samples"]
            return False  # EvalCallback stops the training
        return True


def reached_target(row: dict, target_return: float) -> bool:
    """A learning-curve row whose evaluation tracked every frame with at least `target_return`."""
    return row["eval_normalized_length"] >= 1.0 - 1e-9 and row["eval_normalized_return"] >= target_return


class UpdateThreads(BaseCallback):
    """torch on one thread while the environments collect (they hold the other cores), on
    `update_threads` during the PPO update (when they are idle)."""

    def __init__(self, update_threads: int) -> None:
        super().__init__()
        self.update_threads = int(update_threads)

    def _on_rollout_start(self) -> None:
        torch.set_num_threads(1)

    def _on_rollout_end(self) -> None:
        torch.set_num_threads(self.update_threads)

    def _on_step(self) -> bool:
        return True


class WallClockLimit(BaseCallback):
    """Stops training once `limit_s` seconds of wall time have passed since training started (the
    check runs at every environment step's callback: within one step of the limit in process, within
    one rollout's collection when the workers collect it, as imitation.ppo.TrackingPPO replays a
    rollout's callbacks after it comes back)."""

    def __init__(self, limit_s: float, clock=time.perf_counter) -> None:
        super().__init__()
        if not limit_s > 0:
            raise ValueError(f"the wall-clock limit must be > 0 s, got {limit_s}")
        self.limit_s = float(limit_s)
        self.clock = clock
        self.start_s: float | None = None
        self.stopped = False

    def _on_training_start(self) -> None:
        self.start_s = self.clock()

    def _on_step(self) -> bool:
        if self.clock() - self.start_s >= self.limit_s:
            self.stopped = True
            return False
        return True


class EvaluateAtStart(BaseCallback):
    """Runs `evaluation` (the run's EvalCallback) once before the first rollout (put it after the
    EvalCallback in the list), then lets the training env's observation normalisation learn again.
    For a fine-tune or a continuation (--init) train() freezes that normalisation before the first
    reset, so this first evaluation is the init exactly as it was committed (its weights and its
    statistics, to the bit), and best/ starts as that policy: only one that evaluates better
    replaces it. A fine-tune's first updates can unlearn (on the demo's clip the shipped tracker
    tracks every frame, 0.696, and its fine-tune's first evaluation, at 20k samples, 36 % of them),
    and its best is never worse than where it started. When that evaluation already stops the
    training (the target return met: LearningCurveWriter), the training stops at its first step."""

    def __init__(self, evaluation: EvalCallback) -> None:
        super().__init__()
        self.evaluation = evaluation
        self.proceed = True

    def _on_training_start(self) -> None:
        self.proceed = bool(self.evaluation._on_step())  # n_calls is 0: an evaluation is due
        norm = self.model.get_vec_normalize_env()
        if norm is not None:
            norm.training = True

    def _on_step(self) -> bool:
        return self.proceed


class SaveVecNormalize(BaseCallback):
    """Saves the training VecNormalize statistics (use as EvalCallback's callback_on_new_best, so
    best/best_model.zip gets the observation normalisation it was evaluated with)."""

    def __init__(self, path: Path) -> None:
        super().__init__()
        self.path = Path(path)

    def _on_step(self) -> bool:
        env = self.model.get_vec_normalize_env()
        if not isinstance(env, VecNormalize):
            raise TypeError("SaveVecNormalize needs a model trained on a VecNormalize env")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        env.save(str(self.path))
        return True


def read_curve(path: Path) -> list[dict[str, float]]:
    """Rows of a learning-curve CSV as dicts of floats."""
    with Path(path).open(newline="") as fh:
        reader = csv.DictReader(fh)
        if reader.fieldnames is None or tuple(reader.fieldnames) != CURVE_COLUMNS:
            raise ValueError(f"{path}: not a learning-curve CSV (columns {reader.fieldnames}, expected {list(CURVE_COLUMNS)})")
        return [{k: float(v) for k, v in row.items()} for row in reader]


def write_curve(path: Path, rows: list[dict[str, float]]) -> None:
    """Write learning-curve rows as a whole CSV, atomically (the old file stays until the new one is complete)."""
    with atomic_path(path) as tmp, Path(tmp).open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(CURVE_COLUMNS)
        for row in rows:
            writer.writerow([int(row[c]) if c in ("samples", "train_episodes") else row[c] for c in CURVE_COLUMNS])


def best_eval_return(path: Path, n_possible_steps: float) -> float:
    """The best evaluation return (unnormalised, as EvalCallback compares them) of a learning-curve
    CSV, -inf when it has no rows: what a resumed run's EvalCallback must beat to replace best/."""
    rows = read_curve(path) if Path(path).is_file() else []
    return max((r["eval_normalized_return"] * n_possible_steps for r in rows), default=-np.inf)


class AtomicCheckpoint(CheckpointCallback):
    """stable-baselines3's CheckpointCallback (model zip and VecNormalize pickle every `save_freq`
    calls, its file names), each file written beside its name and renamed into place, so that a
    process killed mid-write leaves the previous checkpoints and no partial file under a checkpoint's
    name (imitation.run_folder.RunFolder.latest_checkpoint also skips an unreadable one)."""

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq == 0:
            Path(self.save_path).mkdir(parents=True, exist_ok=True)
            model_path = Path(self._checkpoint_path(extension="zip"))
            partial = model_path.with_name(f".partial_{model_path.name}")
            self.model.save(str(partial))
            os.replace(partial, model_path)
            norm = self.model.get_vec_normalize_env()
            if self.save_vecnormalize and norm is not None:
                stats_path = Path(self._checkpoint_path("vecnormalize_", extension="pkl"))
                partial = stats_path.with_name(f".partial_{stats_path.name}")
                norm.save(str(partial))
                os.replace(partial, stats_path)
        return True
