"""`python -m cosmo.train_rivals [--methods baseline1,baseline2,baseline3,vae,gan] [--data data/bandai2.npz]
[--models models] [--retrain]`.

Trains the rivals the benchmarks compare COSMO with into models/, so that a fresh machine reads them
instead of training them first (benchmarks/physical_plausibility.py otherwise spends about 90 min of
its run on them).

Each rival is trained exactly as the benchmarks train it on the whole dataset (cosmo.training.rivals:
its full budget; Baseline1-3 with models/global's own settings, the VAE and GAN on both splits) into
models/<name>/: model.pt, config.json, loss.csv, loss.png, and provenance.json (command, date,
commit, machine, the dataset's digest, minutes). checkpoint.pt is written beside it and not committed.
model.pt appears only once a training has finished, so an interrupted one never reads as shipped, and
the same command continues it from its checkpoint; a finished rival is kept unless --retrain.
benchmarks/physical_plausibility.py reads models/ as soon as it holds every rival its methods need.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import hashlib
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

from cosmo.cli import cli_main
from cosmo.data.atomic import atomic_path
from cosmo.data.build import ensure_dataset
from cosmo.errors import ConfigError
from cosmo.paths import relative_paths, repository_root
from cosmo.train import train_network
from cosmo.training.rivals import SHIP, SHIPPED_RIVALS, RivalBudget, rival_run

REPO = Path(__file__).resolve().parents[1]
DEFAULT_MOCAP = REPO.parent / "shared" / "mocap"


def _commit() -> str:
    """HEAD's short hash of the checkout this runs from, marked when tracked files differ from it."""
    def git(*args: str) -> str:
        return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, check=True).stdout.strip()

    try:
        sha = git("rev-parse", "--short", "HEAD")
        dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return f"{sha} + uncommitted changes" if dirty else sha


def provenance(name: str, data: Path, minutes: float) -> dict:
    """What trained rival `name`: command, date, commit, machine, the dataset and its sha256, minutes."""
    return {"command": " ".join([Path(sys.executable).name] + sys.argv),
            "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"), "commit": _commit(),
            "machine": {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(), "python": platform.python_version()},
            "rival": name, "data": str(data), "data_sha256": hashlib.sha256(Path(data).read_bytes()).hexdigest(),
            "minutes_this_invocation": minutes}


def ship_rival(name: str, data: Path, models: Path, budget: RivalBudget = SHIP, retrain: bool = False) -> Path:
    """Train rival `name` (rival_run) into models/<name>/ and record its provenance; returns its
    model file. A finished one is kept (unless `retrain`); an interrupted one is continued."""
    out = Path(models) / name
    run = rival_run(name, Path(data), Path(models), budget)  # an unknown name is refused before anything is written
    if (out / "model.pt").is_file() and not retrain:
        print(f"[ship] {name}: shipped already ({out / 'model.pt'})", flush=True)
        return out / "model.pt"
    if retrain and out.exists():
        shutil.rmtree(out)
    t0 = time.perf_counter()
    train_network(dataclasses.replace(run, train=dataclasses.replace(run.train, out=out, progress_bar=True, resume=True)))
    record = provenance(name, data, (time.perf_counter() - t0) / 60)
    root = repository_root(out) or out  # shipped records name paths relative to the checkout
    with atomic_path(out / "provenance.json") as tmp:
        tmp.write_text(json.dumps(relative_paths(record, root), indent=2) + "\n")
    config = json.loads((out / "config.json").read_text())
    with atomic_path(out / "config.json") as tmp:
        tmp.write_text(json.dumps(relative_paths(config, root), indent=2, sort_keys=True) + "\n")
    print(f"[ship] {name}: trained into {out} in {record['minutes_this_invocation']:.1f} min", flush=True)
    return out / "model.pt"


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m cosmo.train_rivals", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--methods", default=",".join(SHIPPED_RIVALS), help=f"comma-separated rivals, of {list(SHIPPED_RIVALS)}")
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP, help="built into --data first if it does not exist")
    ap.add_argument("--models", type=Path, default=REPO / "models", help="the models folder (its global/ gives Baseline1-3's settings)")
    ap.add_argument("--retrain", action="store_true", help="train again the rivals already shipped")
    return ap


@cli_main
def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    names = [n for n in args.methods.split(",") if n]
    unknown = sorted(set(names) - set(SHIPPED_RIVALS))
    if not names or unknown:
        raise ConfigError(f"--methods: unknown or no rival(s) {unknown}; the rivals are {list(SHIPPED_RIVALS)}")
    if not (args.models / "global" / "config.json").is_file():
        raise FileNotFoundError(f"--models {args.models}: no global/config.json (Baseline1-3 copy the shipped COSMO global model's settings)")
    ensure_dataset(args.data, args.mocap)
    for name in names:
        ship_rival(name, args.data, args.models, retrain=args.retrain)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
