"""The three cached stages of one clip's plausibility job: retarget (+ kinematic and dynamic
metrics), train a PPO tracking policy, evaluate it.

Each stage's output lives under `<cache>/<stage>/<key>/`, where the key hashes the bytes of the
stage's input file and every setting that shapes its output (the resolved default configs
included, so that a changed default recomputes). A stage writes its result file last and
atomically, so an interrupted stage is redone (training resumes from its latest checkpoint) and a
finished one is never recomputed. The functions take and return plain values (paths as strings,
dicts), so that both the process pool and Ray can run and chain them.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil
from pathlib import Path

from cosmo.data.atomic import atomic_path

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


def digest(*parts: object) -> str:
    """sha256 (16 hex digits) of files (Path: their bytes) and JSON-able values, in order."""
    h = hashlib.sha256()
    for p in parts:
        h.update(Path(p).read_bytes() if isinstance(p, Path) else json.dumps(p, sort_keys=True, default=str).encode())
    return h.hexdigest()[:16]


def write_json(path: Path, record: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(record, indent=1, default=float) + "\n")


def _threads() -> None:
    import torch  # noqa: PLC0415

    torch.set_num_threads(1)


def retarget_stage(clip: str, settings: JobSettings) -> dict:
    """Retarget a clip onto the humanoid and measure it (sim.metrics); returns
    {"retargeted": path, "kinematic": metrics}."""
    from cosmo.data.clip import load_clip, save_clip  # noqa: PLC0415
    from sim.metrics.report import clip_metrics  # noqa: PLC0415
    from sim.retarget.config import RetargetConfig  # noqa: PLC0415
    from sim.retarget.pipeline import retarget_clip  # noqa: PLC0415

    config = RetargetConfig()
    work = Path(settings.cache) / "retarget" / digest(Path(clip), dataclasses.asdict(config))
    done = work / "metrics.json"
    if not done.is_file():
        work.mkdir(parents=True, exist_ok=True)
        retargeted = work / "retargeted.npz"
        if not retargeted.is_file():
            save_clip(retargeted, retarget_clip(load_clip(clip), config).clip)
        write_json(done, {"retargeted": str(retargeted), "kinematic": clip_metrics(load_clip(retargeted))["humanoid"]})
    return json.loads(done.read_text())


def train_args(settings: JobSettings) -> list[str]:
    """`python -m imitation.train` options of every clip's policy (one env: a job is one process)."""
    every = max(settings.timesteps // settings.curve_points, 256)
    return ["--timesteps", str(settings.timesteps), "--envs", "1", "--seed", "0", "--eval-every", str(every),
            "--checkpoint-every", str(max(settings.timesteps // 4, 1024)), "--no-progress-bar", "--no-tensorboard",
            "--torch-threads", "1"]  # fmt: skip


def train_stage(retarget: dict, settings: JobSettings) -> str:
    """Train (or resume) the tracking policy of a retargeted clip; returns its run folder."""
    from cosmo.dataclass_cli import to_dict  # noqa: PLC0415
    from imitation.config import TrainConfig  # noqa: PLC0415
    from imitation.train import main as train_main  # noqa: PLC0415

    _threads()
    args = train_args(settings)
    run = Path(settings.cache) / "policy" / digest(Path(retarget["retargeted"]), args, to_dict(TrainConfig()))
    if (run / "final_model.zip").is_file():
        return str(run)
    if (run / "config.json").is_file():  # interrupted: continue from the latest checkpoint
        code = train_main(["--resume", "--out", str(run), "--timesteps", str(settings.timesteps), "--no-progress-bar"])
    else:
        if run.exists():  # interrupted before its config was written: nothing to keep
            shutil.rmtree(run)
        code = train_main(["--clip", retarget["retargeted"], "--out", str(run), *args])
    if code != 0:
        raise RuntimeError(f"imitation.train failed (exit {code}) for {retarget['retargeted']} in {run}")
    return str(run)


def evaluate_stage(run: str, settings: JobSettings) -> dict:
    """Evaluate a trained policy from frame 0; returns the tracking summary and learning curve."""
    from imitation.callbacks import read_curve  # noqa: PLC0415
    from imitation.evaluate import main as evaluate_main  # noqa: PLC0415

    _threads()
    root = Path(run)
    from_start = ["--episodes", str(settings.eval_episodes)]
    random_starts = ["--episodes", str(settings.random_start_episodes), "--random-start", "--seed", "1"]
    key = digest(root / "final_model.zip", root / "vecnormalize.pkl", from_start, random_starts)
    out = Path(settings.cache) / "eval" / f"{key}.json"
    if not out.is_file():
        summaries = []
        for args in (from_start, random_starts):
            tmp = out.with_suffix(".partial.json")
            out.parent.mkdir(parents=True, exist_ok=True)
            if evaluate_main([run, *args, "--json", str(tmp)]) != 0:
                raise RuntimeError(f"imitation.evaluate {' '.join(args)} failed for {run}")
            summaries.append(json.loads(tmp.read_text())["summary"])
            tmp.unlink()
        curve = read_curve(root / "learning_curve.csv") if (root / "learning_curve.csv").is_file() else []
        write_json(out, {"run": run, "tracking": {k: summaries[0][k] for k in TRACKING},
                         "tracking_random_starts": {k: summaries[1][k] for k in TRACKING},
                         "curve": [{k: c[k] for k in ("samples", "eval_normalized_return", "eval_normalized_length")} for c in curve]})  # fmt: skip
    return json.loads(out.read_text())


def assemble(spec: dict, retarget: dict, evaluation: dict) -> dict:
    """One clip's result row."""
    return {"method": spec["method"], "seed": spec["seed"], "clip": spec["clip"], "retargeted": retarget["retargeted"],
            "kinematic": retarget["kinematic"], "policy": evaluation["run"], "tracking": evaluation["tracking"],
            "tracking_random_starts": evaluation["tracking_random_starts"], "curve": evaluation["curve"]}  # fmt: skip


def clip_job(spec: dict, settings: JobSettings) -> dict:
    """All three stages of one clip, in one process (the process-pool backend)."""
    retarget = retarget_stage(spec["clip"], settings)
    return assemble(spec, retarget, evaluate_stage(train_stage(retarget, settings), settings))
