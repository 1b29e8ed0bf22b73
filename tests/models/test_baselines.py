"""The rivals: classical fillers, transition baselines, VAE and GAN (real windows)."""

from pathlib import Path

import numpy as np
import pytest
import torch

from cosmo.data.dataset import load_dataset
from cosmo.data.fk import bone_lengths
from cosmo.data.skeletons import CANONICAL_PARENTS
from cosmo.models.baselines.classical import ClassicalFill, linear_fill, slerp_fill, zero_velocity_fill
from cosmo.models.baselines.loaded import RecurrentModel
from cosmo.models.baselines.recurrent import RecurrentConfig
from cosmo.train import main as train_main
from cosmo.training.config import TrainConfig
from cosmo.training.recurrent_task import RecurrentTrainConfig, gan_task, vae_task


@pytest.fixture(scope="module")
def two_poses(small_dataset_path):
    ds = load_dataset(small_dataset_path)
    p = ds.clip_positions(ds.clip_index("dataset-2_walk_normal_001")).astype(np.float64)
    q = ds.clip_positions(ds.clip_index("dataset-2_run_normal_002")).astype(np.float64)
    return p[40], q[10] + np.array([1.0, 0.5, 0.0])


def test_classical_fills(two_poses):
    a, b = two_poses
    lin = linear_fill(a, b, 9)
    np.testing.assert_allclose(lin[4], (a + b) / 2)
    s = slerp_fill(a, b, 9)
    seq = np.concatenate([a[None], s, b[None]])
    lengths = bone_lengths(seq, CANONICAL_PARENTS)
    # bone lengths go monotonically from a's to b's (interpolated, never shrunk as in lerp)
    np.testing.assert_allclose(lengths[5], (lengths[0] + lengths[-1]) / 2, atol=1e-9)
    np.testing.assert_allclose(s[:, 0], lin[:, 0])  # the root moves on the same straight line
    np.testing.assert_array_equal(zero_velocity_fill(a, b, 4), np.repeat(a[None], 4, 0))
    with pytest.raises(ValueError, match="choices"):
        ClassicalFill("cubic")
    f = ClassicalFill("slerp")
    np.testing.assert_allclose(f.fill(np.repeat(a[None], 5, 0), np.repeat(b[None], 5, 0), 9), s)


@pytest.mark.slow
@pytest.mark.parametrize("build", [vae_task, gan_task], ids=["vae", "gan"])
def test_parametric_rivals_train_on_real_windows(small_dataset_path, build):
    torch.manual_seed(0)
    ds = load_dataset(small_dataset_path)
    # the predicted frames as they are (keep_bones off), so that the GAN's bone-length loss has bones to steady
    arch = RecurrentTrainConfig(model=RecurrentConfig(keep_bones=False))
    task, rc = build(ds, TrainConfig(stride=20, lr=1e-3, train_split="all", progress_bar=False), arch)
    assert task.n_train > 50
    rng = np.random.default_rng(0)
    idx = np.arange(16)
    if task.step is None:
        opt = torch.optim.Adam(task.model.parameters(), lr=1e-3)
        first = task.loss(idx, rng).item()
        for _ in range(10):
            loss = task.loss(idx, rng)
            opt.zero_grad()
            loss.backward()
            opt.step()
        assert task.loss(idx, rng).item() < first
    else:
        # the generator's own objective has a supervised part, the bone-length loss: its updates must make
        # the held-out rollouts' bones steadier (a step that does nothing, or the wrong way, fails)
        before = task.validate()
        opt = torch.optim.Adam(task.parameters(), lr=1e-3, betas=(0.5, 0.9))
        for _ in range(6):
            task.step(idx, rng, opt)
        with torch.no_grad():
            after = task.validate()
        assert np.isfinite(after["val_mean_future_mm"])
        assert after["val_bone_std_mm"] < 0.8 * before["val_bone_std_mm"], (before, after)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["vae", "gan"])
def test_parametric_rivals_generate_deterministically(small_dataset_path, tmp_path, kind):
    out = tmp_path / kind
    assert train_main([kind, "--data", str(small_dataset_path), "--out", str(out), "--epochs", "1", "--max-steps", "2",
                       "--stride", "40", "--no-progress-bar", "--train-split", "all"]) == 0
    model = RecurrentModel.load(out / "model.pt", kind)
    ds = load_dataset(small_dataset_path)
    ctx = ds.clip_positions(0)[:5].astype(np.float64)
    a = model.generate(ctx, 100, np.random.default_rng(3))
    b = model.generate(ctx, 100, np.random.default_rng(3))
    c = model.generate(ctx, 100, np.random.default_rng(4))
    assert a.shape == (100, 21, 3)
    np.testing.assert_allclose(a[0], ctx[-1])
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


