"""CI smoke test: train a few hundred steps on a real retargeted clip, save, resume, reload, evaluate."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from imitation import evaluate, train
from imitation.callbacks import read_curve
from imitation.config import EvalConfig, TrainConfig
from imitation.errors import ImitationConfigError, RunFolderError
from imitation.run_folder import CONFIG_VERSION, RunFolder, read_run_config, trained_samples

REPO = Path(__file__).resolve().parents[2]
SMALL = ["--ppo.n-steps", "128", "--ppo.batch-size", "64", "--ppo.n-epochs", "2",
         "--ppo.policy-layers", "64", "64", "--ppo.value-layers", "64", "64"]


@pytest.fixture(scope="module")
def run_dir(walk_raw_clip_path: Path, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("runs") / "walk"
    argv = ["--clip", str(walk_raw_clip_path), "--out", str(out), "--timesteps", "512", "--envs", "2",
            "--seed", "1", "--eval-every", "256", "--checkpoint-every", "256", "--no-progress-bar", *SMALL]
    assert train.main(argv) == 0
    return out


@pytest.mark.slow
def test_training_writes_a_complete_run_folder(run_dir: Path, walk_raw_clip_path: Path) -> None:
    run = RunFolder(run_dir)
    for path in (run.final_model, run.final_vecnormalize, run.best_model, run.best_vecnormalize, run.clip):
        assert path.is_file(), path
    config, clip_info = read_run_config(run)
    assert config.timesteps == 512 and config.envs == 2 and config.ppo.n_steps == 128
    assert clip_info["retargeted_here"] is True
    from imitation.clip_source import file_sha256

    assert clip_info["source_sha256"] == file_sha256(walk_raw_clip_path)
    latest = run.latest_checkpoint()
    assert latest is not None and latest[2] == 512
    rows = read_curve(run.learning_curve)
    assert [r["samples"] for r in rows] == [256, 512]
    for r in rows:
        assert 0 <= r["eval_normalized_return"] <= 1 and 0 < r["eval_normalized_length"] <= 1
    assert any(run.tensorboard.rglob("events.out.tfevents*"))


@pytest.mark.slow
def test_resume_continues_from_the_latest_checkpoint(run_dir: Path) -> None:
    run = RunFolder(run_dir)
    best_before = run.best_model.read_bytes()
    assert train.main(["--resume", "--out", str(run_dir), "--timesteps", "768", "--no-progress-bar"]) == 0
    assert run.latest_checkpoint()[2] == 768
    rows = read_curve(run.learning_curve)
    assert [r["samples"] for r in rows] == [256, 512, 768]
    # best/ is replaced only when the resumed run's evaluation beats every earlier one
    beaten = rows[2]["eval_normalized_return"] > max(r["eval_normalized_return"] for r in rows[:2])
    assert (run.best_model.read_bytes() != best_before) == beaten
    assert read_run_config(run)[0].timesteps == 768
    # resuming a finished run to its own budget continues from its end: nothing retrained or re-logged
    final_before = run.final_model.read_bytes()
    assert train.main(["--resume", "--out", str(run_dir), "--timesteps", "768", "--no-progress-bar"]) == 0
    assert [r["samples"] for r in read_curve(run.learning_curve)] == [256, 512, 768]
    assert run.final_model.read_bytes() == final_before
    # a crash after the 768 evaluation but before its checkpoint: the resumed run restarts at 512
    # and the curve rows logged after that checkpoint are replaced, not repeated
    for path in run.checkpoint_files(768):
        path.unlink()
    wall_512 = rows[1]["wall_s"]
    assert train.main(["--resume", "--out", str(run_dir), "--timesteps", "768", "--no-progress-bar"]) == 0
    again = read_curve(run.learning_curve)
    assert [r["samples"] for r in again] == [256, 512, 768]
    assert again[2]["wall_s"] > wall_512 and again[:2] == rows[:2]
    # the settings that define the run cannot change on resume
    assert train.main(["--resume", "--out", str(run_dir), "--ppo.gamma", "0.9"]) == 2


@pytest.mark.slow
def test_evaluate_reports_the_tracking_metrics(run_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "eval.json"
    result = evaluate.evaluate(run_dir, EvalConfig(episodes=2, random_start=True, json=out))
    assert json.loads(out.read_text())["summary"] == result["summary"]
    s = result["summary"]
    for key in ("normalized_return", "normalized_length", "success_rate", "g_mpjpe_mm", "accel_error_mm_per_frame2"):
        assert key in s
    assert 0 <= s["normalized_return"] <= 1 and 0 < s["normalized_length"] <= 1
    assert set(s["mean_reward_terms"]) == {"total", "pose", "velocity", "end_effector", "com"}
    # deterministic from the clip start: the same numbers twice
    a = evaluate.evaluate(run_dir, EvalConfig(model="best"))["summary"]
    b = evaluate.evaluate(run_dir, EvalConfig(model="best"))["summary"]
    assert a == b


@pytest.mark.slow
def test_evaluate_writes_the_simulated_motion_as_a_clip_that_exports(run_dir: Path, tmp_path: Path) -> None:
    from bvh import Bvh

    from cosmo.data.clip import load_clip
    from sim.export import main as sim_export

    out = tmp_path / "sim.npz"
    result = evaluate.evaluate(run_dir, EvalConfig(simulated=out))
    clip = load_clip(out)
    steps = result["episodes"][0]["n_steps"]
    assert clip.method == "simulated" and clip.qpos is not None and clip.qvel is not None
    assert clip.n_frames == steps + 1 and clip.positions.shape == (clip.n_frames, 21, 3)
    assert np.isfinite(clip.positions).all() and clip.meta["start_frame"] == 0
    assert sim_export([str(out), "--out", str(tmp_path / "sim.bvh")]) == 0
    assert Bvh((tmp_path / "sim.bvh").read_text()).nframes == clip.n_frames


@pytest.mark.slow
def test_evaluate_writes_a_side_by_side_video(run_dir: Path, tmp_path: Path) -> None:
    video = tmp_path / "walk.mp4"
    env = dict(os.environ, MUJOCO_GL="egl")
    proc = subprocess.run(
        [sys.executable, "-m", "imitation.evaluate", str(run_dir), "--video", str(video),
         "--video-width", "96", "--video-height", "96"],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "normalized return" in proc.stdout
    assert video.is_file() and video.stat().st_size > 1000
    import imageio.v2 as imageio

    frame = imageio.get_reader(video).get_data(0)
    assert frame.shape[:2] == (96, 192)  # policy and reference side by side


@pytest.mark.slow
def test_unknown_run_folder_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(RunFolderError, match="not found"):
        evaluate.evaluate(tmp_path / "nope", EvalConfig())
    (tmp_path / "empty").mkdir()
    with pytest.raises(RunFolderError, match="not a training run folder"):
        evaluate.evaluate(tmp_path / "empty", EvalConfig())
    assert evaluate.main([str(tmp_path / "nope")]) == 2
    assert train.main(["--resume", "--out", str(tmp_path / "nope")]) == 2
    assert train.main(["--timesteps", "10"]) == 2  # no --clip


def test_best_eval_return_reads_the_curve(tmp_path: Path) -> None:
    from imitation.callbacks import CURVE_COLUMNS, best_eval_return

    path = tmp_path / "curve.csv"
    assert best_eval_return(path, 100) == float("-inf")
    rows = [[256, 1.0, 0.25, 0.5, 0.1, 0.2, 0.0, 3], [512, 2.0, 0.5, 0.75, 0.1, 0.2, 0.0, 3], [768, 3.0, 0.125, 0.25, 0.1, 0.2, 0.0, 3]]
    path.write_text(",".join(CURVE_COLUMNS) + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    assert best_eval_return(path, 100) == pytest.approx(50.0)


#: (version, the keys it predates as (section, key) with section "" for train's own, what a run of it
#: reads as): each older version drops its keys on top of the newer ones' (the loop below).
MIGRATIONS = [
    (13, [("ppo", "desired_kl")], lambda c: c.ppo.desired_kl is None),  # the learning-rate schedule alone
    (12, [("env", "start_velocity_noise_radps")], lambda c: c.env.start_velocity_noise_radps == 0.0),  # starts on the reference
    (11, [("env", "failure_stats")], lambda c: c.env.failure_stats == "env"),  # each env kept its own failure rates
    (10, [("", "speeds")], lambda c: c.speeds == ()),  # the clips at their own speed
    (9, [("", "mirror")], lambda c: c.mirror is False),  # no mirror images
    (8, [("env", "push_interval_s"), ("env", "push_velocity_mps")], lambda c: c.env.push_interval_s is None),  # no kicks
    (5, [("env", "start_sampling")], lambda c: c.env.start_sampling == "uniform"),  # start frames drawn uniformly
    (3, [("", "max_wall_s")], lambda c: c.max_wall_s is None),  # no wall-clock limit (version 4)
    # version 1 predates ppo.learning_rate_schedule (a constant rate) and env.physics_hz (the model's 300 Hz,
    # contacts checked every substep)
    (1, [("ppo", "learning_rate_schedule"), ("env", "physics_hz"), ("env", "contact_check")],
     lambda c: c.ppo.learning_rate_schedule == "constant" and c.env.physics_hz == 300 and c.env.contact_check == "substep"),
]


def test_an_old_run_config_reads_as_it_ran(run_dir: Path, tmp_path: Path) -> None:
    """Each config version reads with the defaults its runs had, not today's."""
    import shutil

    old = tmp_path / "old_run"
    shutil.copytree(run_dir, old)
    record = json.loads((old / "config.json").read_text())
    assert record["version"] == CONFIG_VERSION and record["train"]["max_wall_s"] is None
    # version 14 and older chose a collection path: those keys are dropped, the one path left runs
    record["train"].update(env_groups=2, batched_step=False, act_in_workers=False)
    record["version"] = 14

    def read() -> TrainConfig:
        (old / "config.json").write_text(json.dumps(record))
        return read_run_config(RunFolder(old))[0]

    for version, dropped, reads_as_it_ran in MIGRATIONS:
        record["version"] = version
        for section, key in dropped:
            del (record["train"][section] if section else record["train"])[key]
        assert reads_as_it_ran(read()), f"version {version}"
    record["version"], record["train"]["max_wall_s"] = 4, 60.0  # a value given is kept
    assert read().max_wall_s == 60.0
    record["version"], record["train"]["ppo"]["learning_rate_schedule"] = 2, "linear"
    assert read().ppo.learning_rate_schedule == "linear" and read().env.physics_hz == 300
    record["version"] = 99
    with pytest.raises(RunFolderError, match="config version 99"):
        read()


