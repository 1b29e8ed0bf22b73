"""The layout of a training run's folder, and reading/writing its resolved config.

    <run>/config.json                 resolved TrainConfig + the clip's provenance (sha256s)
    <run>/clip.npz                    the clip the run tracks, with its qpos/qvel (retargeted if needed)
    <run>/library.npz                 or, for many clips, all of them retargeted (imitation.library)
    <run>/eval_library.npz            and those the periodic evaluation tracks from frame 0
    <run>/final_model.zip             PPO weights at the end of training
    <run>/vecnormalize.pkl            VecNormalize observation statistics that go with them
    <run>/best/best_model.zip         best deterministic evaluation so far (+ best/vecnormalize.pkl)
    <run>/checkpoints/rl_model_<N>_steps.zip, rl_model_vecnormalize_<N>_steps.pkl
    <run>/learning_curve.csv          one row per evaluation (imitation.callbacks)
    <run>/eval/evaluations.npz        SB3 EvalCallback log
    <run>/tb/                         tensorboard logs
"""

from __future__ import annotations

import json
import pickle
import re
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path

from cosmo.dataclass_cli import from_dict, to_dict
from imitation.config import ModelChoice, TrainConfig
from imitation.errors import ImitationConfigError, RunFolderError

CONFIG_VERSION = 16
#: What each older config.json version lacks, and the value that reproduces how it ran (per section
#: of the train config, None for its top level): version 1 predates ppo.learning_rate_schedule,
#: when the learning rate was always constant; version 2 predates env.physics_hz and
#: env.contact_check (300 Hz, the contact checked every substep); version 4 predates max_wall_s (no limit); version 5
#: predates env.start_sampling (start frames drawn uniformly); version 8 predates env.push_interval_s (no kicks); version 9 predates mirror (no mirror images); version 10 predates speeds (the clips at their own speed); version 11 predates env.failure_stats (each env its own failure rates); version 12 predates env.start_velocity_noise_radps (starts exactly on the reference); version 13 predates ppo.desired_kl (the schedule alone); version 15 predates content_speeds (no extra copies of one content).
MIGRATIONS: dict[int, dict[str | None, dict]] = {
    1: {"ppo": {"learning_rate_schedule": "constant"}},
    2: {"env": {"physics_hz": 300, "contact_check": "substep"}},
    3: {},
    4: {None: {"max_wall_s": None}},
    5: {"env": {"start_sampling": "uniform", "start_bin_frames": 30, "start_horizon_frames": 60}},
    6: {},
    7: {},
    8: {"env": {"push_interval_s": None, "push_velocity_mps": 0.4}},
    9: {None: {"mirror": False}},
    10: {None: {"speeds": []}},
    11: {"env": {"failure_stats": "env"}},
    12: {"env": {"start_velocity_noise_radps": 0.0}},
    13: {"ppo": {"desired_kl": None}},
    14: {},
    15: {None: {"content_speeds": []}},
}
#: Top-level train keys that a config.json of that version or older may hold and this code no longer
#: has; dropped on reading. Version 14 and older chose among collection paths (env_groups: double-
#: buffered groups; batched_step: each worker's envs one at a time or as a batch; act_in_workers: the
#: learner or the workers acting); one is left (imitation.ppo.TrackingPPO over batched workers).
RETIRED: dict[int, tuple[str, ...]] = {14: ("env_groups", "batched_step", "act_in_workers")}


def predated(section: str | None, version: int = min(MIGRATIONS)) -> dict:
    """The fields of one section of the train config ("env", "ppo", None for its top level) that a
    config.json of `version` or older lacks, each with the value that reproduces how such a run ran
    (MIGRATIONS; where two versions name a field, the older meaning)."""
    fields: dict = {}
    for old in sorted(v for v in MIGRATIONS if v >= version):
        fields = {**MIGRATIONS[old].get(section, {}), **fields}
    return fields


