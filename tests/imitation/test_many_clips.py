"""One policy, many clips: the clip library, the multi-clip env contract, training, fine-tuning, resume."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env

from cosmo.data.clip import Clip, save_clip
from imitation import train
from imitation.callbacks import read_curve
from imitation.config import EnvConfig, EvalConfig, PPOConfig
from imitation.env import TrackingEnv
from imitation.errors import ClipTooShortError, ImitationConfigError, ImitationError
from imitation.evaluate import evaluate
from imitation.library import ClipFilter, ClipSelectionError, gather_clips, load_library, retarget_all, save_library
from imitation.run_folder import RunFolder, read_run_config, trained_samples

SMALL = ["--ppo.n-steps", "128", "--ppo.batch-size", "64", "--ppo.n-epochs", "2",
         "--ppo.policy-layers", "64", "64", "--ppo.value-layers", "64", "64"]


@pytest.fixture(scope="module")
def three(small_dataset_path: Path) -> list[tuple[str, Clip]]:
    """Three real walks of D_T (normal style), retargeted, shortened to 60 frames."""
    clips = gather_clips([small_dataset_path], ClipFilter(content=("walk",), style=("normal",), split="train"))[:3]
    short = [(n, Clip(c.positions[:60], c.fps, c.method, c.meta, contacts=c.contacts[:60])) for n, c in clips]
    return retarget_all(short, workers=1)


@pytest.fixture(scope="module")
def library(three, tmp_path_factory) -> Path:
    return save_library(tmp_path_factory.mktemp("lib") / "library.npz", three)


@pytest.mark.slow
def test_library_round_trip(three, library) -> None:
    back = load_library(library)
    assert [n for n, _ in back] == [n for n, _ in three]
    for (_, a), (_, b) in zip(three, back):
        np.testing.assert_array_equal(a.qpos, b.qpos)
        np.testing.assert_array_equal(a.positions, b.positions)


@pytest.mark.parametrize(
    ("selection", "needle"),
    [(ClipFilter(content=("moonwalk",)), "unknown content.*walk"),
     (ClipFilter(style=("robotic",)), "unknown style.*normal")],
)
def test_bad_filters_are_named(small_dataset_path: Path, selection: ClipFilter, needle: str) -> None:
    with pytest.raises(ClipSelectionError, match=needle):
        gather_clips([small_dataset_path], selection)


@pytest.mark.slow
def test_a_filter_that_selects_nothing_is_named(bandai_dir: Path, tmp_path: Path) -> None:
    from cosmo.data.build import BuildOptions, build_dataset

    files = sorted(bandai_dir.glob("dataset-2_walk_normal_00[12].bvh"))  # a group of 2: no held-out take
    two = build_dataset(files, BuildOptions(progress=False, workers=1)).save(tmp_path / "two.npz")
    with pytest.raises(ClipSelectionError, match="no clip has content.*split 'ref'"):
        gather_clips([two], ClipFilter(split="ref"))
    with pytest.raises(FileNotFoundError, match="not found"):
        gather_clips([tmp_path / "missing.npz"])


def test_clip_shorter_than_the_look_ahead_is_named(three) -> None:
    name, clip = three[0]
    tiny = Clip(clip.positions[:4], clip.fps, clip.method, clip.meta, qpos=clip.qpos[:4], qvel=clip.qvel[:4])
    with pytest.raises(ClipTooShortError, match="tiny"):
        TrackingEnv(clips=[three[1][1], tiny], clip_names=[three[1][0], "tiny"])


@pytest.mark.slow
def test_multi_clip_env_contract(library) -> None:
    env = TrackingEnv(clip_path=library)
    check_env(env, warn=True)
    gym_check_env(TrackingEnv(clip_path=library), skip_render_check=True)
    assert len(env.references) == 3


def _trajectory(library: Path, seed: int) -> tuple[list[str], np.ndarray]:
    env = TrackingEnv(clip_path=library)
    env.action_space.seed(seed)
    obs, info = env.reset(seed=seed)
    names, out = [info["clip"]], [obs]
    for _ in range(80):
        obs, _, terminated, truncated, info = env.step(env.action_space.sample())
        out.append(obs)
        if terminated or truncated:
            obs, info = env.reset()
            names.append(info["clip"])
    return names, np.asarray(out)


@pytest.mark.slow
def test_same_seed_same_trajectory(library) -> None:
    a, b, c = _trajectory(library, 3), _trajectory(library, 3), _trajectory(library, 4)
    assert a[0] == b[0]
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[1], c[1])


@pytest.mark.slow
def test_clip_sampling_covers_every_clip(library) -> None:
    env = TrackingEnv(clip_path=library)
    env.reset(seed=0)
    seen = [env.reset()[1]["clip"] for _ in range(60)]
    assert set(seen) == set(env.clip_names)
    p = env.clip_probabilities()
    np.testing.assert_allclose(p, env._starts / env._starts.sum())
    # prioritised: a clip that always fails is drawn more often
    hard = TrackingEnv(clip_path=library, config=EnvConfig(clip_sampling="failure"))
    hard.reset(seed=0, options={"clip": 1})
    for _ in range(30):
        hard._record_outcome(failed=True)
    assert np.argmax(hard.clip_probabilities()) == 1
    # without random starts (evaluation) the clips come in turn
    fixed = TrackingEnv(clip_path=library, config=EnvConfig(random_start=False))
    order = [fixed.reset()[1]["clip"] for _ in range(6)]
    assert order[:3] != order[1:4] and sorted(order[:3]) == sorted(fixed.clip_names) and order[:3] == order[3:]


@pytest.mark.slow
def test_start_sampling_by_failure_practises_where_the_policy_falls(library) -> None:
    """EnvConfig.start_sampling "failure": a start bin whose episodes terminate early within the
    horizon is drawn more often; an episode that lasts beyond the horizon, or a bin never failed, is
    drawn by its frames (failure_floor); every bin stays drawable; "uniform" draws ignore failures."""
    config = EnvConfig(start_sampling="failure", start_bin_frames=10, start_horizon_frames=15)
    env = TrackingEnv(clip_path=library, config=config)
    env.reset(seed=0, options={"clip": 0})
    n = int(env._starts[0])
    p0 = env.start_probabilities(0)
    bins = -(-n // 10)
    assert p0.shape == (bins,) and p0.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(p0, np.minimum(10, n - 10 * np.arange(bins)) / n)  # no failures yet: by frames
    for _ in range(20):  # episodes started in bin 1 that fall 5 frames in
        env.reset(options={"clip": 0, "start_frame": 15})
        env.frame = 20
        env._record_outcome(failed=True)
    env.reset(options={"clip": 0, "start_frame": 25})  # one that falls after the horizon: bin 2 no failure
    env.frame = 25 + 16
    env._record_outcome(failed=True)
    p = env.start_probabilities(0)
    assert np.argmax(p) == 1 and p[1] > 3 * p0[1] and p[2] == pytest.approx(p[0]) and p.min() > 0
    starts = []
    for _ in range(300):  # resets alone: no outcome recorded meanwhile
        env.reset(options={"clip": 0})
        starts.append(env.start_frame)
    starts = np.array(starts)
    assert np.mean((starts >= 10) & (starts < 20)) > 0.4 and set(starts // 10) == set(range(bins))
    assert starts.max() < n
    with pytest.raises(ImitationConfigError, match="start_sampling must be 'uniform' or 'failure', got 'worst'"):
        EnvConfig(start_sampling="worst")
    with pytest.raises(ImitationConfigError, match="start_bin_frames and start_horizon_frames must be >= 1"):
        EnvConfig(start_bin_frames=0)


@pytest.mark.slow
def test_a_workers_envs_pool_their_failure_rates(library) -> None:
    """EnvConfig.failure_stats "worker": the batch of one worker keeps one table, so a fall seen by
    one environment raises the clip's and the start bin's draw probability in all of them; "env"
    keeps them apart; the unbatched step, which could not pool them, refuses "worker" by name."""
    from imitation.config import TrainConfig
    from imitation.tracking_vec_env import TrackingVecEnv

    def batch(stats: str) -> list[TrackingEnv]:
        config = EnvConfig(clip_sampling="failure", start_sampling="failure", start_bin_frames=10, failure_stats=stats)
        vec = TrackingVecEnv([train.make_env_fn(library, config, monitor=False) for _ in range(3)])
        return vec.tracking_envs

    for stats in ("worker", "env"):
        envs = batch(stats)
        before_clip, before_start = envs[2].clip_probabilities(), envs[2].start_probabilities(1)
        first = envs[0]
        first.reset(options={"clip": 1, "start_frame": 12})
        first.frame = 12 + 5
        for _ in range(5):
            first._record_outcome(failed=True)
        after_clip, after_start = envs[2].clip_probabilities(), envs[2].start_probabilities(1)
        if stats == "worker":  # seen by env 0, drawn by env 2: the clip and the bin of the falls more often
            assert after_clip[1] > 1.5 * before_clip[1] and after_start[1] > 2 * before_start[1]
        else:
            np.testing.assert_array_equal(after_clip, before_clip)
            np.testing.assert_array_equal(after_start, before_start)
        assert first.clip_probabilities()[1] > 1.5 * before_clip[1]  # its own table moves either way
    with pytest.raises(ImitationConfigError, match="failure_stats must be 'env' or 'worker', got 'global'"):
        EnvConfig(failure_stats="global")
    with pytest.raises(ImitationConfigError, match="normalize_rewards is not supported with envs > 1"):
        TrainConfig(clips=(library,), envs=2, ppo=PPOConfig(normalize_rewards=True))


@pytest.mark.slow
def test_train_on_three_clips_evaluate_resume_and_fine_tune(small_dataset_path: Path, three, tmp_path: Path) -> None:
    out = tmp_path / "tracker"
    argv = ["--clips", str(small_dataset_path), "--content", "walk", "--style", "normal", "--split", "train",
            "--out", str(out), "--timesteps", "256", "--envs", "1", "--eval-every", "256", "--eval-clips", "3",
            "--checkpoint-every", "256", "--no-progress-bar", "--no-tensorboard", *SMALL]
    assert train.main(argv) == 0
    run = RunFolder(out)
    config, info = read_run_config(run)
    assert info["n_clips"] >= 3 and len(info["eval_names"]) == 3 and run.library.is_file()
    # the same command with --resume appended continues the run; a changed value is refused by name
    assert train.main([*argv, "--timesteps", "512", "--resume"]) == 0
    assert run.latest_checkpoint()[2] == 512
    with pytest.raises(ImitationConfigError, match="seed: saved 0, given 5"):
        train.train(*train.parse_args([*argv, "--seed", "5", "--resume"]))
    # evaluate on any clip file, retargeted or not
    name, clip = three[0]
    one = save_clip(tmp_path / "one.npz", clip)
    result = evaluate(out, EvalConfig(clip=one, episodes=1))
    assert result["summary"]["episodes"] == 1 and 0 < result["summary"]["normalized_length"] <= 1
    many = evaluate(out, EvalConfig(episodes=1))
    assert many["summary"]["episodes"] == info["n_clips"] and set(many["per_clip"]) == set(info["names"])
    # ship it: no clips, no checkpoints, no optimizer moments; evaluation of any clip still works
    from imitation.export import export_policy

    shipped = export_policy(out, tmp_path / "shipped")
    assert sorted(p.name for p in shipped.iterdir()) == ["config.json", "final_model.zip", "learning_curve.csv",
                                                          "learning_curve.png", "lineage.json", "vecnormalize.pkl"]
    assert shipped.joinpath("final_model.zip").stat().st_size < run.final_model.stat().st_size
    again = evaluate(shipped, EvalConfig(clip=one, episodes=1))
    assert again["summary"]["normalized_return"] == pytest.approx(result["summary"]["normalized_return"])
    # fine-tune from it: weights and normalisation come along, its settings are the defaults
    tuned = tmp_path / "tuned"
    assert train.main(["--clip", str(one), "--init", str(out), "--out", str(tuned), "--timesteps", "128",
                       "--envs", "1", "--eval-every", "128", "--no-progress-bar", "--no-tensorboard"]) == 0
    tuned_config, _ = read_run_config(RunFolder(tuned))
    assert tuned_config.ppo.policy_layers == (64, 64) and tuned_config.init == out.resolve()
    # its first evaluation is of the init itself, before any update, so its best/ is never worse than the init
    first, *later = read_curve(tuned / "learning_curve.csv")
    assert first["samples"] == 0 and later and later[0]["samples"] > 0
    assert first["eval_normalized_return"] == pytest.approx(result["summary"]["normalized_return"], rel=1e-4)  # (float32 rewards)
    best = evaluate(tuned, EvalConfig(clip=one, episodes=1, model="best"))
    assert best["summary"]["normalized_return"] == pytest.approx(max(r["eval_normalized_return"] for r in (first, *later)), rel=1e-4)
    # exported, the fine-tune carries its whole history: the init's samples and curve, then its own
    exported = export_policy(tuned, tmp_path / "tuned_export")
    assert trained_samples(exported / "final_model.zip") == trained_samples(run.final_model) + trained_samples(tuned / "final_model.zip")
    assert len(read_curve(exported / "learning_curve.csv")) == len(read_curve(run.learning_curve)) + len(read_curve(tuned / "learning_curve.csv"))
    # WiSE-FT: the ends of the mix are the two policies themselves; only a policy's own fine-tune mixes
    from imitation.interpolate import interpolate_policies

    tuned_result = evaluate(tuned, EvalConfig(clip=one, episodes=1))
    for alpha, expected in ((0.0, result), (1.0, tuned_result)):
        mixed = interpolate_policies(out, tuned, alpha, tmp_path / f"mixed{alpha:g}")
        got = evaluate(mixed, EvalConfig(clip=one, episodes=1))
        assert got["summary"]["normalized_return"] == pytest.approx(expected["summary"]["normalized_return"])
    assert read_run_config(RunFolder(mixed))[1]["init_model_sha256"] and "interpolation" in json.loads((mixed / "config.json").read_text())
    assert trained_samples(mixed / "final_model.zip") == trained_samples(run.final_model) + trained_samples(tuned / "final_model.zip")
    assert len(read_curve(mixed / "learning_curve.csv")) == len(read_curve(run.learning_curve)) + len(read_curve(tuned / "learning_curve.csv"))
    with pytest.raises(ImitationError, match="was not fine-tuned from"):
        interpolate_policies(tuned, out, 0.5, tmp_path / "wrong_way")
    with pytest.raises(ImitationError, match=r"alpha must be in \[0, 1\]"):
        interpolate_policies(out, tuned, 1.5, tmp_path / "bad_alpha")
    assert not (tmp_path / "wrong_way").exists() and not (tmp_path / "bad_alpha").exists()


@pytest.mark.slow
def test_worker_vec_env_steps_like_a_dummy_vec_env(library) -> None:
    """Several envs per worker process give the very same transitions as in-process envs."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from imitation.train import make_env_fn
    from imitation.vec_env import WorkerVecEnv

    fns = [make_env_fn(library, EnvConfig()) for _ in range(5)]  # Monitor-wrapped in this process, bare in the workers
    bare = [make_env_fn(library, EnvConfig(), monitor=False) for _ in range(5)]
    rng = np.random.default_rng(0)
    actions = (0.5 * rng.standard_normal((60, 5, 48))).clip(-1, 1).astype(np.float32)
    runs = []
    for venv in (DummyVecEnv(fns), WorkerVecEnv(bare, workers=2)):
        venv.seed(7)
        out = [venv.reset()]
        ends = []
        for a in actions:
            obs, rew, done, infos = venv.step(a)
            out.append(np.concatenate([obs.ravel(), rew, done.astype(np.float32)]))
            ends += [(i["terminal_observation"], i["TimeLimit.truncated"], i["tracking"]["normalized_return"]) for i in infos if "terminal_observation" in i]
        runs.append((out, ends, venv.get_attr("clip_index"), venv.env_method("clip_probabilities", indices=[4])))
        venv.close()
    (a, a_ends, ai, ap), (b, b_ends, bi, bp) = runs
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert len(a_ends) == len(b_ends) > 0  # episodes ended and reset inside the workers
    for (obs_a, trunc_a, ret_a), (obs_b, trunc_b, ret_b) in zip(a_ends, b_ends):
        np.testing.assert_array_equal(obs_a, obs_b)
        assert trunc_a == trunc_b and ret_a == pytest.approx(ret_b, rel=1e-12)  # the batch sums in another order
    assert ai == bi and len(ai) == 5
    np.testing.assert_array_equal(ap[0], bp[0])


@pytest.mark.slow
def test_envs_made_from_one_library_share_its_references_read_only(tmp_path: Path, walk_clip) -> None:
    """One copy per process, not per env (0.6 GB per env for the mirror fine-tune's library)."""
    path = save_library(tmp_path / "library.npz", [("a", walk_clip), ("b", walk_clip)])
    first, second = TrackingEnv(clip_path=path), TrackingEnv(clip_path=path)
    assert first.references[1] is second.references[1]
    with pytest.raises(ValueError, match="read-only"):
        first.references[0].pos_w[0] = 0.0
    first.reset(seed=1)
    first.step(np.zeros(48, dtype=np.float32))  # the env itself never writes into them
    save_library(path, [("a", walk_clip)])  # a rewritten file is read again
    assert len(TrackingEnv(clip_path=path).references) == 1
