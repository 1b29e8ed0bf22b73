"""One request of the performed-motion benchmark, cached: a method's kinematic clip and, through
imitation.perform's closed loop, the clip the humanoid performed for it.

A request is (row, pair, seed). Its entry under the work folder is `<row>/<pair>_<seed>.npz` (the clip)
and `.json` beside it (what the run recorded), the JSON written last and atomically, so that an
interrupted run redoes only the request it was in; the key hashes the request, the loop's settings, the
tracker's and the models' weights and the code of cosmo/ and imitation/perform/, so a changed setting or
default runs the request again.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import time
from pathlib import Path

from benchmarks.lib.pairs import Pair
from benchmarks.plausibility.stages import digest
from cosmo.data.atomic import atomic_path
from cosmo.data.clip import save_clip
from cosmo.generate import GenerateConfig, generate
from imitation.perform import PerformConfig, PerformError, perform

REPO = Path(__file__).resolve().parents[2]
#: The generator of each generated row: (cosmo.generate method, performed through the closed loop?).
ROWS: dict[str, tuple[str, bool]] = {
    "COSMO, kinematic": ("cosmo", False),
    "COSMO, performed": ("cosmo", True),
    "linear seams, kinematic": ("linear", False),
    "linear seams, performed": ("linear", True),
}
#: Walking content, as the independent judge was trained on (models/judge).
CONTENT = "walk,walk-turn-left,walk-turn-right"


def request_args(method: str, pair: Pair, seed: int, models: Path, data: Path | None, frames: int) -> GenerateConfig:
    """The cosmo.generate arguments of one request."""
    return GenerateConfig(start=pair.start, end=pair.end, seed=seed, models=models, data=data, method=method, content=CONTENT,
                          length=frames)


@functools.cache
def inputs_digest(files: tuple[Path, ...]) -> str:
    """The digest of `files` (those that exist) and of the code of cosmo/ and imitation/perform/, read once a run."""
    code = sorted((REPO / "cosmo").rglob("*.py")) + sorted((REPO / "imitation" / "perform").glob("*.py"))
    return digest(*[f for f in (*files, *code) if f.is_file()])


def entry(work: Path, row: str, index: int, seed: int, key: str) -> tuple[Path, Path]:
    """(clip file, record file) of one request's cache entry."""
    folder = work / row.replace(", ", "_").replace(" ", "-")
    return folder / f"pair{index:02d}_seed{seed}-{key}.npz", folder / f"pair{index:02d}_seed{seed}-{key}.json"


def run_request(row: str, index: int, pair: Pair, seed: int, work: Path, models: Path, data: Path | None, frames: int,
                perform_config: PerformConfig) -> dict:
    """The request's record, from its cache entry or made now: the row, pair, seed, seconds, the clip file
    (`clip_file`, relative to `work`; None when the loop performed not even the first piece) and, for a
    performed row, the loop's `performed` meta (whole, goal error, plan deviation, draws)."""
    method, performed = ROWS[row]
    args = request_args(method, pair, seed, models, data, frames)
    files = [models / "local" / "model.pt", models / "global" / "model.pt", models / "bank" / "bank.npz" if data is None else data]
    if performed:
        files.append(Path(perform_config.tracker) / "final_model.zip")
    settings = {k: str(v) for k, v in dataclasses.asdict(perform_config).items()} if performed else None
    key = digest(row, pair.start, pair.end, seed, frames, settings, inputs_digest(tuple(files)))
    clip_path, record_path = entry(work, row, index, seed, key)
    if record_path.is_file():
        return json.loads(record_path.read_text())
    t0 = time.perf_counter()
    record = {"row": row, "pair": index, "start": pair.start, "end": pair.end, "seed": seed}
    clip = None
    if performed:
        try:
            clip = perform(args, perform_config).clip
            record["performed"] = {k: v for k, v in clip.meta["performed"].items() if k not in ("history", "config")}
        except PerformError as exc:
            record["performed"] = {"whole": False, "frames_performed": 0, "frames_requested": frames, "error": str(exc)}
    else:
        clip = generate(args)
    record["seconds"] = time.perf_counter() - t0
    record["clip_file"] = None if clip is None else str(clip_path.relative_to(work))
    clip_path.parent.mkdir(parents=True, exist_ok=True)
    if clip is not None:
        save_clip(clip_path, clip)
    with atomic_path(record_path) as tmp:
        tmp.write_text(json.dumps(record, indent=1, default=str) + "\n")
    return record
