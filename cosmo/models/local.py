"""Local motion composition: content/style disentanglement (COSMO paper, section 2.2).

A window R of T frames (positions in the window's own ground frame,
normalised, 63 channels) is split into
  - style   f_s = A_s H_s (eq. 2.1): psi_sty, three stacked temporal convolutions
    with kernels T/2, T/4, T/8 fused over time into coefficients A_s over M
    learned style bases H_s (softmax coefficients: a convex combination, so
    new styles are sampled as Dirichlet weights over the bases);
  - content f_c: psi_cnt, a kernel-3 convolution to 5 channels, concatenated with
    the root velocity, root position and foot-contact pattern (8 side channels);
and reconstructed by psi_rec, three kernel-3 convolutions over [f_c, tiled f_s]
(eq. 2.2), trained with the reconstruction loss of eq. 2.3. ReLU everywhere.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn

from cosmo.models.features import AUX_DIM, STATE_DIM


@dataclass(frozen=True)
class LocalConfig:
    """Architecture of the local composition network."""

    window: int = 120
    """T: frames per window (style kernels are T/2, T/4, T/8)."""
    style_channels: int = 64
    """C_s: channels of the style feature f_s and of the style convolutions."""
    style_bases: int = 16
    """M: number of learned style bases H_s."""
    content_channels: int = 5
    """Output channels of the content convolution (the paper's 5)."""
    decoder_channels: int = 256
    """Hidden channels of the decoder psi_rec."""

    def to_dict(self) -> dict:
        return asdict(self)


class StyleEncoder(nn.Module):
    """psi_sty: window -> style coefficients A_s (softmax over M bases)."""

    def __init__(self, cfg: LocalConfig):
        super().__init__()
        c, t = cfg.style_channels, cfg.window
        self.convs = nn.Sequential(
            nn.Conv1d(STATE_DIM, c, t // 2), nn.ReLU(),
            nn.Conv1d(c, c, t // 4), nn.ReLU(),
            nn.Conv1d(c, c, t // 8), nn.ReLU(),
        )
        self.to_coeffs = nn.Linear(c, cfg.style_bases)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x: (B, 63, T) -> (B, M) coefficients summing to 1."""
        h = self.convs(x).mean(dim=-1)  # fuse the remaining frames into one vector
        return torch.softmax(self.to_coeffs(h), dim=-1)


class ContentEncoder(nn.Module):
    """psi_cnt: per-frame content (kernel 3, 5 channels) + root and foot-step side inputs."""

    def __init__(self, cfg: LocalConfig):
        super().__init__()
        self.conv = nn.Sequential(nn.Conv1d(STATE_DIM, cfg.content_channels, 3, padding=1), nn.ReLU())

    def forward(self, x: torch.Tensor, aux: torch.Tensor) -> torch.Tensor:
        """x: (B, 63, T), aux: (B, 8, T) -> f_c (B, 5 + 8, T)."""
        return torch.cat([self.conv(x), aux], dim=1)


class Decoder(nn.Module):
    """psi_rec: three kernel-3 convolutions on [f_c, tiled f_s]."""

    def __init__(self, cfg: LocalConfig):
        super().__init__()
        cin = cfg.content_channels + AUX_DIM + cfg.style_channels
        h = cfg.decoder_channels
        self.net = nn.Sequential(
            nn.Conv1d(cin, h, 3, padding=1), nn.ReLU(),
            nn.Conv1d(h, h, 3, padding=1), nn.ReLU(),
            nn.Conv1d(h, STATE_DIM, 3, padding=1),
        )

    def forward(self, f_c: torch.Tensor, f_s: torch.Tensor) -> torch.Tensor:
        tiled = f_s[:, :, None].expand(-1, -1, f_c.shape[-1])
        return self.net(torch.cat([f_c, tiled], dim=1))


class LocalComposer(nn.Module):
    """The local composition network phi_loc with the operations COSMO needs."""

    def __init__(self, cfg: LocalConfig = LocalConfig()):
        super().__init__()
        self.cfg = cfg
        self.style_encoder = StyleEncoder(cfg)
        self.style_bases = nn.Parameter(torch.randn(cfg.style_bases, cfg.style_channels) * 0.1)
        self.content_encoder = ContentEncoder(cfg)
        self.decoder = Decoder(cfg)

    # -- building blocks -------------------------------------------------------
    def style_coefficients(self, x: torch.Tensor) -> torch.Tensor:
        """A_s (B, M) of windows x (B, 63, T)."""
        return self.style_encoder(x)

    def style_feature(self, coeffs: torch.Tensor) -> torch.Tensor:
        """f_s = A_s H_s (eq. 2.1): (B, M) -> (B, C_s)."""
        return coeffs @ self.style_bases

    def content(self, x: torch.Tensor, aux: torch.Tensor) -> torch.Tensor:
        return self.content_encoder(x, aux)

    def decode(self, f_c: torch.Tensor, f_s: torch.Tensor) -> torch.Tensor:
        return self.decoder(f_c, f_s)

    # -- operations ------------------------------------------------------------
    def forward(self, x: torch.Tensor, aux: torch.Tensor) -> torch.Tensor:
        """Reconstruct windows: (B, 63, T), (B, 8, T) -> (B, 63, T)."""
        return self.decode(self.content(x, aux), self.style_feature(self.style_coefficients(x)))

    def transfer(self, x_content: torch.Tensor, aux_content: torch.Tensor, x_style: torch.Tensor) -> torch.Tensor:
        """Content (and root path, foot steps) of x_content, style of x_style."""
        return self.decode(self.content(x_content, aux_content), self.style_feature(self.style_coefficients(x_style)))

    def with_coefficients(self, x: torch.Tensor, aux: torch.Tensor, coeffs: torch.Tensor) -> torch.Tensor:
        """Content of x under a given style (coefficients over the bases)."""
        return self.decode(self.content(x, aux), self.style_feature(coeffs))

    def sample_coefficients(self, n: int, rng: np.random.Generator, concentration: float = 0.3) -> torch.Tensor:
        """New styles: Dirichlet(concentration) weights over the M bases."""
        w = rng.dirichlet(np.full(self.cfg.style_bases, float(concentration)), size=n)
        return torch.as_tensor(w, dtype=self.style_bases.dtype)

    @staticmethod
    def interpolate_coefficients(a: torch.Tensor, b: torch.Tensor, alpha: float | torch.Tensor) -> torch.Tensor:
        """Styles between two (stays on the simplex of coefficients)."""
        return (1 - alpha) * a + alpha * b
