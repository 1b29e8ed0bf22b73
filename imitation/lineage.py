"""A shipped policy's lineage: `lineage.json` beside its weights lists every stage of training that led
to it, so that a tracker trained over several sessions (each continuing the last with `imitation.train
--init`) says what it was trained on, for how long, by which code, and how each stage scored.

    {"stages": [{"stage": 1, "how": ..., "data": {...}, "init": null, "samples": N, "total_samples": N,
                 "hours": h, "commit": "abc1234", "date": "...", "scores": {"val": {...}, "ref": {...}}}, ...]}

`imitation.export` appends the exported run's stage to its init's lineage; `benchmarks/tracker.py
--record-scores` fills a stage's held-out scores (per split: the page, its commit and each group's
success, normalized return and G-MPJPE).
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from cosmo.data.atomic import atomic_path
from imitation.errors import RunFolderError

LINEAGE = "lineage.json"


@dataclass(frozen=True)
class Stage:
    """One training stage of a policy."""

    stage: int
    """1 for the first stage recorded (the training from scratch where known), then one more for every continuation."""
    how: str
    """The command that trained it, in words (e.g. "imitation.train --init stage 1, the fit split and mirrors")."""
    data: dict
    """What it trained on: the dataset filter (content, style, split), mirror, speeds, clips and frames."""
    samples: int
    """PPO samples of this stage."""
    total_samples: int
    """PPO samples of all stages up to and with this one."""
    hours: float
    """Wall-clock hours of this stage's training (its learning curve's clock)."""
    commit: str | None
    """The code's git commit it trained at (None where not known)."""
    date: str
    """When the stage's training began (ISO 8601) or, where not recorded, when it was exported."""
    init: str | None = None
    """The folder name of the policy it continued (None: from scratch)."""
    scores: dict = field(default_factory=dict)
    """Held-out scores per split ("val", "ref"), as benchmarks/tracker.py --record-scores writes them."""


def read_lineage(folder: Path) -> list[Stage]:
    """The stages of the policy in `folder` (none when it has no lineage.json); a named error when the file is malformed."""
    path = Path(folder) / LINEAGE
    if not path.is_file():
        return []
    try:
        record = json.loads(path.read_text())
        return [Stage(**stage) for stage in record["stages"]]
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise RunFolderError(f"{path} is not a lineage record (a 'stages' list of {[f.name for f in dataclasses.fields(Stage)]}): {exc}") from exc


def write_lineage(folder: Path, stages: list[Stage]) -> Path:
    """Write `folder`/lineage.json (atomically: an old file is replaced whole or not at all)."""
    numbers = [s.stage for s in stages]
    if numbers != list(range(1, len(stages) + 1)):
        raise RunFolderError(f"lineage stages must be numbered 1..{len(stages)} in order, got {numbers}")
    path = Path(folder) / LINEAGE
    with atomic_path(path) as tmp:
        Path(tmp).write_text(json.dumps({"stages": [dataclasses.asdict(s) for s in stages]}, indent=1) + "\n")
    return path


def with_scores(stages: list[Stage], split: str, scores: dict) -> list[Stage]:
    """The stages with the last one's scores on `split` replaced by `scores`."""
    if not stages:
        raise RunFolderError("the policy has no lineage to record scores in")
    last = stages[-1]
    return [*stages[:-1], dataclasses.replace(last, scores={**last.scores, split: scores})]


def code_commit(repo: Path) -> str | None:
    """The short git commit of the checkout at `repo`, with "+uncommitted" when its tracked files differ
    from it; None outside a git checkout."""
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True, check=True).stdout.strip()

    try:
        commit = git("rev-parse", "--short", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.CalledProcessError):
        return None
    return commit + ("+uncommitted" if dirty else "")
