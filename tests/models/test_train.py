"""Training smoke tests on real windows (a few steps each)."""

import json

import numpy as np
import pytest
import torch

from cosmo.models.checkpoint import CheckpointError, load_checkpoint
from cosmo.models.loaded import LocalModel, TransitionNet
from cosmo.train import main


def run(network, data, out, *extra):
    return main([network, "--data", str(data), "--out", str(out), "--no-progress-bar", "--torch-threads", "1", *extra])


@pytest.mark.slow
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


@pytest.mark.slow
def test_an_interrupted_run_leaves_a_checkpoint_and_no_model(small_dataset_path, tmp_path, monkeypatch):
    """model.pt means finished: a run killed after epoch 1 of 2 has only its checkpoint, and
    --resume finishes it and writes model.pt."""
    import cosmo.training.loop as loop

    out = tmp_path / "local"
    real_write_log, calls = loop.write_log, []

    def killed_after_epoch_1(folder, history):
        real_write_log(folder, history)
        calls.append(len(history))
        raise KeyboardInterrupt

    monkeypatch.setattr(loop, "write_log", killed_after_epoch_1)
    with pytest.raises(KeyboardInterrupt, match="^$"):  # the interrupt itself, not an error it caused
        run("local", small_dataset_path, out, "--epochs", "2", "--stride", "30", "--max-steps", "0")
    assert calls == [1] and (out / "checkpoint.pt").is_file() and not (out / "model.pt").exists()
    monkeypatch.setattr(loop, "write_log", real_write_log)
    assert run("local", small_dataset_path, out, "--epochs", "2", "--stride", "30", "--resume") == 0
    assert [h["epoch"] for h in load_checkpoint(out / "model.pt", ("local",))["history"]] == [1, 2]


@pytest.mark.slow
def test_val_every_validates_the_first_every_kth_and_the_last_epoch(small_dataset_path, tmp_path, capsys):
    out = tmp_path / "local"
    assert run("local", small_dataset_path, out, "--epochs", "4", "--val-every", "3", "--stride", "60") == 0
    history = load_checkpoint(out / "model.pt", ("local",))["history"]
    validated = [h["epoch"] for h in history if np.isfinite(h["val_recon_mm"])]
    assert validated == [1, 3, 4] and np.isnan(history[1]["val_planted_slide_cm2"])
    assert run("local", small_dataset_path, tmp_path / "bad", "--val-every", "0") == 2
    assert "val_every must be >= 1" in capsys.readouterr().err


@pytest.mark.slow
def test_a_few_steps_reduce_the_loss(small_dataset_path, tmp_path):
    from cosmo.data.dataset import load_dataset
    from cosmo.training.config import TrainConfig
    from cosmo.training.local_task import LocalTrainConfig, local_task
    from cosmo.training.transition_task import TransitionTrainConfig, transition_task

    ds = load_dataset(small_dataset_path)
    torch.manual_seed(0)
    for build, arch in ((local_task, LocalTrainConfig()), (transition_task, TransitionTrainConfig(gap_min=40))):
        task, _ = build(ds, TrainConfig(stride=20, progress_bar=False), arch)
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


@pytest.mark.slow
def test_global_training_smoke(small_dataset_path, tmp_path):
    out = tmp_path / "global"
    assert run("global", small_dataset_path, out, "--epochs", "1", "--max-steps", "3", "--stride", "40") == 0
    net = TransitionNet.load(out / "model.pt")
    assert net.kind == "global" and net.net.cfg.coefficient == "convex"
    with pytest.raises(CheckpointError, match="expected one of \\['local'\\]"):
        LocalModel.load(out / "model.pt")


@pytest.mark.slow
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


@pytest.mark.slow
def test_local_training_with_the_contact_term_reports_planted_slide(small_dataset_path, tmp_path):
    out = tmp_path / "local_contact"
    assert run("local", small_dataset_path, out, "--epochs", "1", "--max-steps", "4", "--stride", "30", "--contact-weight", "1.0") == 0
    assert json.loads((out / "config.json").read_text())["contact_weight"] == 1.0
    header = (out / "loss.csv").read_text().splitlines()[0]
    assert "val_planted_slide_cm2" in header


