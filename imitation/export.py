"""Ship a trained policy: `python -m imitation.export runs/NAME --out models/tracker`.

Writes a run folder that `imitation.evaluate` and `imitation.train --init` read, holding only what
the policy needs: config.json (the resolved training config and its clips' provenance),
final_model.zip (the PPO weights, with the optimizer's moment estimates dropped: they are twice
the weights' size and fine-tuning starts a fresh optimizer anyway), vecnormalize.pkl (the
observation normalisation), learning_curve.csv, learning_curve.png and lineage.json (every stage of
training that led to it: imitation.lineage). Not the training clips
(`--clip` tells evaluation what to track), checkpoints or logs. Written to a temporary folder and
renamed into place, so an existing --out is replaced whole or not at all.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from stable_baselines3 import PPO

from cosmo.cli import cli_main
from cosmo.paths import relative_paths, repository_root
from imitation.callbacks import read_curve, write_curve
from imitation.clip_source import file_sha256
from imitation.errors import RunFolderError
from imitation.lineage import Stage, read_lineage, write_lineage
from imitation.run_folder import RunFolder, read_run_config, trained_samples


def plot_learning_curve(csv_path: Path, png_path: Path, title: str, mark_samples: int | None = None) -> Path:
    """Return, length and success of a run's evaluations and training episodes against samples
    (a dotted vertical line at `mark_samples`, if given)."""
    from matplotlib.figure import Figure

    rows = read_curve(csv_path)
    s = [r["samples"] for r in rows]
    fig = Figure(figsize=(8, 4), constrained_layout=True)
    ax = fig.subplots()
    for key, style, label in (("eval_normalized_return", "-", "evaluation from frame 0: normalized return"),
                              ("eval_normalized_length", "-", "evaluation from frame 0: normalized length"),
                              ("train_normalized_return", "--", "training episodes (random starts): return"),
                              ("train_success_rate", ":", "training episodes: success")):
        ax.plot(s, [r[key] for r in rows], ls=style, label=label)
    if mark_samples is not None:
        ax.axvline(mark_samples, color="grey", ls=":", lw=1)
    ax.set_xlabel("PPO samples")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title)
    fig.savefig(png_path, dpi=90)
    return png_path


@contextmanager
def staged_policy_folder(out: Path) -> Iterator[RunFolder]:
    """A fresh run folder to fill; on leaving the block it replaces `out` whole (renamed into place),
    and on an error nothing of `out` changes."""
    out = Path(out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=f".{out.name}.") as tmp:
        staged = RunFolder(Path(tmp) / out.name)
        staged.root.mkdir()
        yield staged
        if out.exists():
            out.rename(Path(tmp) / "previous")
        staged.root.rename(out)


def save_without_optimizer(model: PPO, path: Path) -> None:
    """Save the PPO model with a fresh optimizer (its moment estimates are not worth shipping)."""
    policy = model.policy
    policy.optimizer = policy.optimizer_class(policy.parameters(), lr=model.lr_schedule(1.0), **policy.optimizer_kwargs)
    model.tensorboard_log = None  # the run's log folder (a path of the machine that trained it) is not shipped
    model.save(str(path))


def copy_learning_curve(csv_path: Path, staged: RunFolder, title: str, until: int | None = None) -> None:
    """The run's learning_curve.csv (its rows up to `until` samples, if given) and its plot into the
    staged folder, if the run has one."""
    if csv_path.is_file():
        if until is None:
            shutil.copy2(csv_path, staged.learning_curve)
        else:
            write_curve(staged.learning_curve, [r for r in read_curve(csv_path) if r["samples"] <= until])
        plot_learning_curve(staged.learning_curve, staged.root / "learning_curve.png", title)


def joined_curves(start: list[dict[str, float]], tuned: list[dict[str, float]], start_samples: int) -> list[dict[str, float]]:
    """The start run's learning-curve rows, then the tuned run's with its samples offset by the
    start's `start_samples` and its wall time by the start's last row."""
    wall_s = start[-1]["wall_s"] if start else 0.0
    return [*start, *({**r, "samples": r["samples"] + start_samples, "wall_s": r["wall_s"] + wall_s} for r in tuned)]


def write_joined_curve(start_csv: Path, tuned_csv: Path, start_samples: int, staged: RunFolder, title: str,
                       until: int | None = None) -> None:
    """The start run's learning curve followed by the tuned run's (joined_curves; its rows up to
    `until` of its own samples, if given) into the staged folder, with its plot marking where the
    second begins."""
    tuned = [r for r in read_curve(tuned_csv) if until is None or r["samples"] <= until]
    write_curve(staged.learning_curve, joined_curves(read_curve(start_csv), tuned, start_samples))
    plot_learning_curve(staged.learning_curve, staged.root / "learning_curve.png", title, mark_samples=start_samples)


def init_history(run: RunFolder) -> tuple[RunFolder, int] | None:
    """For a run fine-tuned with --init: (the init's run folder, its trained samples), checked to
    be the very model the run started from (the sha256 its config recorded); None for a run
    trained from scratch. An error when the init folder is gone or holds another model since."""
    config, info = read_run_config(run)
    if config.init is None:
        return None
    init = RunFolder(Path(config.init))
    model, _ = init.model_files("final")
    if file_sha256(model) != info.get("init_model_sha256"):
        raise RunFolderError(
            f"{run.root} was fine-tuned from {init.root}, whose model has changed since (sha256 {file_sha256(model)[:12]}..., "
            f"the run recorded {str(info.get('init_model_sha256'))[:12]}...): its training history cannot be joined"
        )
    return init, trained_samples(model)


def run_stage(run: RunFolder, earlier: list[Stage], samples: int, init: Path | None) -> Stage:
    """The stage a run adds to its init's lineage (`earlier`): what it trained on, its own samples
    and the total, the hours of its learning curve, and the commit and start its config recorded."""
    config, info = read_run_config(run)
    curve = read_curve(run.learning_curve) if run.learning_curve.is_file() else []
    data = {"filter": info.get("filter"), "mirror": config.mirror, "speeds": list(config.speeds),
            **({"content_speeds": list(config.content_speeds)} if config.content_speeds else {}), "n_clips": info.get("n_clips", 1),
            "n_frames": info.get("n_frames")}
    folders = [Path(c).name for c in config.clips if not str(c).endswith(".npz")]  # clip folders beside the datasets
    what = "the clip" if config.clip is not None else (
        f"split {config.split}, {', '.join(config.content) or 'every content'}" + (f" and the clip folder(s) {', '.join(folders)}" if folders else ""))
    levers = [", with mirror images" if config.mirror else "", f", speeds {list(config.speeds)}" if config.speeds else "",
              f", content speeds {list(config.content_speeds)}" if config.content_speeds else "",
              f", start-velocity noise {config.env.start_velocity_noise_radps:g} rad/s" if config.env.start_velocity_noise_radps else "",
              f", pushes every {config.env.push_interval_s:g} s" if config.env.push_interval_s else ""]
    how = f"imitation.train{f' --init {init.name}' if init is not None else ''} on {what}{''.join(levers)}"
    previous = earlier[-1].total_samples if earlier else 0
    return Stage(stage=len(earlier) + 1, how=how, data=data, samples=samples, total_samples=previous + samples,
                 hours=(curve[-1]["wall_s"] / 3600) if curve else 0.0, commit=info.get("code_commit"),
                 date=info.get("started") or "", init=init.name if init is not None else None)


def export_policy(run_dir: Path, out: Path, files: tuple[Path, Path] | None = None) -> Path:
    """Copy the shippable part of a finished run to `out` (module docstring); returns `out`. A run
    fine-tuned with --init is exported with its whole history: its model records the init's samples
    and its own together, and its learning curve is the init's followed by its own (offset; the plot
    marks where the fine-tune began). `files` (model zip, VecNormalize pickle) exports those weights
    of the run (a checkpoint chosen by imitation.selection) instead of its final ones; the learning
    curve then ends at their samples."""
    run = RunFolder(Path(run_dir).resolve())
    model_path, stats_path = run.weight_files("final", files, "export")
    until = trained_samples(model_path) if files is not None else None
    history = init_history(run)
    out = Path(out).resolve()
    with staged_policy_folder(out) as staged:
        model = PPO.load(str(model_path), device="cpu")
        earlier = read_lineage(history[0].root) if history is not None else []
        write_lineage(staged.root, [*earlier, run_stage(run, earlier, model.num_timesteps, history[0].root if history else None)])
        if history is not None:
            model.num_timesteps += history[1]
        save_without_optimizer(model, staged.final_model)
        shutil.copy2(stats_path, staged.final_vecnormalize)
        # its paths relative to the checkout it is shipped into (outside one: to the folder it is in)
        record = json.loads(run.config_json.read_text())
        staged.config_json.write_text(json.dumps(relative_paths(record, repository_root(out.parent) or out.parent), indent=2) + "\n")
        if history is not None and history[0].learning_curve.is_file() and run.learning_curve.is_file():
            write_joined_curve(history[0].learning_curve, run.learning_curve, history[1], staged,
                               f"training of {out.name} (fine-tuned from {history[0].root.name} at the dotted line)", until)
        else:
            copy_learning_curve(run.learning_curve, staged, f"training of {out.name}", until)
    return out


@cli_main
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m imitation.export", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", type=Path, help="a finished imitation.train run folder")
    ap.add_argument("--out", type=Path, required=True, help="folder to write (replaced if it exists)")
    args = ap.parse_args(argv)
    out = export_policy(args.run, args.out)
    size = sum(p.stat().st_size for p in out.iterdir()) / 2**20
    print(f"wrote {out} ({size:.1f} MiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
