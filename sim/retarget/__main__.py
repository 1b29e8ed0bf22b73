"""`python -m sim.retarget clip.npz --out clip_qpos.npz [--<config field> VALUE ...]`

Retargets a clip onto the humanoid (qpos, qvel into the clip file, settings and residuals in
meta["retarget"]). The output is written atomically: on any error no output file is left.
Every field of RetargetConfig is an option (--max-iters 30, --backend mink, ...).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import fields
from pathlib import Path

from tqdm import tqdm

from cosmo.data.clip import load_clip, save_clip
from cosmo.data.errors import MotionDataError
from sim.retarget.config import RetargetConfig, field_docs
from sim.retarget.errors import RetargetError
from sim.retarget.pipeline import retarget_clip


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m sim.retarget", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("clip", type=Path, help="input clip file (.npz)")
    p.add_argument("--out", type=Path, required=True, help="output clip file (.npz), may be the input")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    docs = field_docs(RetargetConfig)
    defaults = RetargetConfig()
    for f in fields(RetargetConfig):
        flag = "--" + f.name.replace("_", "-")
        default = getattr(defaults, f.name)
        help_text = f"{docs.get(f.name, '')} (default: {default})".replace("%", "%%")
        if isinstance(default, bool):
            p.add_argument(flag, dest=f.name, type=_parse_bool, metavar="{true,false}", help=help_text)
        elif isinstance(default, tuple):
            p.add_argument(flag, dest=f.name, type=float, nargs=len(default), metavar="W", help=help_text)
        else:
            p.add_argument(flag, dest=f.name, type=type(default), help=help_text)
    return p


def _parse_bool(text: str) -> bool:
    if text.lower() in ("1", "true", "yes", "on"):
        return True
    if text.lower() in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")


def config_from_args(args: argparse.Namespace) -> RetargetConfig:
    """RetargetConfig from the parsed options (unset options keep their defaults)."""
    given = {f.name: getattr(args, f.name) for f in fields(RetargetConfig) if getattr(args, f.name) is not None}
    return RetargetConfig.from_dict(given)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        config = config_from_args(args)
        if args.out.suffix != ".npz":
            raise RetargetError(f"--out must be a .npz clip file, got {args.out}")
        clip = load_clip(args.clip)
        with tqdm(total=clip.n_frames, unit="frame", desc=f"retarget {args.clip.name}", disable=args.quiet) as bar:
            result = retarget_clip(clip, config, progress=bar.update)
        save_clip(args.out, result.clip)
    except (MotionDataError, RetargetError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not args.quiet:
        info = result.clip.meta["retarget"]
        print(
            f"wrote {args.out}: {clip.n_frames} frames, scale {info['targets']['scale']:.3f}, "
            f"IK residual {info['residual_mean_mm']:.1f} mm mean / {info['residual_max_mm']:.1f} mm max, "
            f"{info['iterations_mean']:.1f} IK iterations per frame, {clip.n_frames / info['seconds']:.0f} frames/s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
