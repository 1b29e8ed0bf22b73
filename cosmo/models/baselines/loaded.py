"""The trained parametric rivals loaded for generation."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosmo.models.baselines.gan import MotionGenerator
from cosmo.models.baselines.recurrent import RecurrentConfig, generate_recurrent
from cosmo.models.baselines.vae import MotionVAE
from cosmo.models.checkpoint import CheckpointError, load_checkpoint
from cosmo.models.features import Normalizer


@dataclass
class RecurrentModel:
    net: MotionVAE | MotionGenerator
    norm: Normalizer
    cfg: RecurrentConfig
    path: Path

    @classmethod
    def load(cls, path: str | Path, kind: str) -> RecurrentModel:
        data = load_checkpoint(path, (kind,))
        cfg = RecurrentConfig(**data["config"])
        if kind == "vae":
            net = MotionVAE(cfg)
            state = data["state_dict"]
        else:  # the GAN file holds generator and critic; generation needs the generator
            net = MotionGenerator(cfg)
            state = {k.removeprefix("generator."): v for k, v in data["state_dict"].items() if k.startswith("generator.")}
        try:
            net.load_state_dict(state)
        except RuntimeError as exc:
            raise CheckpointError(f"{path}: weights do not fit the {kind} architecture: {exc}") from exc
        return cls(net.eval(), Normalizer.from_state_dict(data["normalizers"]["x"]), cfg, Path(path))

    def generate(self, context_w: np.ndarray, frames: int, rng: np.random.Generator) -> np.ndarray:
        return generate_recurrent(self.net.sample, self.norm, self.cfg, context_w, frames, rng)
