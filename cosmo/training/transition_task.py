"""Training the global composition network on random clips of 10 + P frames (eq. 2.7)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import torch

from cosmo.data.dataset import MotionDataset
from cosmo.dataclass_cli import inline
from cosmo.errors import ConfigError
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
    goal_jitter_deg: float = doc("goal placement jitter: the 5 goal frames turned about their pelvis by up to this many degrees "
                                 "(uniform), the gap's ground truth warped onto them (0: the paper's training)", default=0.0)
    goal_jitter_m: float = doc("goal placement jitter: the goal frames shifted on the ground by this std in metres "
                               "(0: the paper's training)", default=0.0)
    kind: str = doc("name stored in the model file ('global' for COSMO; baseline names otherwise)", default="global")


def baseline_options(name: str, arch: TransitionTrainConfig | None = None) -> TransitionTrainConfig:
    """`arch` (default: COSMO's options) with Baseline `name`'s switches off (BASELINE_SWITCHES),
    stored in its model file as kind `name`."""
    arch = arch or TransitionTrainConfig()
    return dataclasses.replace(arch, model=dataclasses.replace(arch.model, **BASELINE_SWITCHES[name]), kind=name)


def smootherstep_t(u: torch.Tensor) -> torch.Tensor:
    """6u^5 - 15u^4 + 10u^3 on [0, 1] (cosmo.cleanup.warp.smootherstep for tensors)."""
    u = u.clamp(0.0, 1.0)
    return u**3 * (u * (u * 6.0 - 15.0) + 10.0)


def jitter_goal(raw: torch.Tensor, gap: int, yaw: torch.Tensor, shift_xy: torch.Tensor) -> torch.Tensor:
    """Training windows (B, 10 + P', 21, 3), in the past context's ground frame, with their goal
    placed elsewhere: the 5 frames after the first `gap` of the gap turned by `yaw` (B,) about the
    vertical through each frame's pelvis and moved by `shift_xy` (B, 2); the gap's frames by the
    same, blended in with a quintic smoothstep from nothing after the past context to all of it at
    the goal (the transition warp of cosmo.cleanup.warp, applied to the ground truth), so that the
    target is a motion that starts from the past and ends at the moved goal. The past context is
    untouched and every frame is only turned and shifted, so bone lengths are kept."""
    n = raw.shape[1]
    t = torch.arange(n, dtype=raw.dtype)
    w = smootherstep_t((t - (CONTEXT - 1)) / (gap + 1))  # 0 over the past context, 1 from the goal on
    w = torch.where(t >= CONTEXT + gap, torch.ones_like(w), w)
    a = yaw[:, None] * w[None, :]  # (B, n)
    c, s = torch.cos(a), torch.sin(a)
    pivot = raw[:, :, :1, :2]  # (B, n, 1, 2) pelvis ground projection
    xy = raw[..., :2] - pivot
    turned = torch.stack([c[..., None] * xy[..., 0] - s[..., None] * xy[..., 1], s[..., None] * xy[..., 0] + c[..., None] * xy[..., 1]], -1)
    moved_xy = turned + pivot + (shift_xy[:, None, None, :] * w[None, :, None, None])
    return torch.cat([moved_xy, raw[..., 2:]], dim=-1)


def split_context(clips: torch.Tensor, gap: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(B, 63, 10 + P') clips -> before (first 5), the first `gap` frames after them, the 5 after those."""
    return clips[..., :CONTEXT], clips[..., CONTEXT : CONTEXT + gap], clips[..., CONTEXT + gap : 2 * CONTEXT + gap]


def transition_task(ds: MotionDataset, cfg: TrainConfig, arch: TransitionTrainConfig) -> tuple[Task, TransitionConfig]:
    """The global network's training (gaps of gap_min..gap frames between 5-frame contexts, plus the
    context autoencoding; validated on D_R gaps of `gap` against linear fills) and its architecture.
    ValueError when gap_min is outside [1, gap]."""
    mcfg = arch.model
    if not 1 <= arch.gap_min <= mcfg.gap:
        raise ConfigError(f"gap_min must be in [1, gap={mcfg.gap}], got {arch.gap_min}")
    if not (0.0 <= arch.goal_jitter_deg <= 180.0 and arch.goal_jitter_m >= 0.0):
        raise ConfigError(f"goal_jitter_deg must be in [0, 180] and goal_jitter_m >= 0, got {arch.goal_jitter_deg}, {arch.goal_jitter_m}")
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
        if arch.goal_jitter_deg > 0 or arch.goal_jitter_m > 0:  # the goal placed off its natural continuation
            b = len(idx)
            yaw = torch.as_tensor(rng.uniform(-1.0, 1.0, b) * np.deg2rad(arch.goal_jitter_deg), dtype=torch.float32)
            shift = torch.as_tensor(rng.normal(0.0, 1.0, (b, 2)) * arch.goal_jitter_m, dtype=torch.float32)
            raw = norm.decode(clips.transpose(1, 2)).reshape(b, length, 21, 3)
            clips = norm.encode(jitter_goal(raw, gap, yaw, shift).reshape(b, length, 63)).transpose(1, 2)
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
            "goal_jitter": {"deg": arch.goal_jitter_deg, "m": arch.goal_jitter_m},
        }

    return Task(arch.kind, model, len(xt), loss, validate, payload, monitor="val_transition_mm"), mcfg
