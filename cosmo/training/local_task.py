"""Training the local composition network on D_T windows (eq. 2.3)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import torch

from cosmo.data.dataset import MotionDataset
from cosmo.data.skeletons import FOOT_JOINTS
from cosmo.dataclass_cli import inline
from cosmo.errors import ConfigError
from cosmo.models.batches import local_inputs, window_arrays
from cosmo.models.features import Normalizer
from cosmo.models.local import LocalComposer, LocalConfig
from cosmo.training.config import TrainConfig, doc
from cosmo.training.loop import Task


@dataclass(frozen=True)
class LocalTrainConfig:
    """Options of `cosmo.train local`: the network's architecture and the loss."""

    model: LocalConfig = inline(LocalConfig(), "the network's architecture (what its model file records)")
    contact_weight: float = doc(
        "weight of the contact-consistency term: the squared slide (per 1 cm/frame) of each foot's slower joint "
        "(ankle or toe) in the reconstruction, over the frames the content labels that foot planted (0: the paper's loss)",
        default=0.0,
    )


def train_clip_mask(ds: MotionDataset, cfg: TrainConfig) -> np.ndarray:
    """Which clips train the model (bool per clip): D_T or every clip (cfg.train_split), then a
    seeded cfg.data_fraction of those. ValueError for a split or fraction out of range."""
    if cfg.train_split not in ("train", "all"):
        raise ConfigError(f"train_split must be 'train' or 'all', got {cfg.train_split!r}")
    if not 0.0 < cfg.data_fraction <= 1.0:
        raise ConfigError(f"data_fraction must be in (0, 1], got {cfg.data_fraction}")
    mask = np.ones(ds.n_clips, bool) if cfg.train_split == "all" else ds.split == "train"
    if cfg.data_fraction < 1.0:
        idx = np.flatnonzero(mask)
        keep = np.random.default_rng(cfg.seed).choice(idx, size=max(1, int(round(cfg.data_fraction * idx.size))), replace=False)
        mask = np.zeros(ds.n_clips, bool)
        mask[keep] = True
    return mask


def with_split(ds: MotionDataset, mask: np.ndarray) -> MotionDataset:
    """A view of the dataset whose 'train' split is exactly `mask` (others 'ref')."""
    return dataclasses.replace(ds, split=np.where(mask, "train", "ref"))


def contact_slide_loss(positions: torch.Tensor, contacts: torch.Tensor) -> torch.Tensor:
    """Mean over planted frame pairs of the squared horizontal displacement, in (cm/frame)^2, of
    each foot's slower joint. positions: (B, T, 21, 3) metres; contacts: (B, T, 2) bool left/right
    (the content's labels). 0 when no foot is planted."""
    losses = []
    for side, joints in enumerate(FOOT_JOINTS.values()):
        step = positions[:, 1:, list(joints), :2] - positions[:, :-1, list(joints), :2]  # (B, T-1, 2, 2)
        slide = (step**2).sum(dim=-1).min(dim=-1).values * 1e4  # the slower joint, (cm/frame)^2
        on = contacts[:, 1:, side] & contacts[:, :-1, side]
        losses.append((slide * on).sum() / on.sum().clamp(min=1))
    return sum(losses) / len(losses)


def local_task(ds: MotionDataset, cfg: TrainConfig, arch: LocalTrainConfig) -> tuple[Task, LocalConfig]:
    """The local network's training (reconstruction of T-frame windows of the training clips, plus
    the contact term when arch.contact_weight > 0; validated on D_R) and its architecture."""
    mcfg = arch.model
    train_ds = with_split(ds, train_clip_mask(ds, cfg))
    local, contacts, _ = window_arrays(train_ds, "train", mcfg.window, cfg.stride, with_mirror=cfg.mirror)
    x, aux = local_inputs(local, contacts)
    norm_x, norm_aux = Normalizer.fit(x), Normalizer.fit(aux)
    xt = torch.as_tensor(norm_x.encode(x), dtype=torch.float32).transpose(1, 2).contiguous()
    at = torch.as_tensor(norm_aux.encode(aux), dtype=torch.float32).transpose(1, 2).contiguous()
    vl, vc, _ = window_arrays(ds, "ref", mcfg.window, stride=30)
    vx, va = local_inputs(vl, vc)
    vxt = torch.as_tensor(norm_x.encode(vx), dtype=torch.float32).transpose(1, 2)
    vat = torch.as_tensor(norm_aux.encode(va), dtype=torch.float32).transpose(1, 2)
    model = LocalComposer(mcfg)
    planted = torch.as_tensor(contacts.astype(bool))
    x_mean = torch.as_tensor(norm_x.mean, dtype=torch.float32)[:, None]
    x_std = torch.as_tensor(norm_x.std, dtype=torch.float32)[:, None]

    def loss(idx: np.ndarray, rng: np.random.Generator) -> torch.Tensor:
        xb, ab = xt[idx], at[idx]
        out = model(xb, ab)
        total = torch.mean((out - xb) ** 2)
        if arch.contact_weight > 0:
            positions = (out * x_std + x_mean).transpose(1, 2).reshape(len(idx), -1, 21, 3)
            total = total + arch.contact_weight * contact_slide_loss(positions, planted[idx])
        return total

    v_planted = torch.as_tensor(vc.astype(bool))

    @torch.no_grad()
    def validate() -> dict[str, float]:
        rec = model(vxt, vat).transpose(1, 2).numpy()
        positions = norm_x.decode(rec).reshape(*vx.shape[:2], 21, 3)
        err = np.linalg.norm(positions - vx.reshape(*vx.shape[:2], 21, 3), axis=-1)
        slide = contact_slide_loss(torch.as_tensor(positions), v_planted)
        return {"val_recon_mm": float(err.mean() * 1000), "val_planted_slide_cm2": float(slide)}

    def payload() -> dict:
        return {
            "config": mcfg.to_dict(),
            "normalizers": {"x": norm_x.state_dict(), "aux": norm_aux.state_dict()},
            "train_windows": int(len(xt)),
            "train_clips": int((train_ds.split == "train").sum()),
        }

    return Task("local", model, len(xt), loss, validate, payload, monitor="val_recon_mm"), mcfg
