"""`python -m sim.metrics clip.npz [more clips] [--json out.json]`: one table row per clip."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from cosmo.cli import cli_main
from cosmo.data.atomic import atomic_path
from cosmo.data.clip import load_clip
from sim.metrics.dynamics import RootForceConfig
from sim.metrics.report import MetricsConfig, clip_metrics, format_table


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m sim.metrics", description=__doc__)
    p.add_argument("clips", nargs="+", type=Path, help="clip files (.npz); humanoid metrics need qpos (sim.retarget)")
    p.add_argument("--json", type=Path, help="also write every number to this JSON file")
    p.add_argument("--contact-model", choices=("coulomb", "mujoco"), default="coulomb",
                   help="residual root force: best Coulomb contact forces at the feet (default) or MuJoCo's soft "
                        "contacts at the pose as is")
    p.add_argument("--also-mujoco-contacts", action="store_true", help="report both contact models")
    return p


def _write_json(path: Path, record: dict) -> None:
    with atomic_path(path) as tmp, open(tmp, "w") as fh:
        json.dump(record, fh, indent=2)
        fh.write("\n")


@cli_main
def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    config = MetricsConfig(root_force=RootForceConfig(contact_model=args.contact_model),
                           also_mujoco_contacts=args.also_mujoco_contacts)
    rows = []
    for path in args.clips:
        rows.append((path.stem, clip_metrics(load_clip(path), config)))
    print(format_table(rows))
    if args.json is not None:
        records = [{"name": name, "file": str(path), **m} for (name, m), path in zip(rows, args.clips)]
        _write_json(args.json, {"clips": records})
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