def test_the_wall_clock_limit_stops_training_at_its_limit() -> None:
    from imitation.callbacks import WallClockLimit

    now = [100.0]
    limit = WallClockLimit(5.0, clock=lambda: now[0])
    limit._on_training_start()
    now[0] = 104.9
    assert limit._on_step() and not limit.stopped
    now[0] = 105.0
    assert not limit._on_step() and limit.stopped
    with pytest.raises(ValueError, match="> 0"):
        WallClockLimit(0.0)
    with pytest.raises(ImitationConfigError, match="max_wall_s"):
        TrainConfig(clip=Path("x.npz"), max_wall_s=-1.0)


def test_the_last_line_says_what_stopped_a_training_early() -> None:
    """A run stopped at its target return without a wall-clock limit once crashed formatting the
    limit it did not have (benchmarks/tracker.py's fine-tuning study)."""
    from imitation.train import stop_reason

    at_target = TrainConfig(clip=Path("x.npz"), timesteps=1000, target_return=0.7)
    assert stop_reason(at_target, 1000, False) == ""
    assert stop_reason(at_target, 400, False) == ", stopped at the target return 0.7"
    limited = TrainConfig(clip=Path("x.npz"), timesteps=1000, max_wall_s=60.0, target_return=0.7)
    assert stop_reason(limited, 400, True) == ", stopped at the 60 s wall-clock limit"
    assert stop_reason(limited, 400, False) == ", stopped at the target return 0.7"


