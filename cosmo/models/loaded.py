"""Trained COSMO networks loaded for inference, with their normalisers."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from cosmo.models.batches import local_inputs
from cosmo.models.checkpoint import load_checkpoint, load_weights
from cosmo.models.features import Frame2D, Normalizer, frame_at
from cosmo.models.local import LocalComposer, LocalConfig
from cosmo.models.transition import CONTEXT, TransitionConfig, TransitionModel

MODEL_FILE = "model.pt"


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


@dataclass
class LocalModel:
    net: LocalComposer
    norm_x: Normalizer
    norm_aux: Normalizer
    path: Path

    @classmethod
    def load(cls, path: str | Path) -> LocalModel:
        data = load_checkpoint(path, ("local",))
        net = load_weights(LocalComposer(LocalConfig(**data["config"])), data, path)
        n = data["normalizers"]
        return cls(net, Normalizer.from_state_dict(n["x"]), Normalizer.from_state_dict(n["aux"]), Path(path))

    def _inputs(self, local: np.ndarray, contacts: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        x, aux = local_inputs(local, contacts)
        xt = torch.as_tensor(self.norm_x.encode(x), dtype=torch.float32).transpose(-1, -2)
        at = torch.as_tensor(self.norm_aux.encode(aux), dtype=torch.float32).transpose(-1, -2)
        return xt, at

    def _positions(self, out: torch.Tensor) -> np.ndarray:
        y = self.norm_x.decode(out.transpose(-1, -2).numpy().astype(np.float64))
        return y.reshape(*y.shape[:-1], 21, 3)

    @torch.no_grad()
    def style_coefficients(self, local: np.ndarray, contacts: np.ndarray) -> torch.Tensor:
        """(N, T, 21, 3) windows in their own frames -> (N, M) style coefficients."""
        x, _ = self._inputs(local, contacts)
        return self.net.style_coefficients(x)

    @torch.no_grad()
    def restyle(self, local: np.ndarray, contacts: np.ndarray, coeffs: torch.Tensor) -> np.ndarray:
        """Content of each window under the given styles -> (N, T, 21, 3) in the window frames."""
        x, aux = self._inputs(local, contacts)
        return self._positions(self.net.with_coefficients(x, aux, coeffs))

    @torch.no_grad()
    def reconstruct(self, local: np.ndarray, contacts: np.ndarray) -> np.ndarray:
        x, aux = self._inputs(local, contacts)
        return self._positions(self.net(x, aux))


@dataclass
class TransitionNet:
    net: TransitionModel
    norm: Normalizer
    path: Path
    kind: str

    @classmethod
    def load(cls, path: str | Path, kinds: tuple[str, ...] = ("global",)) -> TransitionNet:
        data = load_checkpoint(path, kinds)
        net = load_weights(TransitionModel(TransitionConfig(**data["config"])), data, path)
        return cls(net, Normalizer.from_state_dict(data["normalizers"]["x"]), Path(path), str(data["kind"]))

    @property
    def max_gap(self) -> int:
        """The longest gap (frames) the network was trained to fill (TransitionConfig.gap)."""
        return int(self.net.cfg.gap)

    def fill(self, before_w: np.ndarray, after_w: np.ndarray, steps: int) -> np.ndarray:
        """World context frames (5, 21, 3) each side -> (steps, 21, 3) world frames between."""
        return self.fill_many(before_w[None], after_w[None], steps)[0]

    @torch.no_grad()
    def fill_many(self, before_w: np.ndarray, after_w: np.ndarray, steps: int) -> np.ndarray:
        """Batched: (N, 5, 21, 3) each side -> (N, steps, 21, 3), one network call."""
        if before_w.shape[1] != CONTEXT or after_w.shape[1] != CONTEXT:
            raise ValueError(f"transition contexts must have {CONTEXT} frames")
        anchors: list[Frame2D] = [frame_at(b) for b in before_w]
        ctx = np.stack([a.to_local(np.concatenate([b, f])) for a, b, f in zip(anchors, before_w, after_w)])
        x = torch.as_tensor(self.norm.encode(ctx.reshape(len(ctx), 2 * CONTEXT, 63)), dtype=torch.float32).transpose(1, 2)
        out = self.net(x[..., :CONTEXT], x[..., CONTEXT:], steps)["states"].transpose(1, 2).numpy().astype(np.float64)
        local = self.norm.decode(out).reshape(len(ctx), steps, 21, 3)
        return np.stack([a.to_world(p) for a, p in zip(anchors, local)])