@pytest.mark.slow
def test_training_is_a_function_over_a_typed_config(small_dataset_path, tmp_path):
    import dataclasses

    from cosmo.models.transition import TransitionConfig
    from cosmo.train import TrainRun, settings, train_network
    from cosmo.training.config import TrainConfig
    from cosmo.training.local_task import LocalTrainConfig
    from cosmo.training.transition_task import TransitionTrainConfig

    train = TrainConfig(data=small_dataset_path, out=tmp_path / "f", epochs=1, max_steps=2, stride=40, progress_bar=False, torch_threads=1)
    run = TrainRun("global", train, TransitionTrainConfig(model=TransitionConfig(bidirectional=False), kind="baseline2"))
    last = train_network(run)
    assert last["step"] == 2 and TransitionNet.load(tmp_path / "f" / "model.pt", kinds=("baseline2",)).net.cfg.bidirectional is False
    recorded = json.loads((tmp_path / "f" / "config.json").read_text())
    assert all(recorded[k] == v for k, v in settings(run).items())  # config.json records every setting
    assert "model" not in recorded and recorded["bidirectional"] is False  # the model config's fields, flat
    # where a run goes and how it reports are not settings
    moved = dataclasses.replace(run, train=dataclasses.replace(train, out=tmp_path / "g", progress_bar=True, resume=True))
    assert settings(moved) == settings(run) and "out" not in settings(run)
    with pytest.raises(ValueError, match="the local network takes LocalTrainConfig options"):
        TrainRun("local", train, TransitionTrainConfig())
    assert TrainRun("local", train, LocalTrainConfig()).arch.model.window == 120


@pytest.mark.slow
def test_the_same_run_twice_in_one_process_trains_the_same_weights(small_dataset_path, tmp_path):
    """The initial weights come from the run's seed, not from the process's torch state."""
    from cosmo.train import TrainRun, train_network
    from cosmo.training.config import TrainConfig
    from cosmo.training.transition_task import TransitionTrainConfig

    weights = []
    for k in range(2):
        torch.manual_seed(100 + k)  # whatever the process did before
        train = TrainConfig(data=small_dataset_path, out=tmp_path / f"r{k}", epochs=1, max_steps=2, stride=40, progress_bar=False, torch_threads=1)
        train_network(TrainRun("global", train, TransitionTrainConfig()))
        weights.append(load_checkpoint(tmp_path / f"r{k}" / "model.pt", ("global",))["state_dict"])
    assert weights[0].keys() == weights[1].keys()
    assert all(torch.equal(weights[0][k], weights[1][k]) for k in weights[0])


