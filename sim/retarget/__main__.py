"""`python -m sim.retarget clip.npz --out clip_qpos.npz [--<config field> VALUE ...]`

Retargets a clip onto the humanoid (qpos, qvel into the clip file, settings and residuals in
meta["retarget"]). The output is written atomically: on any error no output file is left.
Every field of RetargetConfig is an option (--max-iters 30, --backend mink, --no-ground-correction,
...; cosmo.dataclass_cli).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tqdm import tqdm

from cosmo.cli import cli_main, deprecated_alias
from cosmo.data.clip import load_clip, save_clip
from cosmo.dataclass_cli import add_arguments, from_namespace
from sim.retarget.config import RetargetConfig
from sim.retarget.errors import RetargetError
from sim.retarget.pipeline import retarget_clip


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m sim.retarget", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("clip", type=Path, help="input clip file (.npz)")
    p.add_argument("--out", type=Path, required=True, help="output clip file (.npz), may be the input")
    p.add_argument("--progress-bar", action=argparse.BooleanOptionalAction, default=True, help="show a progress bar")
    deprecated_alias(p, "--quiet", "--no-progress-bar")  # one name with the other commands (issue 49)
    add_arguments(p, RetargetConfig, group=False)
    return p


def config_from_args(args: argparse.Namespace) -> RetargetConfig:
    """RetargetConfig from the parsed options (unset options keep their defaults)."""
    return from_namespace(RetargetConfig, args, "retarget config", RetargetError)


@cli_main
def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    config = config_from_args(args)
    if args.out.suffix != ".npz":
        raise RetargetError(f"--out must be a .npz clip file, got {args.out}")
    clip = load_clip(args.clip)
    with tqdm(total=clip.n_frames, unit="frame", desc=f"retarget {args.clip.name}", disable=not args.progress_bar) as bar:
        result = retarget_clip(clip, config, progress=bar.update)
    save_clip(args.out, result.clip)
    info = result.clip.meta["retarget"]
    print(
        f"wrote {args.out}: {clip.n_frames} frames, scale {info['targets']['scale']:.3f}, "
        f"IK residual {info['residual_mean_mm']:.1f} mm mean / {info['residual_max_mm']:.1f} mm max, "
        f"{info['iterations_mean']:.1f} IK iterations per frame, {clip.n_frames / info['seconds']:.0f} frames/s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