@pytest.mark.slow
def test_a_run_stopped_by_its_wall_clock_limit_is_complete_and_resumes(walk_raw_clip_path: Path, tmp_path: Path) -> None:
    out = tmp_path / "limited"
    argv = ["--clip", str(walk_raw_clip_path), "--out", str(out), "--timesteps", "1000000", "--envs", "2", "--workers", "1",
            "--max-wall-s", "2", "--eval-every", "256", "--checkpoint-every", "256", "--no-progress-bar", "--no-tensorboard", *SMALL]
    assert train.main(argv) == 0
    run = RunFolder(out)
    assert run.final_model.is_file() and run.final_vecnormalize.is_file()
    stopped_at = run.latest_checkpoint()[2]
    assert 0 < stopped_at < 1_000_000  # stopped by the limit, not by --timesteps
    # a resumed run may get a new limit (the first rollout alone can take 2 s on a loaded machine)
    resume = ["--out", str(out), "--resume", "--timesteps", str(stopped_at + 256), "--max-wall-s", "600", "--no-progress-bar"]
    assert train.main(resume) == 0
    assert run.latest_checkpoint()[2] >= stopped_at + 256
    assert read_run_config(run)[0].max_wall_s == 600


@pytest.mark.slow
def test_a_linear_wall_schedule_anneals_by_the_wall_clock_limit(walk_raw_clip_path: Path, tmp_path: Path) -> None:
    """Under --max-wall-s the 'linear-wall' learning rate falls with the clock, not only with the
    samples: a run given 10^6 samples and 5 s ends far below its starting rate, where the sample
    schedule alone would still be at 99.9 % of it."""
    from stable_baselines3 import PPO

    out = tmp_path / "annealed"
    argv = ["--clip", str(walk_raw_clip_path), "--out", str(out), "--timesteps", "1000000", "--envs", "2", "--workers", "1",
            "--max-wall-s", "5", "--ppo.learning-rate-schedule", "linear-wall", "--eval-every", "100000",
            "--checkpoint-every", "100000", "--no-progress-bar", "--no-tensorboard", *SMALL]
    assert train.main(argv) == 0
    model = PPO.load(RunFolder(out).final_model, device="cpu")
    sample_fraction_left = 1.0 - model.num_timesteps / 1_000_000
    assert sample_fraction_left > 0.99
    last_rate = model.policy.optimizer.param_groups[0]["lr"]  # the rate of the last update
    assert last_rate < 0.95 * 1e-4 * sample_fraction_left
    assert read_run_config(RunFolder(out))[0].ppo.learning_rate_schedule == "linear-wall"


