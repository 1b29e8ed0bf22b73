"""How the rivals COSMO is compared with are trained: Baseline1-3 (the transition network with parts
switched off) with the shipped COSMO global model's own settings, the VAE and GAN on both splits.
The benchmarks (benchmarks.generation.rivals) train them so for their studies, and
`python -m cosmo.train_rivals` trains them the same way into models/."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Protocol

import numpy as np

from cosmo.dataclass_cli import from_dict
from cosmo.models.transition import BASELINE_SWITCHES
from cosmo.train import TrainRun
from cosmo.training.config import TrainConfig
from cosmo.training.recurrent_task import RecurrentTrainConfig
from cosmo.training.transition_task import TransitionTrainConfig, baseline_options


class RivalBudget(Protocol):
    """How long the rivals train (benchmarks.generation.budget.Budget is one; SHIP the full one)."""

    recurrent_epochs: int
    """Most epochs of the VAE and GAN at 100 % of the data (scaled by 1 / fraction)."""
    recurrent_patience: int
    """Early stopping of the VAE and GAN: epochs without a better held-out measure before they stop,
    counted after recurrent_patience_after (both scaled by 1 / fraction; 0 = off: recurrent_epochs)."""
    recurrent_patience_after: int
    """Epochs the VAE and GAN train before their patience counts (the paper's 30, COSMO's epochs)."""
    transition_epochs: int
    """Epochs of Baseline1-3; 0 = the shipped COSMO global model's own (its config.json)."""
    max_steps: int
    """Cap on optimisation steps per training (0 = none)."""


@dataclasses.dataclass(frozen=True)
class ShipBudget:
    """The full training of the shipped rivals (the benchmarks' FULL budget's training fields): the
    VAE and GAN at least COSMO's 30 epochs, then until their held-out measure has not improved for 5
    (60 at most)."""

    recurrent_epochs: int = 60
    recurrent_patience: int = 5
    recurrent_patience_after: int = 30
    transition_epochs: int = 0
    max_steps: int = 0


SHIP = ShipBudget()


#: Settings of the shipped COSMO global model (its config.json) that the Baseline1-3 runs copy.
TRANSITION_SETTINGS = ("epochs", "lr", "beta1", "beta2", "batch_size", "stride", "mirror", "seed", "gap", "gap_min",
                       "feature_dim", "hidden", "coefficient", "train_split", "data_fraction")


def transition_rival(shipped_global: Path, data: Path, name: str, budget: RivalBudget) -> TrainRun:
    """The training of global-composition rival `name` (a BASELINE_SWITCHES key) with the shipped
    COSMO model's own training settings (its config.json); budget.transition_epochs > 0 overrides
    the epochs (the quick run)."""
    config = json.loads((shipped_global / "config.json").read_text())
    shipped = {k: config[k] for k in TRANSITION_SETTINGS if k in config}
    train_fields = {f.name for f in dataclasses.fields(TrainConfig)}
    train = from_dict(TrainConfig, {k: v for k, v in shipped.items() if k in train_fields})
    arch = from_dict(TransitionTrainConfig, {k: v for k, v in shipped.items() if k not in train_fields})
    train = dataclasses.replace(train, data=data, max_steps=budget.max_steps, epochs=budget.transition_epochs or train.epochs)
    return TrainRun("global", train, baseline_options(name, arch))


VALIDATIONS = 10
"""About how many times a study's training validates (val_every = epochs // VALIDATIONS): a run on
10 % of the data has 10x the epochs of one on all of it, and validating after each of them would
cost more than the training (a local network's validation takes ~13 s, its 10 %-epoch ~1 s)."""


def val_every(epochs: int) -> int:
    """Epochs between a study training's validations (1 up to 2 * VALIDATIONS - 1 epochs)."""
    return max(1, epochs // VALIDATIONS)


def recurrent_rivals(data: Path, f: float, budget: RivalBudget) -> dict[str, TrainRun]:
    """The VAE and GAN trainings on `data`, a fraction `f` of their training data (D_T and D_R but
    the validation takes their held-out measure is on), with the same number of optimisation steps
    at every fraction (epochs, and the early stopping's, scaled by 1 / f). With early stopping on,
    they validate every epoch."""
    def scaled(epochs: int) -> int:
        return int(np.ceil(epochs / f))
    epochs = scaled(budget.recurrent_epochs)
    patience = dict(patience=scaled(budget.recurrent_patience), patience_after=scaled(budget.recurrent_patience_after)) \
        if budget.recurrent_patience else {}
    recurrent = TrainConfig(data=data, max_steps=budget.max_steps, epochs=epochs, val_every=1 if patience else val_every(epochs),
                            train_split="all", batch_size=64, **patience)
    return {"vae": TrainRun("vae", recurrent, RecurrentTrainConfig()),
            "gan": TrainRun("gan", dataclasses.replace(recurrent, lr=5e-5), RecurrentTrainConfig())}


#: The rivals a models/ folder may ship beside COSMO's local and global networks (rival_run trains
#: each as rival_models does): with all of them there, the benchmarks read models/ instead of training.
SHIPPED_RIVALS = (*BASELINE_SWITCHES, "vae", "gan")


def rival_run(name: str, data: Path, shipped: Path, budget: RivalBudget) -> TrainRun:
    """The training of rival `name` exactly as rival_models trains it on all of `data` (Baseline1-3
    with the shipped COSMO global model's settings, the VAE and GAN on both splits), written nowhere yet."""
    if name in BASELINE_SWITCHES:
        return transition_rival(shipped / "global", data, name, budget)
    recurrent = recurrent_rivals(data, 1.0, budget)
    if name in recurrent:
        return recurrent[name]
    raise ValueError(f"unknown rival {name!r}; the rivals are {list(SHIPPED_RIVALS)}")


