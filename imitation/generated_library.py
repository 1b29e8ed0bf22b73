"""A folder of COSMO's own kinematic clips to train a performer on: generated motion of training takes.

    python -m imitation.generated_library --data data/bandai2.npz --split fit --pairs 100 --seeds 2 --out runs/generated_fit
    python -m imitation.train --clips runs/generated_fit data/bandai2.npz --content walk ... --init models/tracker

A tracker trained on real motion alone falls on generated motion (its transitions, the seams into the
references); the closed loop (imitation.perform) needs one that performs them. This draws `pairs`
start/end states from the dataset's walking takes of `split` (D_T's "fit" takes to train on, its "val"
takes to choose between trainings; never the held-out bank D_R, which the evaluation pairs come from),
two different takes a pair, each state at least MARGIN_FRAMES from either end of its take, and composes
each with `cosmo.generate` (the shipped models and bank, the improved variant, walking content) for
each of `seeds` seeds: NNNN_seedS.npz, each written atomically, then `manifest.json` (the config, the
pairs, the files) last. A folder that already holds some of the clips of the same config keeps them and
makes the rest; one made with another config is refused.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cosmo.cli import cli_main
from cosmo.data.atomic import atomic_path
from cosmo.data.clip import save_clip
from cosmo.data.dataset import load_dataset
from cosmo.data.split import TRAIN, validation_takes
from cosmo.dataclass_cli import add_arguments, from_namespace, to_dict
from cosmo.generate import GenerateConfig, generate
from imitation.errors import ImitationConfigError, ImitationError

#: A state's frame is at least this far from either end of its take (frames), so that it has its context.
MARGIN_FRAMES = 30
#: Walking content, as the closed loop's requests are (imitation.perform, benchmarks/performed.py).
WALKING = ("walk", "walk-turn-left", "walk-turn-right")
MANIFEST = "manifest.json"


@dataclass(frozen=True)
class GeneratedLibraryConfig:
    """What to generate."""

    data: Path
    """Dataset file (cosmo.data build) whose takes give the start and end states."""
    out: Path
    """Folder the clips and manifest.json are written to."""
    split: str = "fit"
    """Takes the states come from: "fit" (D_T without its validation takes) or "val" (those takes)."""
    pairs: int = 100
    """Start/end pairs to draw."""
    seeds: int = 2
    """cosmo.generate seeds per pair (0 .. seeds - 1)."""
    frames: int = 480
    """Length of each clip (frames at 30 fps)."""
    draw_seed: int = 0
    """Seed of the draw of the pairs."""
    models: Path = Path("models")
    """cosmo.generate --models: the shipped networks and bank."""

    def __post_init__(self) -> None:
        if self.split not in ("fit", "val"):
            raise ImitationConfigError(f"split must be one of ['fit', 'val'] (the training takes), got {self.split!r}")
        if self.pairs < 1 or self.seeds < 1 or self.frames < 2:
            raise ImitationConfigError(f"pairs and seeds must be >= 1 and frames >= 2, got {self.pairs}, {self.seeds}, {self.frames}")


def draw_pairs(data: Path, split: str, n: int, seed: int) -> list[tuple[str, str]]:
    """`n` (start, end) states `take:frame` of two different walking takes of `split`, frames at least
    MARGIN_FRAMES from either end; the same arguments draw the same pairs."""
    ds = load_dataset(data)
    val = validation_takes(ds.names, ds.content, ds.style, ds.split)
    lengths = ds.clip_lengths()
    keep = (ds.split == TRAIN) & np.isin(ds.content, WALKING) & (val if split == "val" else ~val)
    takes = [int(i) for i in np.flatnonzero(keep) if lengths[i] > 2 * MARGIN_FRAMES]
    if len(takes) < 2:
        raise ImitationError(f"{data}: split {split!r} has {len(takes)} walking take(s) longer than {2 * MARGIN_FRAMES} frames; "
                             "a pair needs two")
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        a, b = rng.choice(takes, size=2, replace=False)
        fa, fb = (int(rng.integers(MARGIN_FRAMES, int(lengths[i]) - MARGIN_FRAMES)) for i in (a, b))
        out.append((f"{ds.names[a]}:{fa}", f"{ds.names[b]}:{fb}"))
    return out


def make(config: GeneratedLibraryConfig) -> list[Path]:
    """Generate the clips of `config` into config.out (module docstring); the clip files, in order."""
    record = {k: str(v) if isinstance(v, Path) else v for k, v in to_dict(config).items() if k != "out"}
    manifest = config.out / MANIFEST
    if manifest.is_file() and json.loads(manifest.read_text())["config"] != record:
        raise ImitationError(f"{config.out} holds clips generated with another config ({manifest}); give another --out")
    pairs = draw_pairs(config.data, config.split, config.pairs, config.draw_seed)
    files = []
    todo = [(i, s) for i in range(len(pairs)) for s in range(config.seeds)]
    for i, s in tqdm(todo, desc="generating", unit="clip"):
        path = config.out / f"{i:04d}_seed{s}.npz"
        files.append(path)
        if path.is_file():
            continue
        start, end = pairs[i]
        clip = generate(GenerateConfig(start=start, end=end, seed=s, data=config.data, models=config.models,
                                       content=",".join(WALKING), length=config.frames))
        save_clip(path, clip)
    with atomic_path(manifest) as tmp:
        tmp.write_text(json.dumps({"config": record, "pairs": pairs, "files": [f.name for f in files]}, indent=1))
    return files


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m imitation.generated_library", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(p, GeneratedLibraryConfig, group=False)
    return p


@cli_main
def main(argv: list[str] | None = None) -> int:
    config = from_namespace(GeneratedLibraryConfig, parser().parse_args(argv), "imitation.generated_library")
    files = make(config)
    print(f"wrote {len(files)} clips and {MANIFEST} to {config.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
