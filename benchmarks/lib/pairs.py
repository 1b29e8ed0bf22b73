"""The committed evaluation pairs (`benchmarks/pairs.json`): held-out (s_0, s_L) requests that every
benchmark of generated motion shares.

Ten start/end states drawn once from the held-out bank D_R (walking content: walks and walking turns;
two different takes a pair; frames at least `MARGIN_FRAMES` from either end of a take, so that a state
has its context), with a seed that no tuning of the generator or of its clean-up ever used
(`SEED`; the tuning pairs were the demo's pair and `benchmarks.cleanup_ablation.draw_pairs` with seed 0,
and the draw leaves those out). The file names each state as `take:frame`, which any dataset file or the
bank shipped in `models/bank` resolves. Its `protocol` is the benchmark protocol version: a page made on
other pairs, or under other metric definitions, carries another.

    python -m benchmarks.lib.pairs --data data/bandai2.npz     # draws the file again (the same one)
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: The committed file.
PAIRS_FILE = Path(__file__).resolve().parents[1] / "pairs.json"
#: The seed of the one draw (never used while tuning).
SEED = 51050
#: How many pairs.
N_PAIRS = 10
#: The benchmark protocol version: raised when the pairs or a metric definition change.
PROTOCOL = 2
#: Contents a state may come from.
CONTENT = ("walk", "walk-turn-left", "walk-turn-right")
#: A state's frame is at least this far from either end of its take (frames).
MARGIN_FRAMES = 30


class PairsError(ValueError):
    """The pair file is missing, malformed or does not match the dataset."""


@dataclass(frozen=True)
class Pair:
    """One request: the start and end states, each `take:frame`."""

    start: str
    end: str

    @property
    def label(self) -> str:
        return f"{self.start} -> {self.end}"


def tuning_pairs(ds) -> set[tuple[str, str]]:
    """The pairs used while tuning (left out of the draw)."""
    from benchmarks.cleanup_ablation import draw_pairs
    from benchmarks.generation.sequences import END, START

    return {(START, END), *draw_pairs(ds, 8, seed=0)}


def draw(ds, n: int = N_PAIRS, seed: int = SEED) -> list[Pair]:
    """`n` pairs from `ds`'s held-out takes of CONTENT (module docstring); no take is used twice within a
    pair, and no pair is a tuning pair."""
    takes = [i for i in ds.indices("ref") if ds.content[i] in CONTENT and len(ds.clip_positions(i)) > 2 * MARGIN_FRAMES]
    if len(takes) < 2:
        raise PairsError(f"the dataset has {len(takes)} held-out takes of {list(CONTENT)} longer than {2 * MARGIN_FRAMES} frames; a pair needs 2")
    rng = np.random.default_rng(seed)
    banned = tuning_pairs(ds)
    pairs: list[Pair] = []
    while len(pairs) < n:
        a, b = rng.choice(takes, size=2, replace=False)
        fa = int(rng.integers(MARGIN_FRAMES, len(ds.clip_positions(a)) - MARGIN_FRAMES))
        fb = int(rng.integers(MARGIN_FRAMES, len(ds.clip_positions(b)) - MARGIN_FRAMES))
        pair = Pair(f"{ds.names[a]}:{fa}", f"{ds.names[b]}:{fb}")
        if (pair.start, pair.end) not in banned and pair not in pairs:
            pairs.append(pair)
    return pairs


def first_pairs(n: int, path: Path = PAIRS_FILE) -> list[tuple[str, str]]:
    """The first `n` pairs of the committed file (or of `path`) as (start, end); PairsError, naming the
    range, for a count the file does not hold (a benchmark's `--pairs`)."""
    committed = load_pairs(path)
    if not 1 <= n <= len(committed):
        raise PairsError(f"--pairs must be 1..{len(committed)} (the committed pair file's pairs), got {n}")
    return [(q.start, q.end) for q in committed[:n]]


def load_pairs(path: Path = PAIRS_FILE) -> list[Pair]:
    """The pairs of the committed file (or of `path`)."""
    if not path.is_file():
        raise PairsError(f"no pair file at {path}; draw it with python -m benchmarks.lib.pairs")
    try:
        record = json.loads(path.read_text())
        pairs = [Pair(str(p["start"]), str(p["end"])) for p in record["pairs"]]
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise PairsError(f"{path} is not a pair file ({{'protocol', 'seed', 'pairs': [{{'start', 'end'}}, ...]}}): {exc}") from exc
    if record.get("protocol") != PROTOCOL:
        raise PairsError(f"{path} is of protocol {record.get('protocol')!r}; this code reads protocol {PROTOCOL}")
    return pairs


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", type=Path, required=True, help="dataset file whose D_R the pairs come from (python -m cosmo.data build)")
    p.add_argument("--out", type=Path, default=PAIRS_FILE, help="where to write the pair file")
    args = p.parse_args(argv)
    from cosmo.data.dataset import load_dataset

    pairs = draw(load_dataset(args.data))
    record = {"protocol": PROTOCOL, "seed": SEED, "content": list(CONTENT), "margin_frames": MARGIN_FRAMES,
              "drawn_by": "python -m benchmarks.lib.pairs", "pairs": [{"start": q.start, "end": q.end} for q in pairs]}
    tmp = args.out.with_suffix(".tmp")
    tmp.write_text(json.dumps(record, indent=1) + "\n")
    tmp.replace(args.out)
    print(f"{len(pairs)} pairs -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
