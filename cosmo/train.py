"""`python -m cosmo.train local|global --data DATASET --out FOLDER [options]`.

Trains COSMO's local (content/style) or global (bi-directional transition)
composition network on the dataset's training set D_T, validating on the
held-out bank D_R each epoch; `vae` and `gan` train the parametric rivals
(pass --train-split all to train them on D_T and D_R, as the paper did). Writes model.pt (weights + normalisers +
config), checkpoint.pt (resumable with --resume), config.json (the resolved
config), loss.csv and loss.png into the output folder. From Python:
`train_network(TrainRun(network, TrainConfig(...), <its ARCHS options>))`.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from typing import Literal

from cosmo.cli import cli_main
from cosmo.data.dataset import load_dataset
from cosmo.dataclass_cli import add_arguments, from_namespace, to_dict
from cosmo.training.config import RUN_PLACE_FIELDS, TrainConfig
from cosmo.training.local_task import LocalTrainConfig, local_task
from cosmo.training.loop import train
from cosmo.training.recurrent_task import RecurrentTrainConfig, gan_task, vae_task
from cosmo.training.transition_task import TransitionTrainConfig, transition_task

Network = Literal["local", "global", "vae", "gan"]
ArchConfig = LocalTrainConfig | TransitionTrainConfig | RecurrentTrainConfig
ARCHS: dict[str, type] = {"local": LocalTrainConfig, "global": TransitionTrainConfig, "vae": RecurrentTrainConfig, "gan": RecurrentTrainConfig}
BUILDERS = {"local": local_task, "global": transition_task, "vae": vae_task, "gan": gan_task}


@dataclass(frozen=True)
class TrainRun:
    """One training run: which network, the settings every network shares and the network's own options."""

    network: Network
    """COSMO's local (content/style) or global (transition) network, or the VAE / GAN rival."""
    train: TrainConfig
    """Data, optimiser, epochs and the run folder."""
    arch: ArchConfig
    """The network's own options: an instance of ARCHS[network]."""

    def __post_init__(self) -> None:
        if type(self.arch) is not ARCHS[self.network]:
            raise ValueError(f"the {self.network} network takes {ARCHS[self.network].__name__} options, got {type(self.arch).__name__}")


def settings(run: TrainRun) -> dict:
    """What a run trains, flat as in its config.json: the training config's fields and the
    network's options, without where the run is written and how it reports (RUN_PLACE_FIELDS)."""
    merged = {**to_dict(run.train), **to_dict(run.arch)}
    return {k: v for k, v in merged.items() if k not in RUN_PLACE_FIELDS}


def train_network(run: TrainRun) -> dict[str, float]:
    """Train (or, with run.train.resume, continue) one network into run.train.out; returns the
    last epoch's log row. Raises MotionDataError / FileNotFoundError / ValueError for bad inputs."""
    import torch

    ds = load_dataset(run.train.data)
    torch.manual_seed(run.train.seed)  # the network's initial weights are drawn when the task is built
    task, model_config = BUILDERS[run.network](ds, run.train, run.arch)
    print(f"training {task.kind} on {task.n_train} samples; run folder {run.train.out}")
    return train(task, run.train, model_config, run.arch)


def parser() -> argparse.ArgumentParser:
    """The command line: one subcommand per network, each with TrainConfig's and its ARCHS options."""
    p = argparse.ArgumentParser(prog="python -m cosmo.train", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="network", required=True)
    helps = {"local": "COSMO's local (content/style) network", "global": "COSMO's global (transition) network",
             "vae": "the VAE rival (MT-VAE style)", "gan": "the GAN rival (HP-GAN style)"}
    for name, arch in ARCHS.items():
        s = sub.add_parser(name, help=f"train {helps[name]}")
        add_arguments(s, TrainConfig, group=False, bool_defaults=False)
        add_arguments(s, arch, group=False, bool_defaults=False)
    return p


@cli_main
def main(argv: list[str] | None = None) -> int:
    """The command line: 0 after training, 2 (and the reason on stderr) for bad inputs."""
    ns = parser().parse_args(argv)
    run = TrainRun(ns.network, from_namespace(TrainConfig, ns), from_namespace(ARCHS[ns.network], ns))
    last = train_network(run)
    print("final: " + ", ".join(f"{k} {v:.4g}" for k, v in last.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
