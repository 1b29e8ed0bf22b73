"""Train the rivals the benchmarks compare COSMO with into models/, so that a fresh machine reads them
instead of training them first (physical_plausibility otherwise spends about 90 min of its run on them).

    python benchmarks/ship_rivals.py [--methods baseline1,baseline2,baseline3,vae,gan] [--data data/bandai2.npz]
        [--models models] [--retrain]

Each rival is trained exactly as benchmarks/generation/rivals.py trains it on the whole dataset (its
full budget; Baseline1-3 with models/global's own settings, the VAE and GAN on both splits) into
models/<name>/: model.pt, config.json, loss.csv, loss.png, and provenance.json (command, date,
commit, machine, the dataset's digest, minutes). checkpoint.pt is written beside it and not committed.
model.pt appears only once a training has finished, so an interrupted one never reads as shipped, and
the same command continues it from its checkpoint; a finished rival is kept unless --retrain.
physical_plausibility reads models/ as soon as it holds every rival its methods need.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import time
from pathlib import Path

from benchmarks.generation.budget import FULL, Budget
from benchmarks.generation.cache import file_digest
from benchmarks.generation.rivals import SHIPPED_RIVALS, rival_run
from benchmarks.lib.common import DEFAULT_MOCAP, REPO, ensure_dataset, header
from cosmo.data.atomic import atomic_path
from cosmo.train import train_network


def ship_rival(name: str, data: Path, models: Path, budget: Budget = FULL, retrain: bool = False) -> Path:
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
    train_network(dataclasses.replace(run, train=dataclasses.replace(run.train, out=out, progress=True, resume=True)))
    record = {**header(), "rival": name, "data": str(data), "data_sha256": file_digest(data),
              "minutes_this_invocation": (time.perf_counter() - t0) / 60}  # fmt: skip
    with atomic_path(out / "provenance.json") as tmp:
        tmp.write_text(json.dumps(record, indent=2) + "\n")
    print(f"[ship] {name}: trained into {out} in {record['minutes_this_invocation']:.1f} min", flush=True)
    return out / "model.pt"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--methods", default=",".join(SHIPPED_RIVALS), help=f"comma-separated rivals, of {list(SHIPPED_RIVALS)}")
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP, help="built into --data first if it does not exist")
    ap.add_argument("--models", type=Path, default=REPO / "models", help="the models folder (its global/ gives Baseline1-3's settings)")
    ap.add_argument("--retrain", action="store_true", help="train again the rivals already shipped")
    args = ap.parse_args(argv)
    names = [n for n in args.methods.split(",") if n]
    unknown = sorted(set(names) - set(SHIPPED_RIVALS))
    if not names or unknown:
        raise SystemExit(f"--methods: unknown or no rival(s) {unknown}; the rivals are {list(SHIPPED_RIVALS)}")
    if not (args.models / "global" / "config.json").is_file():
        raise SystemExit(f"--models {args.models}: no global/config.json (Baseline1-3 copy the shipped COSMO global model's settings)")
    ensure_dataset(args.data, args.mocap)
    for name in names:
        ship_rival(name, args.data, args.models, retrain=args.retrain)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
