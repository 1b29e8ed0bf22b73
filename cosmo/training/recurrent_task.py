"""Training the parametric rivals (VAE, GAN) on chunks of H + F frames.

As in the paper's comparison they train on D_T and D_R (`--train-split all`
is their default) so that their diversity is not handicapped by data. Their held-out measure (the
validation that early stopping watches) is then on D_T's validation takes
(cosmo.data.split.validation_takes), which that training leaves out; with `--train-split train` it is
on D_R, as for COSMO's networks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from cosmo.data.dataset import MotionDataset
from cosmo.data.split import REF, validation_takes
from cosmo.dataclass_cli import inline
from cosmo.errors import ConfigError
from cosmo.models.baselines.gan import Critic, MotionGenerator, bone_lengths_t, gradient_penalty
from cosmo.models.baselines.recurrent import RecurrentConfig, chunk_frames
from cosmo.models.baselines.vae import MotionVAE, kl_divergence
from cosmo.models.batches import mirror
from cosmo.models.features import Normalizer
from cosmo.training.config import TrainConfig, doc
from cosmo.training.local_task import train_clip_mask, with_split
from cosmo.training.loop import Task


@dataclass(frozen=True)
class RecurrentTrainConfig:
    """Options of `cosmo.train vae` and `cosmo.train gan`: the rival's architecture and its losses."""

    model: RecurrentConfig = inline(RecurrentConfig(keep_bones=True), "the rival's architecture (what its model file records)")
    kl_weight: float = doc("VAE: weight of the KL term", default=0.01)
    gp_weight: float = doc("GAN: WGAN-GP gradient-penalty weight", default=10.0)
    bone_weight: float = doc("GAN: weight of the bone-length consistency loss (HP-GAN)", default=1.0)
    critic_steps: int = doc("GAN: critic updates per generator update", default=2)


def _chunks(ds: MotionDataset, cfg: TrainConfig, rc: RecurrentConfig, split: str, stride: int, with_mirror: bool) -> np.ndarray:
    length = rc.history + rc.future
    index = ds.window_index(split, length=length, stride=stride)
    local = chunk_frames(ds.windows(index, length), rc.history)
    if with_mirror:
        local = np.concatenate([local, mirror(local)])
    return local.reshape(len(local), length, 63)


def held_out_mask(ds: MotionDataset, cfg: TrainConfig) -> np.ndarray:
    """Which clips validate a rival (bool per clip), none of which trains it: D_T's validation takes
    when it trains on every clip (cfg.train_split 'all'), else D_R."""
    if cfg.train_split == "all":
        return validation_takes(ds.names, ds.content, ds.style, ds.split)
    return ds.split == REF


def _data(ds: MotionDataset, cfg: TrainConfig, rc: RecurrentConfig):
    held_out = held_out_mask(ds, cfg)
    if not held_out.any():
        raise ConfigError(f"{cfg.data}: no clip to validate the rival on (train_split {cfg.train_split!r}: "
                           + ("no D_T group has a validation take)" if cfg.train_split == "all" else "D_R is empty)"))
    train_ds = with_split(ds, train_clip_mask(ds, cfg) & ~held_out)
    x = _chunks(train_ds, cfg, rc, "train", cfg.stride, cfg.mirror)
    norm = Normalizer.fit(x)
    xt = torch.as_tensor(norm.encode(x), dtype=torch.float32)
    val = _chunks(with_split(ds, held_out), cfg, rc, "train", 30, False)
    vt = torch.as_tensor(norm.encode(val), dtype=torch.float32)
    return xt, vt, norm, val