@pytest.mark.slow
def test_transition_baselines_train_with_cosmos_settings(small_dataset_path, tmp_path):
    from cosmo.models.loaded import TransitionNet
    from cosmo.models.transition import BASELINE_SWITCHES
    from cosmo.train import TrainRun, train_network
    from cosmo.training.transition_task import baseline_options

    for kind, off in BASELINE_SWITCHES.items():
        out = tmp_path / kind
        train = TrainConfig(data=small_dataset_path, out=out, epochs=1, max_steps=2, stride=40, progress_bar=False)
        train_network(TrainRun("global", train, baseline_options(kind)))
        net = TransitionNet.load(out / "model.pt", kinds=(kind,))
        assert net.net.cfg.use_goal == ("use_goal" not in off)
        assert net.net.cfg.bidirectional == ("bidirectional" not in off)
        ctx = np.zeros((5, 21, 3))
        assert net.fill(ctx, ctx + 0.1, 12).shape == (12, 21, 3)


def _bone_std_mm(seq: np.ndarray) -> float:
    return float(bone_lengths(seq, CANONICAL_PARENTS)[:, 1:].std(axis=0).mean() * 1000)


#: The shipped rivals (models/<kind>) retrained with keep_bones; the others predate it.
RETRAINED_WITH_KEEP_BONES = ("vae", "gan")


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["vae", "gan"])
def test_a_rival_trained_with_keep_bones_rolls_out_on_its_history_s_skeleton(small_dataset_path, tmp_path, kind):
    """A shipped rival retrained with keep_bones keeps its bones over a raw 480-frame rollout (issue 51: bone-length
    std <= 20 mm before any clean-up); one shipped before it (trained without) grows its body chunk after chunk.
    Trained with keep_bones (the default now), even a barely trained one keeps every bone at the history's
    length in its raw output."""
    ds = load_dataset(small_dataset_path)
    ctx = ds.clip_positions(ds.clip_index("dataset-2_walk_normal_001"))[:5].astype(np.float64)
    shipped = RecurrentModel.load(Path(__file__).resolve().parents[2] / "models" / kind / "model.pt", kind)
    raw_std_mm = _bone_std_mm(shipped.generate(ctx, 480, np.random.default_rng(0)))
    if kind in RETRAINED_WITH_KEEP_BONES:
        assert shipped.cfg.keep_bones and raw_std_mm <= 20.0, raw_std_mm
    else:
        assert not shipped.cfg.keep_bones and raw_std_mm > 100.0, raw_std_mm
    out = tmp_path / kind
    assert train_main([kind, "--data", str(small_dataset_path), "--out", str(out), "--epochs", "1", "--max-steps", "3",
                       "--stride", "40", "--no-progress-bar", "--train-split", "all"]) == 0
    model = RecurrentModel.load(out / "model.pt", kind)
    seq = model.generate(ctx, 480, np.random.default_rng(0))
    assert model.cfg.keep_bones and np.isfinite(seq).all()
    np.testing.assert_allclose(bone_lengths(seq, CANONICAL_PARENTS)[:, 1:], np.repeat(bone_lengths(ctx[-1:], CANONICAL_PARENTS)[:, 1:], 480, 0),
                               atol=1e-4)  # 0.1 mm: the float32 round-off of 16 chunks


def test_the_rivals_held_out_measure_is_on_clips_they_never_train_on(small_dataset_path):
    """Trained on every clip (the paper's comparison), a rival validates on D_T's validation takes and
    trains on none of them; trained on D_T, it validates on D_R. A clip in both would make early
    stopping watch training data."""
    from cosmo.data.split import validation_takes
    from cosmo.training.local_task import train_clip_mask
    from cosmo.training.recurrent_task import held_out_mask

    ds = load_dataset(small_dataset_path)
    every = TrainConfig(train_split="all")
    held = held_out_mask(ds, every)
    assert held.any() and np.array_equal(held, validation_takes(ds.names, ds.content, ds.style, ds.split))
    task, _ = vae_task(ds, TrainConfig(train_split="all", stride=60, progress_bar=False), RecurrentTrainConfig())

    def windows(mask):
        return sum(len(range(0, n - 35 + 1, 60)) for n in ds.clip_lengths()[mask]) * 2  # mirrored, stride 60
    assert task.n_train == windows(train_clip_mask(ds, every) & ~held)  # the validation takes' chunks are not among them
    assert np.array_equal(held_out_mask(ds, TrainConfig(train_split="train")), ds.split == "ref")
