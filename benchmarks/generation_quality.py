"""COSMO against its rivals on held-out real motion (issue: Baselines, paper section 4).

    python benchmarks/generation_quality.py [--quick] [--data data/bandai2.npz] [--out benchmarks/results]
        [--cache runs/generation_quality] [--fractions F ...] [--unseen-styles STYLE ...] [--clips-dir DIR [--clips-name NAME]]

Sections (all in one run, one machine):
  1. plausible diversity against the fraction of COSMO's memory bank (10/30/50/100 %) for COSMO
     and copy-paste: the paper's averaged joint std, and APD over K samples sharing s_0, s_L
     (the networks' data-fraction sweep is not run: benchmarks/generation/diversity.py says why);
  2. transition error on held-out D_R gaps of P = 40: COSMO vs Baseline1-3 vs
     linear / SLERP / zero-velocity: mean joint error (mm), L2P, NPSS;
  3. non-linearity: right-foot height over a COSMO transition with the second clip
     rotated by 0, 45, 90, 135, 180 degrees (plot);
  4. style space: t-SNE of style features of D_T against D_R (plot);
  5. kinematic plausibility of whole generated sequences (480 frames, 3 references;
     the committed evaluation pairs, benchmarks/pairs.json, x 3 seeds for every method row,
     published and improved): foot skate, skating ratio, penetration, float, goal error, seam
     jerk, with held-out mocap as the reference row and, with --clips-dir, a folder of your own
     clips (pNN_sS.npz|bvh|amc, one per pair and seed: benchmarks/lib/user_clips.py) as one more row;
  6. a style the networks never saw: the local network retrained without one style's D_T takes,
     judged by a style classifier of real motion.
The rivals are the shipped ones in --models (models/, `python -m cosmo.train_rivals`); a --models
folder without them gets them trained with COSMO's settings and cached under --cache
(runs/generation_quality/, keyed by their resolved training config), as are study 6's local
networks. The studies live in benchmarks/generation/.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from benchmarks.generation.budget import FULL, QUICK
from benchmarks.generation.cache import default_cache
from benchmarks.generation.report import markdown
from benchmarks.generation.run import run_studies
from benchmarks.lib.common import REPO, RESULTS, write_results
from benchmarks.lib.rows import ROWS


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="reduced budget for CI (< 5 minutes)")
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--models", type=Path, default=REPO / "models", help="the shipped COSMO weights")
    ap.add_argument("--out", type=Path, help="results folder (default benchmarks/results; runs/results_quick for --quick: CI-size runs are not results)")
    ap.add_argument("--cache", type=Path, help="trained-model cache (default runs/generation_quality, or ..._quick for --quick)")
    ap.add_argument("--fractions", type=float, nargs="+", help="override the fractions of the bank in the diversity study (0-1]")
    ap.add_argument("--clips-dir", type=Path, help="a folder of your generator's clips, pNN_sS.npz|bvh|amc, as one more row of study 5")
    ap.add_argument("--clips-name", help="--clips-dir: the row's name (default: the folder's name)")
    ap.add_argument("--unseen-styles", nargs="+", help="override the styles left out one at a time in the unseen-style study (default: every style of the held-out walks)")
    args = ap.parse_args(argv)
    if args.unseen_styles:  # checked here, not after the hours of study before the unseen-style one
        from cosmo.data.dataset import load_dataset

        known = sorted(set(load_dataset(args.data).style.tolist()))
        unknown = [x for x in args.unseen_styles if x not in known]
        if unknown:
            ap.error(f"--unseen-styles {unknown}: not styles of {args.data}; its styles are {known}")
    if args.clips_name is not None and args.clips_dir is None:
        ap.error("--clips-name names the --clips-dir row; give --clips-dir")
    args.user = None
    if args.clips_dir is not None:  # read and converted here, not after the hours of study before study 5
        from benchmarks.generation.budget import FULL, QUICK
        from benchmarks.lib.user_clips import UserClipsError, read_folder

        name = args.clips_name or args.clips_dir.resolve().name
        if name in ROWS or name.startswith("mocap"):
            ap.error(f"--clips-name {name!r} is a built-in row's name; give another")
        try:
            args.user = (name, read_folder(args.clips_dir, name, (QUICK if args.quick else FULL).kinematic_pairs))
        except UserClipsError as exc:
            ap.error(str(exc))
    if args.out is None:
        args.out = REPO / "runs" / "results_quick" if args.quick else RESULTS
    if args.cache is None:
        args.cache = default_cache(args.quick)
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    budget = QUICK if args.quick else FULL
    if args.fractions:
        budget = dataclasses.replace(budget, fractions=tuple(args.fractions))
    if args.unseen_styles:
        budget = dataclasses.replace(budget, unseen_styles=tuple(args.unseen_styles))
    record = run_studies(args.data, args.models, args.out, args.cache, budget, args.quick, args.user)
    write_results("generation_quality" + ("_quick" if args.quick else ""), record, markdown(record), args.out)
    print(markdown(record))


if __name__ == "__main__":
    main()
