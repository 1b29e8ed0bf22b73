"""How much a generation-quality run trains and samples."""

from __future__ import annotations

import dataclasses

from cosmo.training.rivals import SHIP

FRACTIONS = (0.1, 0.3, 0.5, 1.0)


@dataclasses.dataclass(frozen=True)
class Budget:
    """How much training and sampling a run does."""

    recurrent_epochs: int
    """Most epochs of the VAE and GAN, where the study trains them (a --models folder without them)."""
    recurrent_patience: int
    """Early stopping of the VAE and GAN: epochs without a better held-out measure before they stop,
    counted after recurrent_patience_after (both scaled by 1 / fraction; 0 = off)."""
    recurrent_patience_after: int
    """Epochs the VAE and GAN train before their patience counts."""
    transition_epochs: int
    """Epochs of Baseline1-3; 0 = the shipped COSMO global model's own (its config.json)."""
    max_steps: int
    """Cap on optimisation steps per training (0 = none; the quick run's smoke budget)."""
    samples: int
    """Generated sequences per method and (s_0, s_L) pair of the diversity and unseen-style studies (seeds 0..samples-1)."""
    kinematic_pairs: int
    """Committed evaluation pairs (benchmarks/pairs.json, the first N) of the kinematic study."""
    kinematic_seeds: int
    """Seeds per method and pair of the kinematic study."""
    pairs: int
    """(s_0, s_L) pairs of the diversity study (generation_quality's and pairs from held-out walking takes)."""
    fractions: tuple[float, ...]
    """Fractions of the bank D_R in the diversity study."""
    unseen_styles: tuple[str, ...]
    """Styles left out of D_T one at a time in the unseen-style study (none: every style of the held-out walks)."""
    tsne_points: int
    """Style windows per split in the t-SNE."""
    gap_stride: int
    """Frames between the held-out transition gaps."""


FULL = Budget(recurrent_epochs=SHIP.recurrent_epochs, recurrent_patience=SHIP.recurrent_patience,
              recurrent_patience_after=SHIP.recurrent_patience_after, transition_epochs=0, max_steps=0, samples=10, kinematic_pairs=10, kinematic_seeds=3, pairs=4, fractions=FRACTIONS, unseen_styles=(), tsne_points=1500, gap_stride=20)
QUICK = Budget(recurrent_epochs=1, recurrent_patience=0, recurrent_patience_after=0, transition_epochs=1, max_steps=15, samples=3, kinematic_pairs=1, kinematic_seeds=1, pairs=2, fractions=(0.3, 1.0), unseen_styles=("elderly",), tsne_points=200, gap_stride=60)
