"""`python -m cosmo.train local|global --data DATASET --out FOLDER [options]`.

Trains COSMO's local (content/style) or global (bi-directional transition)
composition network on the dataset's training set D_T, validating on the
held-out bank D_R each epoch; `vae` and `gan` train the parametric rivals
(pass --train-split all to train them on D_T and D_R, as the paper did). Writes model.pt (weights + normalisers +
config), checkpoint.pt (resumable with --resume), config.json (the resolved
config), loss.csv and loss.png into the output folder.
"""

from __future__ import annotations

import argparse
import sys

from cosmo.data.dataset import load_dataset
from cosmo.data.errors import MotionDataError
from cosmo.dataclass_cli import add_arguments, from_namespace
from cosmo.training.config import TrainConfig
from cosmo.training.local_task import LocalTrainConfig, local_task
from cosmo.training.loop import train
from cosmo.training.recurrent_task import RecurrentTrainConfig, gan_task, vae_task
from cosmo.training.transition_task import TransitionTrainConfig, transition_task

ARCHS = {"local": LocalTrainConfig, "global": TransitionTrainConfig, "vae": RecurrentTrainConfig, "gan": RecurrentTrainConfig}
BUILDERS = {"local": local_task, "global": transition_task, "vae": vae_task, "gan": gan_task}


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m cosmo.train", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="network", required=True)
    helps = {"local": "COSMO's local (content/style) network", "global": "COSMO's global (transition) network",
             "vae": "the VAE rival (MT-VAE style)", "gan": "the GAN rival (HP-GAN style)"}  # fmt: skip
    for name, arch in ARCHS.items():
        s = sub.add_parser(name, help=f"train {helps[name]}")
        add_arguments(s, TrainConfig, group=False, bool_defaults=False)
        add_arguments(s, arch, group=False, bool_defaults=False)
    return p


def main(argv: list[str] | None = None) -> int:
    ns = parser().parse_args(argv)
    cfg = from_namespace(TrainConfig, ns)
    arch = from_namespace(ARCHS[ns.network], ns)
    try:
        ds = load_dataset(cfg.data)
        task, mcfg = BUILDERS[ns.network](ds, cfg, arch)
    except (MotionDataError, FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"training {task.kind} on {task.n_train} samples; run folder {cfg.out}")
    last = train(task, cfg, mcfg, arch)
    print("final: " + ", ".join(f"{k} {v:.4g}" for k, v in last.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
