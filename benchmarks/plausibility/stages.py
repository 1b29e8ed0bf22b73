"""The three cached stages of one clip's plausibility job: retarget (+ kinematic and dynamic
metrics), train a PPO tracking policy, evaluate it.

Each stage's output lives under `<cache>/<stage>/<key>/`, where the key hashes the bytes of the
stage's input file and every setting that shapes its output (the resolved default configs
included, so that a changed default recomputes). A stage writes its result file last and
atomically and sealed with the sha256 of itself and of the files it vouches for (the retargeted
clip, the policy's weights), so an interrupted stage is redone (training resumes from its latest
checkpoint), a truncated or corrupted entry is detected and recomputed, never read as a result,
and a finished one is never recomputed. The functions take and return plain values (paths as strings,
dicts), so that both the process pool and Ray can run and chain them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import hashlib
import json
import shutil
from collections.abc import Iterator
from pathlib import Path

from cosmo.data.atomic import atomic_path

#: Bumped when sim.metrics changes what it reports, so cached retarget stages are measured again.
METRICS_VERSION = 2
TRACKING = ("normalized_return", "normalized_length", "success_rate", "g_mpjpe_mm", "joint_limit_fraction")


@dataclasses.dataclass(frozen=True)
class JobSettings:
    """What every clip's job shares."""

    cache: str
    """Cache root (a folder every worker can reach: a shared filesystem on a Ray cluster)."""
    timesteps: int
    """PPO samples per clip (one fixed budget for every method)."""
    eval_episodes: int = 3
    """Deterministic evaluation episodes from frame 0."""
    random_start_episodes: int = 10
    """Deterministic evaluation episodes from random frames (seed 1): the training distribution,
    which says more than frame 0 about short-budget policies that fall early."""
    curve_points: int = 10
    """Learning-curve evaluations over the budget."""
    tracker: str | None = None
    """A trained general tracker (run folder, e.g. models/tracker): every clip is tracked by it,
    zero-shot (or fine-tuned from it for `finetune` samples), instead of by a policy of its own
    trained from scratch for `timesteps` samples."""
    finetune: int = 0
    """With `tracker`: PPO samples of fine-tuning per clip (0: the tracker as it is)."""


def digest(*parts: object) -> str:
    """sha256 (16 hex digits) of files (Path: their bytes) and JSON-able values, in order."""
    h = hashlib.sha256()
    for p in parts:
        h.update(Path(p).read_bytes() if isinstance(p, Path) else json.dumps(p, sort_keys=True, default=str).encode())
    return h.hexdigest()[:16]