def vae_task(ds: MotionDataset, cfg: TrainConfig, arch: RecurrentTrainConfig) -> tuple[Task, RecurrentConfig]:
    """The VAE's training (future reconstruction + arch.kl_weight x KL on H + F chunks; validated on
    the held-out clips, held_out_mask) and its architecture."""
    rc = arch.model
    xt, vt, norm, val = _data(ds, cfg, rc)
    model = MotionVAE(rc)
    model.decoder.set_normalizer(norm)
    H = rc.history

    def loss(idx: np.ndarray, rng: np.random.Generator) -> torch.Tensor:
        chunk = xt[idx]
        rec, mu, logvar = model(chunk[:, :H], chunk[:, H:])
        return torch.mean((rec - chunk[:, H:]) ** 2) + arch.kl_weight * kl_divergence(mu, logvar)

    @torch.no_grad()
    def validate() -> dict[str, float]:
        rec, _, _ = model(vt[:, :H], vt[:, H:])
        err = np.linalg.norm((norm.decode(rec.numpy()) - val[:, H:]).reshape(*rec.shape[:2], 21, 3), axis=-1)
        return {"val_recon_mm": float(err.mean() * 1000)}

    def payload() -> dict:
        return {"config": rc.to_dict(), "normalizers": {"x": norm.state_dict()}, "train_chunks": int(len(xt))}

    return Task("vae", model, len(xt), loss, validate, payload, monitor="val_recon_mm"), rc


class _GAN(torch.nn.Module):
    def __init__(self, rc: RecurrentConfig):
        super().__init__()
        self.generator = MotionGenerator(rc)
        self.critic = Critic(rc)


def gan_task(ds: MotionDataset, cfg: TrainConfig, arch: RecurrentTrainConfig) -> tuple[Task, RecurrentConfig]:
    """The GAN's training (WGAN-GP: arch.critic_steps critic updates, then a generator update with the
    bone-length loss; the loop's Adam moves the generator only) and its architecture."""
    rc = arch.model
    xt, vt, norm, val = _data(ds, cfg, rc)
    model = _GAN(rc)
    model.generator.decoder.set_normalizer(norm)
    H = rc.history
    critic_opt = torch.optim.Adam(model.critic.parameters(), lr=cfg.lr, betas=(0.5, 0.9))
    mean = torch.as_tensor(norm.mean, dtype=torch.float32)
    std = torch.as_tensor(norm.std, dtype=torch.float32)

    def positions(x):
        return x * std + mean

    def step(idx: np.ndarray, rng: np.random.Generator, gen_opt: torch.optim.Optimizer) -> float:
        real = xt[idx]
        for _ in range(arch.critic_steps):
            z = torch.randn(len(idx), rc.latent)
            with torch.no_grad():
                fake = torch.cat([real[:, :H], model.generator(real[:, :H], z)], dim=1)
            c_loss = model.critic(fake).mean() - model.critic(real).mean() + arch.gp_weight * gradient_penalty(model.critic, real, fake)
            critic_opt.zero_grad()
            c_loss.backward()
            critic_opt.step()
        z = torch.randn(len(idx), rc.latent)
        fut = model.generator(real[:, :H], z)
        fake = torch.cat([real[:, :H], fut], dim=1)
        bones = bone_lengths_t(fut, positions)
        ref_bones = bone_lengths_t(real[:, H - 1 : H], positions)
        g_loss = -model.critic(fake).mean() + arch.bone_weight * torch.mean((bones - ref_bones) ** 2) * 100.0
        gen_opt.zero_grad()
        g_loss.backward()
        gen_opt.step()
        return float(g_loss.item())

    @torch.no_grad()
    def validate() -> dict[str, float]:
        z = torch.zeros(len(vt), rc.latent)
        fut = model.generator(vt[:, :H], z).numpy()
        err = np.linalg.norm((norm.decode(fut) - val[:, H:]).reshape(*fut.shape[:2], 21, 3), axis=-1)
        bones = bone_lengths_t(torch.as_tensor(fut), positions).std(dim=1).mean().item()
        return {"val_mean_future_mm": float(err.mean() * 1000), "val_bone_std_mm": bones * 1000}

    def payload() -> dict:
        return {"config": rc.to_dict(), "normalizers": {"x": norm.state_dict()}, "train_chunks": int(len(xt))}

    task = Task("gan", model, len(xt), lambda i, r: torch.zeros(()), validate, payload, step=step,
                parameters=lambda: list(model.generator.parameters()), monitor="val_mean_future_mm")
    return task, rc
