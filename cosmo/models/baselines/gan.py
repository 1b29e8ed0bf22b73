"""The GAN rival (after HP-GAN, Barsoum et al. 2018): a sequence-to-sequence
generator from history + noise, trained against a critic with WGAN-GP, plus
HP-GAN's bone-length consistency loss.

The critic scores whole chunks (history + future) with temporal convolutions.
"""

from __future__ import annotations

import torch
from torch import nn

from cosmo.data.skeletons import CANONICAL_PARENTS
from cosmo.models.baselines.recurrent import FrameDecoder, HistoryEncoder, RecurrentConfig
from cosmo.models.features import STATE_DIM


class MotionGenerator(nn.Module):
    def __init__(self, cfg: RecurrentConfig = RecurrentConfig()):
        super().__init__()
        self.cfg = cfg
        self.history_encoder = HistoryEncoder(cfg)
        self.decoder = FrameDecoder(cfg)

    def forward(self, hist: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        return self.decoder(self.history_encoder(hist), z, hist[:, -1], self.cfg.future)

    sample = forward


class Critic(nn.Module):
    def __init__(self, cfg: RecurrentConfig = RecurrentConfig()):
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv1d(STATE_DIM, 128, 5, padding=2), nn.LeakyReLU(0.2),
            nn.Conv1d(128, 128, 5, padding=2, stride=2), nn.LeakyReLU(0.2),
            nn.Conv1d(128, 128, 5, padding=2, stride=2), nn.LeakyReLU(0.2),
        )
        self.head = nn.Linear(128, 1)

    def forward(self, chunk: torch.Tensor) -> torch.Tensor:
        """(B, H + F, 63) -> (B,) scores."""
        return self.head(self.net(chunk.transpose(1, 2)).mean(-1))[:, 0]


def gradient_penalty(critic: Critic, real: torch.Tensor, fake: torch.Tensor) -> torch.Tensor:
    eps = torch.rand(real.shape[0], 1, 1)
    mix = (eps * real + (1 - eps) * fake).requires_grad_(True)
    grad = torch.autograd.grad(critic(mix).sum(), mix, create_graph=True)[0]
    return ((grad.flatten(1).norm(dim=1) - 1.0) ** 2).mean()


def bone_lengths_t(x: torch.Tensor, positions_from_normalised) -> torch.Tensor:
    p = positions_from_normalised(x).reshape(*x.shape[:-1], 21, 3)
    child = [j for j, q in enumerate(CANONICAL_PARENTS) if q >= 0]
    parent = [int(CANONICAL_PARENTS[j]) for j in child]
    return (p[..., child, :] - p[..., parent, :]).norm(dim=-1)