def _unreadable(model: Path, stats: Path) -> str | None:
    """Why a checkpoint's files cannot be read (a zip that fails its CRCs, a pickle cut short); None when they can."""
    try:
        with zipfile.ZipFile(model) as archive:
            bad = archive.testzip()
        if bad is not None:
            return f"{model.name}: {bad} fails its check"
        with open(stats, "rb") as fh:
            pickle.load(fh)
    except (zipfile.BadZipFile, EOFError, pickle.UnpicklingError, OSError, ValueError) as exc:
        return f"{type(exc).__name__}: {exc}"
    return None


_CHECKPOINT = re.compile(r"rl_model_(\d+)_steps\.zip$")


@dataclass(frozen=True)
class RunFolder:
    """Paths inside one run folder."""

    root: Path

    @property
    def config_json(self) -> Path:
        return self.root / "config.json"

    @property
    def clip(self) -> Path:
        return self.root / "clip.npz"

    @property
    def library(self) -> Path:
        """The retargeted clips of a many-clip run (imitation.library)."""
        return self.root / "library.npz"

    @property
    def eval_library(self) -> Path:
        """The clips a many-clip run's periodic evaluation tracks from frame 0."""
        return self.root / "eval_library.npz"

    @property
    def tracking_clips(self) -> Path:
        """What the run trains on: clip.npz (one clip) or library.npz (many)."""
        return self.library if self.library.is_file() else self.clip

    @property
    def final_model(self) -> Path:
        return self.root / "final_model.zip"

    @property
    def final_vecnormalize(self) -> Path:
        return self.root / "vecnormalize.pkl"

    @property
    def best_dir(self) -> Path:
        return self.root / "best"

    @property
    def best_model(self) -> Path:
        return self.best_dir / "best_model.zip"

    @property
    def best_vecnormalize(self) -> Path:
        return self.best_dir / "vecnormalize.pkl"

    @property
    def checkpoints(self) -> Path:
        return self.root / "checkpoints"

    @property
    def learning_curve(self) -> Path:
        return self.root / "learning_curve.csv"

    @property
    def eval_log(self) -> Path:
        return self.root / "eval"

    @property
    def tensorboard(self) -> Path:
        return self.root / "tb"

    def checkpoint_files(self, steps: int) -> tuple[Path, Path]:
        """(model zip, VecNormalize pickle) of the checkpoint at `steps` samples (SB3's CheckpointCallback names)."""
        return self.checkpoints / f"rl_model_{steps}_steps.zip", self.checkpoints / f"rl_model_vecnormalize_{steps}_steps.pkl"

    def checkpoint_steps(self) -> list[int]:
        """The samples of every checkpoint that has both its files, in increasing order."""
        steps = []
        for path in self.checkpoints.glob("rl_model_*_steps.zip"):
            m = _CHECKPOINT.search(path.name)
            if m is not None and self.checkpoint_files(int(m.group(1)))[1].is_file():
                steps.append(int(m.group(1)))
        return sorted(steps)

    def latest_checkpoint(self) -> tuple[Path, Path, int] | None:
        """(model zip, VecNormalize pickle, samples) of the newest checkpoint with both files readable;
        an unreadable one (a file cut short by a crash) is skipped for the one before, with a note."""
        for steps in reversed(self.checkpoint_steps()):
            model, stats = self.checkpoint_files(steps)
            why = _unreadable(model, stats)
            if why is None:
                return model, stats, steps
            print(f"note: the checkpoint at {steps} samples is unreadable ({why}); resuming from the one before it", file=sys.stderr)
        return None

    def weight_files(self, choice: ModelChoice, files: tuple[Path, Path] | None = None, purpose: str = "use") -> tuple[Path, Path]:
        """model_files(choice), or the (model zip, VecNormalize pickle) `files` given (weights of this
        run, such as a checkpoint), with an error naming any of them that is missing (`purpose`: what
        they are for, as the message says it)."""
        if files is None:
            return self.model_files(choice)
        model, stats = (Path(f) for f in files)
        missing = [str(f) for f in (model, stats) if not f.is_file()]
        if missing:
            raise RunFolderError(f"{self.root}: the weights to {purpose} are missing: {missing}")
        return model, stats

    def model_files(self, choice: ModelChoice) -> tuple[Path, Path]:
        """(model zip, VecNormalize pickle) for "final", "best" or "latest"; a clear error if missing."""
        self.require()
        if choice == "final":
            files = (self.final_model, self.final_vecnormalize)
        elif choice == "best":
            files = (self.best_model, self.best_vecnormalize)
        elif choice == "latest":
            latest = self.latest_checkpoint()
            if latest is None:
                raise RunFolderError(f"{self.root}: no checkpoint in {self.checkpoints}")
            files = latest[:2]
        else:
            raise RunFolderError(f"model must be 'final', 'best' or 'latest', got {choice!r}")
        missing = [str(p) for p in files if not p.is_file()]
        if missing:
            raise RunFolderError(
                f"{self.root}: the {choice!r} model is incomplete, missing {missing} "
                "(an unfinished run? try --model latest or --model best)"
            )
        return files

    def require(self) -> None:
        """An error unless this is a run folder (it has config.json). A shipped policy (models/tracker)
        is a run folder without its training clips; `require_clips` checks for them."""
        if not self.root.is_dir():
            raise RunFolderError(f"run folder not found: {self.root}")
        if not self.config_json.is_file():
            raise RunFolderError(f"{self.root} is not a training run folder: it lacks {self.config_json.name}")

    def require_clips(self) -> Path:
        """The run's clips (clip.npz or library.npz), or an error naming both."""
        self.require()
        if not self.tracking_clips.is_file():
            raise RunFolderError(
                f"{self.root} holds no training clips ({self.clip.name} or {self.library.name}); "
                "pass the clip to use (--clip)"
            )
        return self.tracking_clips


