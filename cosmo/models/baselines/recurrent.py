"""Shared pieces of the parametric rivals (VAE after MT-VAE, GAN after HP-GAN):
a GRU history encoder and an autoregressive GRU frame decoder, and the
recurrent long-range generation both use.

Chunks are H history frames + F future frames in the ground frame of the last
history frame, normalised (63 channels). H = 5, the same context COSMO's
transition predictors get, so every method starts from the same information
about s_0. Neither rival sees the goal s_L: they generate forward, as in the
paper's comparison, and the benchmark reports how far from s_L they end.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn

from cosmo.data.skeletons import CANONICAL_PARENTS
from cosmo.models.features import STATE_DIM, Normalizer, frame_at


@dataclass(frozen=True)
class RecurrentConfig:
    """Architecture shared by the VAE and GAN baselines."""

    history: int = 5
    """H: frames of history each chunk is conditioned on."""
    future: int = 30
    """F: frames generated per chunk."""
    hidden: int = 256
    """GRU hidden size."""
    latent: int = 32
    """Latent / noise dimension."""
    keep_bones: bool = False
    """Each generated frame put back on the history's skeleton inside the decoder: from the pelvis out, every
    joint placed along its predicted bone direction at the bone's length in the history's last frame (forward
    kinematics of the directions), so that the raw output keeps its bone lengths however far it rolls out.
    False: the frames as predicted (the models shipped before it)."""

    def to_dict(self) -> dict:
        return asdict(self)


class HistoryEncoder(nn.Module):
    def __init__(self, cfg: RecurrentConfig):
        super().__init__()
        self.gru = nn.GRU(STATE_DIM, cfg.hidden, batch_first=True)

    def forward(self, hist: torch.Tensor) -> torch.Tensor:
        """(B, H, 63) -> (B, hidden)."""
        return self.gru(hist)[1][0]


PARENTS = [int(p) for p in CANONICAL_PARENTS]


def on_skeleton(positions: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
    """(B, 21, 3) joint positions put on bones of `lengths` (B, 21; the pelvis' unused): from the pelvis
    out (parents precede children), each joint at its bone's length along its predicted direction from
    its parent."""
    joints = [positions[:, 0]]
    for j in range(1, len(PARENTS)):
        d = positions[:, j] - positions[:, PARENTS[j]]
        joints.append(joints[PARENTS[j]] + lengths[:, j : j + 1] * d / d.norm(dim=-1, keepdim=True).clamp_min(1e-6))
    return torch.stack(joints, dim=1)


def bone_lengths(positions: torch.Tensor) -> torch.Tensor:
    """(B, 21, 3) -> (B, 21): each joint's distance from its parent (the pelvis' 0)."""
    parents = positions[:, [max(p, 0) for p in PARENTS]]
    return (positions - parents).norm(dim=-1)


class FrameDecoder(nn.Module):
    """Autoregressive decoder: next frame = last frame + MLP(GRU state) (with keep_bones, put back on the
    history's skeleton: RecurrentConfig.keep_bones; the normalisation it works in is set_normalizer's)."""

    def __init__(self, cfg: RecurrentConfig):
        super().__init__()
        self.keep_bones = cfg.keep_bones
        self.init = nn.Linear(cfg.hidden + cfg.latent, cfg.hidden)
        self.cell = nn.GRUCell(STATE_DIM + cfg.latent, cfg.hidden)
        self.out = nn.Sequential(nn.Linear(cfg.hidden, cfg.hidden), nn.ReLU(), nn.Linear(cfg.hidden, STATE_DIM))
        if cfg.keep_bones:  # the features' normalisation, saved with the weights
            self.register_buffer("norm_mean", torch.zeros(STATE_DIM))
            self.register_buffer("norm_std", torch.ones(STATE_DIM))

    def set_normalizer(self, norm: Normalizer) -> None:
        """The normalisation of the features it decodes (keep_bones: to put frames on the skeleton in metres)."""
        if self.keep_bones:
            self.norm_mean.copy_(torch.as_tensor(norm.mean, dtype=torch.float32).reshape(-1))
            self.norm_std.copy_(torch.as_tensor(norm.std, dtype=torch.float32).reshape(-1))

    def _positions(self, x: torch.Tensor) -> torch.Tensor:
        return (x * self.norm_std + self.norm_mean).reshape(len(x), 21, 3)

    def forward(self, h_hist: torch.Tensor, z: torch.Tensor, last: torch.Tensor, steps: int) -> torch.Tensor:
        """(B, hidden), (B, latent), (B, 63) -> (B, steps, 63)."""
        h = torch.tanh(self.init(torch.cat([h_hist, z], dim=-1)))
        lengths = bone_lengths(self._positions(last)) if self.keep_bones else None
        x, out = last, []
        for _ in range(steps):
            h = self.cell(torch.cat([x, z], dim=-1), h)
            x = x + self.out(h)
            if lengths is not None:
                x = (on_skeleton(self._positions(x), lengths).reshape(len(x), STATE_DIM) - self.norm_mean) / self.norm_std
            out.append(x)
        return torch.stack(out, dim=1)


def chunk_frames(windows_w: np.ndarray, history: int) -> np.ndarray:
    """(N, H + F, 21, 3) world -> each in the ground frame of its last history frame."""
    out = np.empty(windows_w.shape, dtype=np.float64)
    for i, w in enumerate(windows_w.astype(np.float64)):
        out[i] = frame_at(w, history - 1).to_local(w)
    return out


def generate_recurrent(
    sample_future, norm: Normalizer, cfg: RecurrentConfig, context_w: np.ndarray, frames: int, rng: np.random.Generator
) -> np.ndarray:
    """Roll a chunk model forward from the start context until `frames` frames exist
    after s_0 (= context_w[-1]); returns (frames, 21, 3) world positions, s_0 first.
    sample_future(hist (1, H, 63) normalised, z (1, latent)) -> (1, F, 63) normalised."""
    seq = [f for f in context_w[-cfg.history :].astype(np.float64)]
    n_context = len(seq)
    while len(seq) - n_context + 1 < frames:
        hist = np.stack(seq[-cfg.history :])
        anchor = frame_at(hist, -1)
        x = torch.as_tensor(norm.encode(anchor.to_local(hist).reshape(cfg.history, 63)), dtype=torch.float32)[None]
        z = torch.as_tensor(rng.standard_normal((1, cfg.latent)), dtype=torch.float32)
        with torch.no_grad():
            fut = sample_future(x, z)[0].numpy().astype(np.float64)
        seq.extend(anchor.to_world(norm.decode(fut).reshape(-1, 21, 3)))
    return np.stack(seq[n_context - 1 : n_context - 1 + frames])
