"""The training loop every COSMO network shares: Adam, epochs with a progress
bar, per-epoch validation, loss log (CSV) and plot (PNG), a resumable
checkpoint each epoch, the resolved config beside the run."""

from __future__ import annotations

import csv
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from matplotlib.figure import Figure
from tqdm import tqdm

from cosmo.errors import ConfigError
from cosmo.models.checkpoint import load_checkpoint, save_checkpoint
from cosmo.training.config import TrainConfig, to_json


@dataclass
class Task:
    """What one network's training needs from the shared loop."""

    kind: str
    model: torch.nn.Module
    n_train: int
    """Number of training samples per epoch."""
    loss: Callable[[np.ndarray, np.random.Generator], torch.Tensor]
    """Loss of a batch given the sample indices (and a generator for random choices)."""
    validate: Callable[[], dict[str, float]]
    """Held-out metrics (D_R), in physical units."""
    payload: Callable[[], dict]
    """Everything besides the weights that a model file needs (config, normalizers)."""
    step: Callable[[np.ndarray, np.random.Generator, torch.optim.Optimizer], float] | None = None
    """A custom optimisation step (GAN: critic then generator); None = minimise `loss`."""
    parameters: Callable[[], list] | None = None
    """Parameters of the loop's Adam (None = all of the model's)."""
    monitor: str | None = None
    """The validation key early stopping watches (lower is better; TrainConfig.patience); None: the task has none."""


def _check_patience(task: Task, cfg: TrainConfig) -> None:
    if cfg.patience < 0 or cfg.patience_after < 0:
        raise ConfigError(f"patience and patience_after must be >= 0, got {cfg.patience} and {cfg.patience_after}")
    if cfg.patience and task.monitor is None:
        raise ConfigError(f"the {task.kind} task has no held-out measure to stop early on; give --patience 0")
    if cfg.patience and cfg.val_every != 1:
        raise ConfigError(f"early stopping validates every epoch: give --val-every 1, not {cfg.val_every}")
    if cfg.patience and cfg.epochs < cfg.patience_after:
        raise ConfigError(f"--epochs {cfg.epochs} is below --patience-after {cfg.patience_after}: the patience would never count")


def stop_early(history: list[dict], monitor: str, patience: int, after: int) -> bool:
    """Whether the monitored measure of `history` (one row an epoch, lower is better) has not improved on
    its best for `patience` epochs, counting only epochs after the first `after`."""
    if patience <= 0 or len(history) <= after:
        return False
    values = [h[monitor] for h in history]
    best = int(np.nanargmin(values))
    return len(history) - 1 - max(best, after - 1) >= patience


def train(task: Task, cfg: TrainConfig, model_config: object, options: object | None = None) -> dict:
    """Run (or resume) a task's training; config.json gets the training config, the network's
    command-line options (`options`, e.g. loss weights) and the model config, merged."""
    if cfg.val_every < 1:
        raise ConfigError(f"val_every must be >= 1 (epochs between validations), got {cfg.val_every}")
    _check_patience(task, cfg)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.json").write_text(to_json(cfg, *([options] if options is not None else []), model_config) + "\n")
    if cfg.torch_threads:
        torch.set_num_threads(cfg.torch_threads)
    torch.manual_seed(cfg.seed)
    params = task.parameters() if task.parameters is not None else task.model.parameters()
    opt = torch.optim.Adam(params, lr=cfg.lr, betas=(cfg.beta1, cfg.beta2))
    ckpt_path = out / "checkpoint.pt"
    start_epoch, step, history, best = _resume(task, opt, ckpt_path) if cfg.resume and ckpt_path.is_file() else (0, 0, [], None)
    rng = np.random.default_rng(cfg.seed + 1000 * start_epoch)
    stopped = bool(cfg.patience) and stop_early(history, task.monitor, cfg.patience, cfg.patience_after)
    for epoch in range(start_epoch, cfg.epochs if not stopped else start_epoch):
        losses, t0 = [], time.perf_counter()
        step = _epoch(task, cfg, opt, rng, epoch, step, losses)
        capped = bool(cfg.max_steps and step >= cfg.max_steps)
        row = {"epoch": epoch + 1, "step": step, "train_loss": float(np.mean(losses)), **_validation(task, cfg, history, epoch, capped),
               "seconds": time.perf_counter() - t0}
        history.append(row)
        tqdm.write(f"{task.kind} epoch {epoch + 1}: " + ", ".join(f"{k} {v:.4g}" for k, v in row.items() if k not in ("epoch",)))
        if cfg.patience and int(np.nanargmin([h[task.monitor] for h in history])) == len(history) - 1:
            best = {k: v.detach().clone() for k, v in task.model.state_dict().items()}  # the best epoch's weights so far
        save_checkpoint(ckpt_path, {**model_payload(task, history), "optimizer": opt.state_dict(), "epoch": epoch + 1, "step": step,
                                    **({"best_state_dict": best} if best is not None else {})})
        write_log(out, history)
        if capped:
            break
        if cfg.patience and stop_early(history, task.monitor, cfg.patience, cfg.patience_after):
            tqdm.write(f"{task.kind}: {task.monitor} has not improved for {cfg.patience} epochs after epoch {cfg.patience_after}: stopped")
            break
    if not history:
        return {}
    if best is not None:  # early stopping: the model is the best epoch's
        task.model.load_state_dict(best)
    # model.pt only once the run has finished (a resumed finished run writes it again, from its
    # checkpoint): an interrupted run leaves checkpoint.pt, never a model.pt that reads as final.
    save_checkpoint(out / "model.pt", model_payload(task, history))
    return history[int(np.nanargmin([h[task.monitor] for h in history]))] if best is not None else history[-1]