def trained_samples(model_zip: Path) -> int:
    """The PPO samples a saved model was trained on (its num_timesteps), read from the zip's `data`
    without loading the networks; exact where the learning curve's last row (an evaluation) is not,
    as for a run its wall-clock limit stopped between evaluations."""
    try:
        with zipfile.ZipFile(model_zip) as zf:
            data = json.loads(zf.read("data"))
    except FileNotFoundError as exc:
        raise RunFolderError(f"model file not found: {model_zip}") from exc
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError) as exc:
        raise RunFolderError(f"{model_zip} is not a stable-baselines3 model zip (no readable 'data'): {exc}") from exc
    if not isinstance(data.get("num_timesteps"), int):
        raise RunFolderError(f"{model_zip} records no integer num_timesteps")
    return data["num_timesteps"]


def write_run_config(run: RunFolder, config: TrainConfig, clip_info: dict) -> Path:
    """Write config.json: the resolved config and the clip's provenance."""
    run.root.mkdir(parents=True, exist_ok=True)
    record = {"version": CONFIG_VERSION, "train": to_dict(config), "clip": clip_info}
    run.config_json.write_text(json.dumps(record, indent=2) + "\n")
    return run.config_json


def read_run_config(run: RunFolder) -> tuple[TrainConfig, dict]:
    """(TrainConfig, clip provenance) from a run's config.json."""
    run.require()
    try:
        record = json.loads(run.config_json.read_text())
    except json.JSONDecodeError as exc:
        raise RunFolderError(f"{run.config_json} is not valid JSON: {exc}") from exc
    for key in ("version", "train", "clip"):
        if key not in record:
            raise RunFolderError(f"{run.config_json} lacks the key {key!r}")
    version = record["version"]
    if version != CONFIG_VERSION and version not in MIGRATIONS:
        raise RunFolderError(f"{run.config_json} has config version {version}, this code reads {sorted([*MIGRATIONS, CONFIG_VERSION])}")
    retired = {k for v, keys in RETIRED.items() if version <= v for k in keys}
    train = {**predated(None, version), **{k: v for k, v in record["train"].items() if k not in retired}}  # fill what older versions lack
    for section in {s for changes in MIGRATIONS.values() for s in changes} - {None}:
        if fill := predated(section, version):
            train[section] = {**fill, **train.get(section, {})}
    return from_dict(TrainConfig, train, "train", ImitationConfigError), record["clip"]
