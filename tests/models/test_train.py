"""Training smoke tests on real windows (a few steps each)."""

import json

import numpy as np
import pytest
import torch

from cosmo.models.checkpoint import CheckpointError, load_checkpoint
from cosmo.models.loaded import LocalModel, TransitionNet
from cosmo.train import main


def run(network, data, out, *extra):
    return main([network, "--data", str(data), "--out", str(out), "--no-progress", "--threads", "1", *extra])


def test_local_training_smoke_and_resume(small_dataset_path, tmp_path):
    out = tmp_path / "local"
    assert run("local", small_dataset_path, out, "--epochs", "2", "--max-steps", "6", "--stride", "30", "--lr", "1e-3") == 0
    for f in ("model.pt", "checkpoint.pt", "config.json", "loss.csv", "loss.png"):
        assert (out / f).is_file(), f
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["lr"] == 1e-3 and cfg["style_bases"] == 16 and cfg["window"] == 120
    model = LocalModel.load(out / "model.pt")
    assert model.net.cfg.window == 120
    # resume continues the epoch count from the checkpoint
    assert run("local", small_dataset_path, out, "--epochs", "2", "--stride", "30", "--lr", "1e-3", "--resume", "--max-steps", "12") == 0
    history = load_checkpoint(out / "checkpoint.pt", ("local",))["history"]
    assert [h["epoch"] for h in history] == [1, 2]


def test_a_few_steps_reduce_the_loss(small_dataset_path, tmp_path):
    from cosmo.data.dataset import load_dataset
    from cosmo.training.config import TrainConfig
    from cosmo.training.local_task import LocalTrainConfig, local_task
    from cosmo.training.transition_task import TransitionTrainConfig, transition_task

    ds = load_dataset(small_dataset_path)
    torch.manual_seed(0)
    for build, arch in ((local_task, LocalTrainConfig()), (transition_task, TransitionTrainConfig(gap_min=40))):
        task, _ = build(ds, TrainConfig(stride=20, progress=False), arch)
        opt = torch.optim.Adam(task.model.parameters(), lr=1e-3)
        rng = np.random.default_rng(0)
        idx = np.arange(min(16, task.n_train))
        first = task.loss(idx, rng).item()
        for _ in range(15):
            loss = task.loss(idx, rng)
            opt.zero_grad()
            loss.backward()
            opt.step()
        assert task.loss(idx, rng).item() < 0.8 * first, task.kind


def test_global_training_smoke(small_dataset_path, tmp_path):
    out = tmp_path / "global"
    assert run("global", small_dataset_path, out, "--epochs", "1", "--max-steps", "3", "--stride", "40") == 0
    net = TransitionNet.load(out / "model.pt")
    assert net.kind == "global" and net.net.cfg.coefficient == "convex"
    with pytest.raises(CheckpointError, match="expected one of \\['local'\\]"):
        LocalModel.load(out / "model.pt")


def test_bad_training_inputs(tmp_path, capsys):
    assert run("local", tmp_path / "none.npz", tmp_path / "o") == 2
    assert "dataset file not found" in capsys.readouterr().err


def test_contact_consistency_term_penalises_planted_slide_only() -> None:
    from cosmo.training.local_task import contact_slide_loss

    T = 10
    pos = torch.zeros(1, T, 21, 3)
    contacts = torch.zeros(1, T, 2, dtype=torch.bool)
    contacts[0, :5, 0] = True  # the left foot planted for 5 frames
    pos[0, :, 16, 0] = torch.linspace(0, 0.09, T)  # the left toe slides 1 cm/frame...
    pos[0, :, 15, 0] = torch.linspace(0, 0.09, T)  # ...and so does the ankle
    assert torch.isclose(contact_slide_loss(pos, contacts), torch.tensor(0.5))  # (1 cm/frame)^2, one foot of two
    pos[0, :, 15, 0] = 0.0  # the ankle stays: the foot's slower joint is planted
    assert contact_slide_loss(pos, contacts).item() == 0.0
    pos[0, 5:, 15, 0] = 1.0  # sliding where the foot is not planted costs nothing
    assert contact_slide_loss(pos, contacts).item() == 0.0
    moving = pos.clone().requires_grad_(True)
    contacts[0, :, 1] = True
    pos2 = moving + torch.linspace(0, 0.09, T)[None, :, None, None]
    contact_slide_loss(pos2, contacts).backward()
    assert moving.grad is not None and moving.grad.abs().sum() > 0


def test_local_training_with_the_contact_term_reports_planted_slide(small_dataset_path, tmp_path):
    out = tmp_path / "local_contact"
    assert run("local", small_dataset_path, out, "--epochs", "1", "--max-steps", "4", "--stride", "30", "--contact-weight", "1.0") == 0
    assert json.loads((out / "config.json").read_text())["contact_weight"] == 1.0
    header = (out / "loss.csv").read_text().splitlines()[0]
    assert "val_planted_slide_cm2" in header


def test_training_is_a_function_over_a_typed_config(small_dataset_path, tmp_path):
    import dataclasses

    from cosmo.models.transition import TransitionConfig
    from cosmo.train import TrainRun, settings, train_network
    from cosmo.training.config import TrainConfig
    from cosmo.training.local_task import LocalTrainConfig
    from cosmo.training.transition_task import TransitionTrainConfig

    train = TrainConfig(data=small_dataset_path, out=tmp_path / "f", epochs=1, max_steps=2, stride=40, progress=False, threads=1)
    run = TrainRun("global", train, TransitionTrainConfig(model=TransitionConfig(bidirectional=False), kind="baseline2"))
    last = train_network(run)
    assert last["step"] == 2 and TransitionNet.load(tmp_path / "f" / "model.pt", kinds=("baseline2",)).net.cfg.bidirectional is False
    recorded = json.loads((tmp_path / "f" / "config.json").read_text())
    assert all(recorded[k] == v for k, v in settings(run).items())  # config.json records every setting
    assert "model" not in recorded and recorded["bidirectional"] is False  # the model config's fields, flat
    # where a run goes and how it reports are not settings
    moved = dataclasses.replace(run, train=dataclasses.replace(train, out=tmp_path / "g", progress=True, resume=True))
    assert settings(moved) == settings(run) and "out" not in settings(run)
    with pytest.raises(ValueError, match="the local network takes LocalTrainConfig options"):
        TrainRun("local", train, TransitionTrainConfig())
    assert TrainRun("local", train, LocalTrainConfig()).arch.model.window == 120


def test_the_same_run_twice_in_one_process_trains_the_same_weights(small_dataset_path, tmp_path):
    """The initial weights come from the run's seed, not from the process's torch state."""
    from cosmo.train import TrainRun, train_network
    from cosmo.training.config import TrainConfig
    from cosmo.training.transition_task import TransitionTrainConfig

    weights = []
    for k in range(2):
        torch.manual_seed(100 + k)  # whatever the process did before
        train = TrainConfig(data=small_dataset_path, out=tmp_path / f"r{k}", epochs=1, max_steps=2, stride=40, progress=False, threads=1)
        train_network(TrainRun("global", train, TransitionTrainConfig()))
        weights.append(load_checkpoint(tmp_path / f"r{k}" / "model.pt", ("global",))["state_dict"])
    assert weights[0].keys() == weights[1].keys()
    assert all(torch.equal(weights[0][k], weights[1][k]) for k in weights[0])
