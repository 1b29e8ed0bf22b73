"""Training the global composition network on random clips of 10 + P frames (eq. 2.7)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import torch

from cosmo.data.dataset import MotionDataset
from cosmo.dataclass_cli import inline
from cosmo.models.baselines.classical import linear_fill
from cosmo.models.batches import window_arrays
from cosmo.models.features import Normalizer
from cosmo.models.transition import BASELINE_SWITCHES, CONTEXT, TransitionConfig, TransitionModel
from cosmo.training.config import TrainConfig, doc
from cosmo.training.local_task import train_clip_mask, with_split
from cosmo.training.loop import Task


@dataclass(frozen=True)
class TransitionTrainConfig:
    """Options of `cosmo.train global`: the network's architecture, the gaps trained and the name stored."""

    model: TransitionConfig = inline(TransitionConfig(), "the network's architecture (what its model file records)")
    gap_min: int = doc("shortest gap drawn per batch (P = gap for the paper's fixed setting)", default=30)
    kind: str = doc("name stored in the model file ('global' for COSMO; baseline names otherwise)", default="global")


def baseline_options(name: str, arch: TransitionTrainConfig | None = None) -> TransitionTrainConfig:
    """`arch` (default: COSMO's options) with Baseline `name`'s switches off (BASELINE_SWITCHES),
    stored in its model file as kind `name`."""
    arch = arch or TransitionTrainConfig()
    return dataclasses.replace(arch, model=dataclasses.replace(arch.model, **BASELINE_SWITCHES[name]), kind=name)


def split_context(clips: torch.Tensor, gap: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(B, 63, 10 + P') clips -> before (first 5), the first `gap` frames after them, the 5 after those."""
    return clips[..., :CONTEXT], clips[..., CONTEXT : CONTEXT + gap], clips[..., CONTEXT + gap : 2 * CONTEXT + gap]


def transition_task(ds: MotionDataset, cfg: TrainConfig, arch: TransitionTrainConfig) -> tuple[Task, TransitionConfig]:
    """The global network's training (gaps of gap_min..gap frames between 5-frame contexts, plus the
    context autoencoding; validated on D_R gaps of `gap` against linear fills) and its architecture.
    ValueError when gap_min is outside [1, gap]."""
    mcfg = arch.model
    if not 1 <= arch.gap_min <= mcfg.gap:
        raise ValueError(f"gap_min must be in [1, gap={mcfg.gap}], got {arch.gap_min}")
    length = 2 * CONTEXT + mcfg.gap
    train_ds = with_split(ds, train_clip_mask(ds, cfg))
    local, _, _ = window_arrays(train_ds, "train", length, cfg.stride, with_mirror=cfg.mirror)
    x = local.reshape(len(local), length, 63)
    norm = Normalizer.fit(x)
    xt = torch.as_tensor(norm.encode(x), dtype=torch.float32).transpose(1, 2).contiguous()
    vl, _, _ = window_arrays(ds, "ref", 2 * CONTEXT + mcfg.gap, stride=20)
    vx = vl.reshape(len(vl), -1, 63)
    vxt = torch.as_tensor(norm.encode(vx), dtype=torch.float32).transpose(1, 2)
    model = TransitionModel(mcfg)

    def loss(idx: np.ndarray, rng: np.random.Generator) -> torch.Tensor:
        gap = int(rng.integers(arch.gap_min, mcfg.gap + 1))
        clips = xt[idx]
        # the gap's frames and the 5 after it, taken from the start of the window
        before, target, after = split_context(clips, gap)
        out = model(before, after, gap)
        context = torch.cat([before, after], dim=-1)
        return torch.mean((out["states"] - target) ** 2) + torch.mean((model.autoencode(context) - context) ** 2)

    @torch.no_grad()
    def validate() -> dict[str, float]:
        before, target, after = split_context(vxt, mcfg.gap)
        pred = norm.decode(model(before, after, mcfg.gap)["states"].transpose(1, 2).numpy())
        truth = vx[:, CONTEXT : CONTEXT + mcfg.gap]
        err = np.linalg.norm((pred - truth).reshape(*truth.shape[:2], 21, 3), axis=-1).mean()
        lin = linear_fill(vx[:, CONTEXT - 1], vx[:, CONTEXT + mcfg.gap], mcfg.gap).transpose(1, 0, 2)
        lin_err = np.linalg.norm((lin - truth).reshape(*truth.shape[:2], 21, 3), axis=-1).mean()
        return {"val_transition_mm": float(err * 1000), "val_linear_mm": float(lin_err * 1000)}

    def payload() -> dict:
        return {
            "config": mcfg.to_dict(),
            "normalizers": {"x": norm.state_dict()},
            "train_clips_of_10_plus_p": int(len(xt)),
            "gap_min": arch.gap_min,
        }

    return Task(arch.kind, model, len(xt), loss, validate, payload), mcfg