def _file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def write_json(path: Path, record: dict, files: tuple[Path, ...] = ()) -> None:
    """A stage's result, written last and atomically, sealed: the sha256 of the record itself and of
    every file it vouches for (`files`, e.g. the retargeted clip), so that read_json can tell a
    truncated or corrupted cache entry from a finished one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    body = json.loads(json.dumps(record, default=float))
    seal = {"record_sha256": hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest(),
            "files": {_relative(Path(f), path.parent): _file_sha256(Path(f)) for f in files}}
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps({"record": body, "seal": seal}, indent=1) + "\n")


def _relative(f: Path, folder: Path) -> str:
    """`f` relative to `folder` when inside it (so a copied or moved cache still checks), else absolute."""
    try:
        return str(f.resolve().relative_to(folder.resolve()))
    except ValueError:
        return str(f.resolve())


def read_json(path: Path) -> dict | None:
    """A sealed stage result, or None (the stage must run again) when the file is missing, does not
    parse, or its record or any file it vouches for no longer matches its seal."""
    if not path.is_file():
        return None
    try:
        stored = json.loads(path.read_text())
        record, seal = stored["record"], stored["seal"]
        if hashlib.sha256(json.dumps(record, sort_keys=True).encode()).hexdigest() != seal["record_sha256"]:
            return None
        for f, sha in seal["files"].items():
            target = path.parent / f  # relative to the entry (an absolute path stays absolute)
            if not target.is_file() or _file_sha256(target) != sha:
                return None
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return record


@contextlib.contextmanager
def stage_lock(path: Path) -> Iterator[None]:
    """An exclusive lock on the cache entry `path` (<cache>/<stage>/<key>) while a stage computes it
    (flock on <cache>/locks/<stage>-<key>.lock): a second process on the same cache waits for the
    first, then finds its sealed result instead of computing it again (or of writing into the same
    run folder at the same time)."""
    locks = path.parent.parent / "locks"
    locks.mkdir(parents=True, exist_ok=True)
    with open(locks / f"{path.parent.name}-{path.name}.lock", "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _threads() -> None:
    import torch

    torch.set_num_threads(1)


def retarget_stage(clip: str, settings: JobSettings) -> dict:
    """Retarget a clip onto the humanoid and measure it (sim.metrics); returns
    {"retargeted": path, "kinematic": metrics}."""
    from cosmo.data.clip import load_clip, save_clip
    from sim.metrics.report import clip_metrics
    from sim.retarget.config import RetargetConfig
    from sim.retarget.pipeline import (
        RETARGET_VERSION,
        retarget_clip,
    )

    config = RetargetConfig()
    work = Path(settings.cache) / "retarget" / digest(Path(clip), dataclasses.asdict(config), RETARGET_VERSION, METRICS_VERSION)
    done = work / "metrics.json"
    result = read_json(done)
    if result is None:
        with stage_lock(work):
            result = read_json(done)  # another process may have finished it meanwhile
            if result is None:  # not run, interrupted, or corrupted: redo it (each file replaced atomically)
                work.mkdir(parents=True, exist_ok=True)
                retargeted = work / "retargeted.npz"
                save_clip(retargeted, retarget_clip(load_clip(clip), config).clip)
                record = {"retargeted": str(retargeted), "kinematic": clip_metrics(load_clip(retargeted))["humanoid"]}
                write_json(done, record, (retargeted,))
                result = read_json(done)
    assert result is not None
    return {**result, "retargeted": str(work / "retargeted.npz")}  # this cache's copy, wherever the cache now lives


def policy_options(settings: JobSettings, timesteps: int) -> dict:
    """The imitation.train settings every clip's policy is trained with (one env: a job is one
    process), as the options a command line would give (what --init must not replace)."""
    return {"timesteps": timesteps, "envs": 1, "seed": 0, "eval_every": max(timesteps // settings.curve_points, 256),
            "checkpoint_every": max(timesteps // 4, 1024), "progress_bar": False, "tensorboard": False, "torch_threads": 1}


def train_stage(retarget: dict, settings: JobSettings) -> str:
    """The tracking policy of a retargeted clip (its run folder): the tracker itself, the tracker
    fine-tuned on the clip, or a policy trained (or resumed) from scratch. Cached by the hash of the
    clip, the resolved training config (and the tracker's weights when fine-tuning)."""
    import dataclasses

    from cosmo.dataclass_cli import to_dict
    from imitation.config import TrainConfig

    if settings.tracker is not None and settings.finetune == 0:
        return settings.tracker
    _threads()
    timesteps = settings.finetune if settings.tracker is not None else settings.timesteps
    options = policy_options(settings, timesteps)
    if settings.tracker is not None:
        options["init"] = Path(settings.tracker)
    config = dataclasses.replace(TrainConfig(), clip=Path(retarget["retargeted"]), **options)
    resolved = {k: v for k, v in to_dict(config).items() if k != "out"}
    key = digest(Path(retarget["retargeted"]), resolved, *([Path(settings.tracker) / "final_model.zip"] if settings.tracker else []))
    run = Path(settings.cache) / "policy" / key
    sealed = run / "policy.json"
    if read_json(sealed) is not None:
        return str(run)
    with stage_lock(run):
        _train_policy(run, sealed, config, options, timesteps)
    return str(run)


def _train_policy(run: Path, sealed: Path, config, options: dict, timesteps: int) -> None:
    """train_stage's work, under its lock."""
    import dataclasses

    from imitation.config import TrainConfig
    from imitation.train import train

    if read_json(sealed) is not None:  # another process trained it meanwhile
        return
    if sealed.is_file():  # the policy's files no longer match their seal: train it again
        shutil.rmtree(run)
    elif (run / "final_model.zip").is_file():  # finished just before its seal was written
        write_json(sealed, {"run": str(run)}, (run / "final_model.zip", run / "vecnormalize.pkl"))
        return
    if (run / "config.json").is_file():  # interrupted: continue from the latest checkpoint
        resume = {"out": run, "resume": True, "timesteps": timesteps, "progress_bar": False}
        train(dataclasses.replace(TrainConfig(), **resume), resume)
    else:
        if run.exists():  # interrupted before its config was written: nothing to keep
            shutil.rmtree(run)
        train(dataclasses.replace(config, out=run), {**options, "clip": config.clip, "out": run})
    write_json(sealed, {"run": str(run)}, (run / "final_model.zip", run / "vecnormalize.pkl"))


def evaluate_stage(run: str, retarget: dict, settings: JobSettings) -> dict:
    """Evaluate a policy on the retargeted clip, from frame 0 and from random starts; returns the
    tracking summaries and the policy's learning curve on this clip (none for the tracker as is)."""
    from imitation.callbacks import read_curve
    from imitation.config import EvalConfig
    from imitation.evaluate import evaluate

    _threads()
    root = Path(run)
    clip = Path(retarget["retargeted"])
    from_start = EvalConfig(clip=clip, episodes=settings.eval_episodes)
    random_starts = EvalConfig(clip=clip, episodes=settings.random_start_episodes, random_start=True, seed=1)
    how = [{k: v for k, v in dataclasses.asdict(c).items() if k != "clip"} for c in (from_start, random_starts)]
    key = digest(root / "final_model.zip", root / "vecnormalize.pkl", clip, how)
    out = Path(settings.cache) / "eval" / f"{key}.json"
    if read_json(out) is None:
        with stage_lock(out):
            if read_json(out) is None:
                summaries = [evaluate(root, config)["summary"] for config in (from_start, random_starts)]
                own_curve = settings.tracker is None or settings.finetune > 0
                curve = read_curve(root / "learning_curve.csv") if own_curve and (root / "learning_curve.csv").is_file() else []
                write_json(out, {"run": run, "tracking": {k: summaries[0][k] for k in TRACKING},
                                 "tracking_random_starts": {k: summaries[1][k] for k in TRACKING},
                                 "curve": [{k: c[k] for k in ("samples", "eval_normalized_return", "eval_normalized_length")} for c in curve]})
    result = read_json(out)
    assert result is not None
    return result


def assemble(spec: dict, retarget: dict, evaluation: dict) -> dict:
    """One clip's result row."""
    return {"method": spec["method"], "pair": spec["pair"], "seed": spec["seed"], "clip": spec["clip"], "retargeted": retarget["retargeted"],
            "kinematic": retarget["kinematic"], "policy": evaluation["run"], "tracking": evaluation["tracking"],
            "tracking_random_starts": evaluation["tracking_random_starts"], "curve": evaluation["curve"]}


def clip_job(spec: dict, settings: JobSettings) -> dict:
    """All three stages of one clip, in one process (the process-pool backend)."""
    retarget = retarget_stage(spec["clip"], settings)
    return assemble(spec, retarget, evaluate_stage(train_stage(retarget, settings), retarget, settings))
