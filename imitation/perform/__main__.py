"""`python -m imitation.perform`: the command line of imitation.perform (its docstring)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosmo.cli import cli_main
from cosmo.dataclass_cli import add_arguments, from_namespace
from cosmo.generate import GenerateConfig, parse_command_line
from cosmo.generate import parser as generate_parser
from imitation.perform import PerformConfig, perform, write
from imitation.perform import __doc__ as DOC


def parser() -> argparse.ArgumentParser:
    p = generate_parser()
    p.prog, p.description = "python -m imitation.perform", DOC
    add_arguments(p, PerformConfig, group=False, bool_defaults=False)
    return p


def summary(out: Path, plan: Path, meta: dict) -> str:
    """The line the command prints."""
    r = meta["performed"]
    line = f"wrote {out} ({plan.name} beside it): "
    if r["whole"]:
        g = r["goal_error"]
        line += f"performed whole, {r['frames_performed']} frames; goal error {g['root_m'] * 100:.0f} cm / {g['heading_deg']:.1f} deg"
    else:
        line += f"NOT whole: performed {r['frames_performed']} of {r['frames_requested']} frames before the loop gave up"
    dev = r["plan_deviation"]
    return (line + f"; plan deviation {dev['root_relative_mpjpe_mm']:.0f} mm (root path {dev['root_path_mm']:.0f} mm); "
            f"{r['attempts']} attempts, {r['redraws']} redraws, {r['backups']} backups; {r['seconds']:.0f} s")


@cli_main
def main(argv: list[str] | None = None) -> int:
    ns = parse_command_line(parser(), argv)
    config = from_namespace(PerformConfig, ns, "imitation.perform")
    args = from_namespace(GenerateConfig, ns, "imitation.perform")
    performed = perform(args, config)
    out, plan = write(performed, ns.out)
    print(summary(out, plan, performed.clip.meta))
    return 0 if performed.whole else 1


if __name__ == "__main__":
    sys.exit(main())
