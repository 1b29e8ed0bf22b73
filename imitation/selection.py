"""Choose among a training's weights by scoring them on training clips (nothing held out).

One run of a recipe can end on weights that fall where another run's do not (tracker_recipe.md: two
full runs of the same recipe fell on different held-out walks). A selection step scores several of
the run's weights (its checkpoints at evenly spaced points of its samples, its final weights, its
in-training best) from frame 0, one deterministic episode per clip (imitation.evaluate), on clips of
the training set, and keeps the highest normalized return; the held-out clips never choose.

    candidates = spaced_candidates(RunFolder(run), points=3)
    library, names = selection_library(data, ClipFilter(content=("walk",), split="train"), 1, work)
    scores = score_candidates(candidates, RunFolder(run).root, library, workers=2)
    winner = pick_winner(candidates, scores)
"""

from __future__ import annotations

import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from imitation.config import EvalConfig
from imitation.errors import ImitationConfigError, RunFolderError
from imitation.library import ClipFilter, gather_clips, load_library, retarget_all, retarget_recipe, save_library
from imitation.run_folder import RunFolder, trained_samples


@dataclass(frozen=True)
class Candidate:
    """One set of a run's weights: the model zip and the VecNormalize statistics saved with it."""

    label: str
    model: Path
    stats: Path
    samples: int
    """The samples the weights were trained on (the run's own count, read from the model zip)."""


def spaced_steps(available: list[int], final_samples: int, points: int) -> list[int]:
    """The checkpoint steps nearest k/points of `final_samples` for k = 1 .. points - 1 (the last point
    is the final weights themselves), each taken once, in order; a point with no checkpoint below the
    final weights is skipped."""
    if points < 1:
        raise ImitationConfigError(f"points must be >= 1, got {points}")
    below = sorted(s for s in set(available) if s < final_samples)
    picked: list[int] = []
    for k in range(1, points):
        if not below:
            break
        target = final_samples * k / points
        step = min(below, key=lambda s: (abs(s - target), s))
        if step not in picked:
            picked.append(step)
    return picked


def spaced_candidates(run: RunFolder, points: int) -> list[Candidate]:
    """The run's checkpoints nearest 1/points .. (points-1)/points of its samples, its final weights
    and its in-training best (if it has one and it was saved at other samples than those), in that
    order; an error when the final weights are missing."""
    model, stats = run.model_files("final")
    final = Candidate("final", model, stats, trained_samples(model))
    out = [Candidate(f"checkpoint_{s}", *run.checkpoint_files(s), s) for s in spaced_steps(run.checkpoint_steps(), final.samples, points)]
    out.append(final)
    if run.best_model.is_file() and run.best_vecnormalize.is_file():
        best = trained_samples(run.best_model)
        if best not in {c.samples for c in out}:
            out.append(Candidate("best", run.best_model, run.best_vecnormalize, best))
    return out


def selection_library(data: Path, selection: ClipFilter, every: int, work: Path) -> tuple[Path, list[str]]:
    """The matching clips of `data` (every `every`-th), retargeted, as one library file in `work`;
    reused when a library of exactly these clips, retargeted by today's recipe, is there already
    (the retargeting recipe's version and config are in the file name: a library file keeps no meta)."""
    if every < 1:
        raise ImitationConfigError(f"every must be >= 1, got {every}")
    clips = gather_clips([data], selection)[::every]
    names = [n for n, _ in clips]
    recipe = retarget_recipe()
    styles = f"_{'-'.join(selection.style)}" if selection.style else ""
    path = Path(work) / f"{'-'.join(selection.content) or 'all'}{styles}_{selection.split}_every{every}_retarget{recipe}.npz"
    if path.is_file() and [n for n, _ in load_library(path)] == names:
        return path, names
    path.parent.mkdir(parents=True, exist_ok=True)
    return save_library(path, retarget_all(clips, workers=2)), names


def score_weights(run_dir: Path, model: Path, stats: Path, library: Path) -> dict:
    """One deterministic episode from frame 0 on every clip of `library` with these weights of the run:
    {"seconds", "summary", "per_clip": {clip: normalized return}}."""
    from imitation.evaluate import evaluate

    t0 = time.perf_counter()
    result = evaluate(run_dir, EvalConfig(clip=library, episodes=1), files=(model, stats))
    per_clip = {k: v["normalized_return"] for k, v in result["per_clip"].items()}
    return {"seconds": time.perf_counter() - t0, "summary": result["summary"], "per_clip": per_clip}


def score_candidates(candidates: list[Candidate], run_dir: Path, library: Path, workers: int) -> dict[str, dict]:
    """score_weights of every candidate, `workers` at a time in separate processes, by label."""
    if workers < 1:
        raise ImitationConfigError(f"workers must be >= 1, got {workers}")
    if len({c.label for c in candidates}) != len(candidates):
        raise ImitationConfigError(f"candidate labels must differ, got {[c.label for c in candidates]}")
    if workers == 1:
        return {c.label: score_weights(run_dir, c.model, c.stats, library) for c in candidates}
    with ProcessPoolExecutor(max_workers=min(workers, len(candidates)), mp_context=multiprocessing.get_context("spawn"),
                             initializer=_one_torch_thread) as pool:
        futures = {c.label: pool.submit(score_weights, run_dir, c.model, c.stats, library) for c in candidates}
        return {label: f.result() for label, f in futures.items()}


def _one_torch_thread() -> None:
    """Each scoring process acts on one thread: the processes share the cores."""
    import torch

    torch.set_num_threads(1)


def pick_winner(candidates: list[Candidate], scores: dict[str, dict]) -> Candidate:
    """The candidate with the highest normalized return; of equal returns the one trained on more samples."""
    missing = [c.label for c in candidates if c.label not in scores]
    if not candidates or missing:
        raise RunFolderError(f"no score for candidates {missing}" if missing else "no candidates to choose from")
    return max(candidates, key=lambda c: (scores[c.label]["summary"]["normalized_return"], c.samples))