def _bad_clips(walk_clip, folder: Path) -> dict[str, Path]:
    """A clip file that does not exist, one that is not an .npz, and the real walk with NaN positions or
    the wrong shape (its arrays rewritten as they are, keys and all)."""
    from cosmo.data.clip import save_clip

    good = dict(np.load(save_clip(folder / "walk.npz", walk_clip), allow_pickle=False))
    nan, shape = dict(good), dict(good)
    nan["positions"] = good["positions"].copy()
    nan["positions"][5, 3, 1] = np.nan
    shape["positions"] = good["positions"][:, :20]
    (folder / "corrupt.npz").write_bytes(b"PK\x03\x04 not really a zip")
    np.savez(folder / "nan.npz", **nan)
    np.savez(folder / "shape.npz", **shape)
    return {"missing": folder / "missing.npz", "corrupt": folder / "corrupt.npz", "nan": folder / "nan.npz", "shape": folder / "shape.npz"}


@pytest.mark.parametrize("kind", ["missing", "corrupt", "nan", "shape"])
def test_a_bad_clip_exits_2_naming_it_and_leaves_no_run_folder(walk_clip, tmp_path: Path, capsys, kind: str) -> None:
    clip = _bad_clips(walk_clip, tmp_path)[kind]
    out = tmp_path / "run"
    assert train.main(["--clip", str(clip), "--out", str(out), "--timesteps", "64", "--no-progress-bar"]) == 2
    assert clip.name in capsys.readouterr().err
    assert not out.exists()
    out.mkdir()  # a folder that was there before is left as it was
    (out / "notes.txt").write_text("mine")
    assert train.main(["--clip", str(clip), "--out", str(out), "--timesteps", "64", "--no-progress-bar"]) == 2
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


