"""The VAE rival (after MT-VAE, Yan et al. 2018): a conditional sequence VAE.

The posterior q(z | history, future) encodes a chunk's motion (its
"transformation" from the history); the decoder rolls the future out from the
history's encoding and z. Loss: reconstruction + kl_weight * KL(q || N(0, I)).
At generation z ~ N(0, I) per chunk.
"""

from __future__ import annotations

import torch
from torch import nn

from cosmo.models.baselines.recurrent import FrameDecoder, HistoryEncoder, RecurrentConfig
from cosmo.models.features import STATE_DIM


class MotionVAE(nn.Module):
    def __init__(self, cfg: RecurrentConfig = RecurrentConfig()):
        super().__init__()
        self.cfg = cfg
        self.history_encoder = HistoryEncoder(cfg)
        self.posterior = nn.GRU(STATE_DIM, cfg.hidden, batch_first=True)
        self.to_stats = nn.Linear(2 * cfg.hidden, 2 * cfg.latent)
        self.decoder = FrameDecoder(cfg)

    def forward(self, hist: torch.Tensor, fut: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(B, H, 63), (B, F, 63) -> reconstruction (B, F, 63), mu, logvar."""
        h = self.history_encoder(hist)
        q = self.posterior(torch.cat([hist, fut], dim=1))[1][0]
        mu, logvar = self.to_stats(torch.cat([h, q], dim=-1)).chunk(2, dim=-1)
        z = mu + torch.randn_like(mu) * torch.exp(0.5 * logvar)
        return self.decoder(h, z, hist[:, -1], fut.shape[1]), mu, logvar

    def sample(self, hist: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        return self.decoder(self.history_encoder(hist), z, hist[:, -1], self.cfg.future)


def kl_divergence(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    return -0.5 * torch.mean(torch.sum(1 + logvar - mu**2 - logvar.exp(), dim=-1))