def test_goal_jitter_moves_the_goal_rigidly_and_leaves_the_past_alone(small_dataset_path) -> None:
    from cosmo.cleanup.warp import smootherstep
    from cosmo.data.dataset import load_dataset
    from cosmo.models.features import heading_angle, root_xy
    from cosmo.models.transition import CONTEXT
    from cosmo.training.transition_task import jitter_goal, smootherstep_t

    u = np.linspace(-0.2, 1.2, 15)
    np.testing.assert_allclose(smootherstep_t(torch.as_tensor(u)).numpy(), smootherstep(u), atol=1e-12)
    ds = load_dataset(small_dataset_path)
    gap = 20
    window = ds.clip_positions(int(ds.indices("train")[0]))[: 2 * CONTEXT + 40].astype(np.float64)
    raw = torch.as_tensor(np.stack([window, window]))
    yaw, shift = torch.tensor([0.5, 0.0]), torch.tensor([[0.2, -0.1], [0.0, 0.0]])
    out = jitter_goal(raw, gap, yaw, shift).numpy()
    np.testing.assert_allclose(out[1], window, atol=1e-12)  # no jitter, no change
    np.testing.assert_allclose(out[0, :CONTEXT], window[:CONTEXT], atol=1e-12)  # the past context untouched
    goal = slice(CONTEXT + gap, 2 * CONTEXT + gap)
    turned = np.angle(np.exp(1j * (heading_angle(out[0, goal]) - heading_angle(window[goal]))))
    np.testing.assert_allclose(turned, 0.5, atol=1e-9)  # the goal turned by the yaw...
    np.testing.assert_allclose(root_xy(out[0, goal]) - root_xy(window[goal]), np.tile([0.2, -0.1], (CONTEXT, 1)), atol=1e-9)  # ...and moved
    mid = heading_angle(out[0, CONTEXT + gap // 2]) - heading_angle(window[CONTEXT + gap // 2])
    assert 0.1 < np.angle(np.exp(1j * mid)) < 0.4  # the gap's frames blend in between
    pairwise = lambda f: np.linalg.norm(f[:, :, None] - f[:, None, :], axis=-1)  # noqa: E731
    np.testing.assert_allclose(pairwise(out[0]), pairwise(window), atol=1e-9)  # every frame rigid: bones kept


@pytest.mark.slow
def test_global_training_with_goal_jitter_smoke(small_dataset_path, tmp_path) -> None:
    out = tmp_path / "jitter"
    assert run("global", small_dataset_path, out, "--epochs", "1", "--max-steps", "3", "--stride", "40",
               "--goal-jitter-deg", "30", "--goal-jitter-m", "0.15") == 0
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["goal_jitter_deg"] == 30.0 and cfg["goal_jitter_m"] == 0.15
    assert run("global", small_dataset_path, tmp_path / "bad", "--goal-jitter-deg", "-5", "--max-steps", "1") == 2


def test_early_stopping_counts_only_after_its_start_epoch() -> None:
    from cosmo.training.loop import stop_early

    rows = [{"v": v} for v in (9.0, 8.0, 7.0, 7.5, 7.6, 7.7)]
    assert not stop_early(rows[:5], "v", patience=3, after=2)  # best at epoch 3, two epochs without since
    assert stop_early(rows, "v", patience=3, after=2)  # three now
    assert not stop_early(rows, "v", patience=3, after=6)  # none counts before epoch 6 ends
    assert not stop_early([{"v": v} for v in (1.0, 2.0, 3.0, 4.0)], "v", patience=2, after=3)  # only epoch 4 counts: one epoch
    assert not stop_early(rows, "v", patience=0, after=0)  # off


@pytest.mark.slow
def test_early_stopping_keeps_the_best_epochs_weights(small_dataset_path, tmp_path, monkeypatch, capsys):
    """A VAE whose held-out error (scripted here) is best at epoch 3 stops after epoch 5 with patience 2,
    and its model.pt holds epoch 3's weights, not the last epoch's."""
    import cosmo.train as cosmo_train

    scripted = iter([9.0, 8.0, 7.0, 7.5, 7.6, 7.7, 7.8, 7.9])
    original = cosmo_train.BUILDERS["vae"]

    def scripted_vae(*args, **kw):
        task, rc = original(*args, **kw)
        task.validate = lambda: {"val_recon_mm": next(scripted)}
        return task, rc

    monkeypatch.setitem(cosmo_train.BUILDERS, "vae", scripted_vae)
    out = tmp_path / "vae"
    assert run("vae", small_dataset_path, out, "--epochs", "8", "--patience", "2", "--patience-after", "2", "--stride", "60",
               "--max-steps", "0") == 0
    model = load_checkpoint(out / "model.pt", ("vae",))
    ckpt = load_checkpoint(out / "checkpoint.pt", ("vae",))
    assert [h["epoch"] for h in model["history"]] == [1, 2, 3, 4, 5] and "stopped" in capsys.readouterr().out
    for k, v in model["state_dict"].items():
        assert torch.equal(v, ckpt["best_state_dict"][k]), k
    assert any(not torch.equal(v, ckpt["state_dict"][k]) for k, v in model["state_dict"].items())  # not the last epoch's
    assert run("vae", small_dataset_path, tmp_path / "bad", "--epochs", "10", "--patience", "2", "--val-every", "2") == 2
    assert "validates every epoch" in capsys.readouterr().err
