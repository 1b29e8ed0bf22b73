"""Do other PPO settings track a clip better? Learning curves of tracking runs side by side.

    python experiments/ppo_settings.py RUN [RUN ...] [--up-to 1000000] [--name ppo_settings]

Each RUN is an `imitation.train` run folder on the same clip; its label is how its saved config
differs from the defaults. Compared by samples (the learning-curve CSVs that the eval callback
writes every eval_every samples: deterministic episode from frame 0, and the random-start training
episodes), so machine load does not enter; wall time is reported as measured.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from benchmarks.lib.common import header, plot_learning_curve, provenance, write_results
from benchmarks.lib.run_label import label
from cosmo.dataclass_cli import to_dict
from experiments import RESULTS
from imitation.callbacks import read_curve
from imitation.run_folder import RunFolder, read_run_config


def summarize(run: Path, up_to: int) -> dict:
    folder = RunFolder(run)
    config, clip = read_run_config(folder)
    rows = [r for r in read_curve(folder.learning_curve) if r["samples"] <= up_to]
    if not rows:
        raise ValueError(f"{run}: no learning-curve rows up to {up_to} samples")
    last = rows[-5:]
    return {
        "run": str(run), "label": label(config), "clip": clip["source_sha256"], "samples": int(rows[-1]["samples"]),
        "wall_s": rows[-1]["wall_s"], "curve": rows,
        "best_eval_return": max(r["eval_normalized_return"] for r in rows),
        "best_eval_length": max(r["eval_normalized_length"] for r in rows),
        "last5_eval_return": float(np.mean([r["eval_normalized_return"] for r in last])),
        "last5_eval_length": float(np.mean([r["eval_normalized_length"] for r in last])),
        "last5_train_return": float(np.mean([r["train_normalized_return"] for r in last])),
        "last5_train_length": float(np.mean([r["train_normalized_length"] for r in last])),
        "config": to_dict(dataclasses.replace(config, clip=None, out=None)),
    }


def plot(runs: list[dict], path: Path) -> None:
    fig = Figure(figsize=(12, 4.2), constrained_layout=True)
    axes = fig.subplots(1, 2)
    for k, r in enumerate(runs):
        for ax, key in zip(axes, ("normalized_return", "normalized_length")):
            plot_learning_curve(ax, r["curve"], key, f"C{k}", r["label"])
    axes[0].legend(fontsize=7, loc="upper left")
    fig.suptitle("PPO settings on the same clip")
    fig.savefig(path, dpi=100)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", type=Path, nargs="+", help="imitation.train run folders on the same clip")
    ap.add_argument("--up-to", type=int, default=1_000_000, help="compare the curves up to this many samples")
    ap.add_argument("--name", default="ppo_settings", help="results file stem")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    runs = [summarize(r, args.up_to) for r in args.runs]
    if len({r["clip"] for r in runs}) > 1:
        ap.error("the runs track different clips (source sha256 differs)")
    png = args.out / f"{args.name}.png"
    args.out.mkdir(parents=True, exist_ok=True)
    plot(runs, png)
    record = {**header(), "up_to": args.up_to, "runs": runs, "plot": png.name}
    lines = [
        "# PPO settings compared on one clip", "",
        f"{provenance(record)}. Curves up to {args.up_to} samples; \"last 5\": the mean of the last five",
        "learning-curve points (less noisy than one deterministic episode).", "",
        "| settings | samples | wall (min) | best frame-0 return | best frame-0 length | last 5: frame-0 return | length | training return | length |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in runs:
        lines.append(f"| {r['label']} | {r['samples']} | {r['wall_s'] / 60:.1f} | {r['best_eval_return']:.3f} | {r['best_eval_length']:.3f} "
                     f"| {r['last5_eval_return']:.3f} | {r['last5_eval_length']:.3f} | {r['last5_train_return']:.3f} | {r['last5_train_length']:.3f} |")
    lines += ["", f"![curves]({png.name})"]
    write_results(args.name, record, "\n".join(lines), args.out)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