def _resume(task: Task, opt: torch.optim.Optimizer, ckpt_path: Path) -> tuple[int, int, list[dict], dict | None]:
    """(epoch, step, history, the best epoch's weights when early stopping kept them) of a checkpoint,
    its weights and optimizer state loaded."""
    data = load_checkpoint(ckpt_path, (task.kind,))
    task.model.load_state_dict(data["state_dict"])
    opt.load_state_dict(data["optimizer"])
    print(f"resumed {ckpt_path} at epoch {int(data['epoch'])}")
    return int(data["epoch"]), int(data["step"]), list(data["history"]), data.get("best_state_dict")


def _epoch(task: Task, cfg: TrainConfig, opt: torch.optim.Optimizer, rng: np.random.Generator, epoch: int, step: int,
           losses: list[float]) -> int:
    """One epoch's optimisation steps (up to cfg.max_steps in all), their losses appended to `losses`;
    the step count after it."""
    task.model.train()
    order = rng.permutation(task.n_train)
    steps_per_epoch = max(1, int(np.ceil(task.n_train / cfg.batch_size)))
    bar = tqdm(range(steps_per_epoch), desc=f"{task.kind} epoch {epoch + 1}/{cfg.epochs}", disable=not cfg.progress_bar, leave=False)
    for b in bar:
        idx = order[b * cfg.batch_size : (b + 1) * cfg.batch_size]
        if task.step is not None:
            losses.append(task.step(idx, rng, opt))
        else:
            loss = task.loss(idx, rng)
            opt.zero_grad()
            loss.backward()
            opt.step()
            losses.append(loss.item())
        step += 1
        bar.set_postfix(loss=f"{np.mean(losses[-20:]):.4f}")
        if cfg.max_steps and step >= cfg.max_steps:
            break
    task.model.eval()
    return step


def _validation(task: Task, cfg: TrainConfig, history: list[dict], epoch: int, capped: bool) -> dict[str, float]:
    """The held-out metrics on the epochs that validate (the first, the last, every cfg.val_every-th);
    NaN in the same columns on the others."""
    if not history or capped or epoch + 1 == cfg.epochs or (epoch + 1) % cfg.val_every == 0:
        with torch.no_grad():
            return task.validate()
    return {k: float("nan") for k in history[0] if k not in ("epoch", "step", "train_loss", "seconds")}


def model_payload(task: Task, history: list[dict]) -> dict:
    """What model.pt holds (and the checkpoint besides its optimizer state): the weights, the task's payload and the epochs' log."""
    return {"kind": task.kind, "state_dict": task.model.state_dict(), **task.payload(), "history": history}


def write_log(out: Path, history: list[dict]) -> None:
    """Write the epochs' log rows to out/loss.csv and plot each metric against the epoch into out/loss.png."""
    keys = list(history[0])
    with open(out / "loss.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(history)
    metrics = [k for k in keys if k not in ("epoch", "step", "seconds")]
    fig = Figure(figsize=(4 * len(metrics), 3))
    axes = fig.subplots(1, len(metrics), squeeze=False)
    for ax, k in zip(axes[0], metrics):
        ax.plot([h["epoch"] for h in history], [h[k] for h in history], marker="o")
        ax.set_xlabel("epoch")
        ax.set_title(k)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "loss.png", dpi=80)