@pytest.mark.slow
def test_the_same_seed_gives_the_same_weights_to_the_bit(walk_clip, tmp_path: Path) -> None:
    """Two trainings on the default collection path (workers acting, 2 processes) with one seed: the
    same weights after 2 updates; another seed: other weights."""
    import torch
    from stable_baselines3 import PPO

    from cosmo.data.clip import save_clip

    clip = save_clip(tmp_path / "walk.npz", walk_clip)
    small = ["--timesteps", "256", "--envs", "4", "--workers", "2", "--ppo.n-steps", "32", "--ppo.batch-size", "64", "--ppo.n-epochs", "2",
             "--ppo.policy-layers", "32", "--ppo.value-layers", "32", "--eval-every", "10000", "--checkpoint-every", "10000",
             "--no-progress-bar", "--no-tensorboard"]
    weights = {}
    for name, seed in (("a", 3), ("b", 3), ("c", 4)):
        assert train.main(["--clip", str(clip), "--out", str(tmp_path / name), "--seed", str(seed), *small]) == 0
        weights[name] = PPO.load(str(RunFolder(tmp_path / name).final_model), device="cpu").policy.state_dict()
    assert all(torch.equal(weights["a"][k], weights["b"][k]) for k in weights["a"])
    assert not all(torch.equal(weights["a"][k], weights["c"][k]) for k in weights["a"])


@pytest.mark.slow
def test_python_m_imitation_train_trains_and_says_so(walk_clip, tmp_path: Path) -> None:
    from cosmo.data.clip import save_clip

    clip = save_clip(tmp_path / "walk.npz", walk_clip)
    proc = subprocess.run([sys.executable, "-m", "imitation.train", "--clip", str(clip), "--out", str(tmp_path / "run"), "--timesteps", "128",
                           "--envs", "1", "--ppo.n-steps", "64", "--ppo.batch-size", "64", "--ppo.policy-layers", "32",
                           "--ppo.value-layers", "32", "--eval-every", "64", "--no-progress-bar", "--no-tensorboard"],
                          cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert re.search(r"^trained 128 samples in [\d.]+ s \(\d+ samples/s\); run: .*run$", proc.stdout, re.M)
    assert RunFolder(tmp_path / "run").final_model.is_file()


def _fault_run(walk_clip, folder: Path) -> list[str]:
    from cosmo.data.clip import save_clip

    clip = save_clip(folder / "walk.npz", walk_clip)
    return ["--clip", str(clip), "--out", str(folder / "run"), "--envs", "2", "--workers", "2", "--seed", "1", "--eval-every", "100000",
            "--checkpoint-every", "256", "--no-progress-bar", "--no-tensorboard", *SMALL]


@pytest.mark.slow
def test_a_truncated_newest_checkpoint_is_skipped_for_the_one_before(walk_clip, tmp_path: Path, capsys) -> None:
    argv = _fault_run(walk_clip, tmp_path)
    assert train.main([*argv, "--timesteps", "512"]) == 0
    run = RunFolder(tmp_path / "run")
    (run.checkpoints / "rl_model_512_steps.zip").write_bytes(run.checkpoint_files(512)[0].read_bytes()[:2000])  # cut short by a crash
    assert run.latest_checkpoint()[2] == 256
    assert "checkpoint at 512 samples is unreadable" in capsys.readouterr().err
    assert train.main([*argv, "--timesteps", "768", "--resume"]) == 0
    assert run.latest_checkpoint()[2] == 768 and trained_samples(run.final_model) == 768
    assert not list(run.checkpoints.glob(".partial_*"))  # written beside their names, then renamed


@pytest.mark.slow
def test_a_training_killed_with_sigkill_resumes_with_the_same_command(walk_clip, tmp_path: Path) -> None:
    import signal
    import time

    argv = [sys.executable, "-m", "imitation.train", *_fault_run(walk_clip, tmp_path), "--timesteps", "4096"]
    run = RunFolder(tmp_path / "run")
    proc = subprocess.Popen(argv, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 240
        while not run.checkpoint_steps() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.2)
        assert run.checkpoint_steps() and proc.poll() is None, "no checkpoint before the kill"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the learner and its workers, mid-run
        proc.wait()
    assert not run.final_model.exists()  # killed before it finished
    done = subprocess.run([*argv, "--resume"], cwd=REPO, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert trained_samples(run.final_model) == 4096 and run.latest_checkpoint()[2] == 4096
