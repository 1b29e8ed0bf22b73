"""The shipped general tracker (models/tracker): a test of the policy in the repository, not of a fresh one."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from stable_baselines3 import PPO

from imitation.config import EvalConfig
from imitation.env import TrackingEnv
from imitation.evaluate import evaluate, load_obs_normalizer
from imitation.library import ClipFilter, gather_clips
from imitation.run_folder import RunFolder, read_run_config

TRACKER = Path(__file__).resolve().parents[2] / "models" / "tracker"
#: Held-out (D_R) walks of the Bandai set, never trained on.
HELD_OUT = ("dataset-2_walk_normal_004", "dataset-2_walk_elderly_003")


def test_the_shipped_tracker_is_small_and_complete() -> None:
    run = RunFolder(TRACKER)
    files = {p.name for p in TRACKER.iterdir()}
    assert {"config.json", "final_model.zip", "vecnormalize.pkl", "learning_curve.csv", "learning_curve.png"} <= files
    assert sum(p.stat().st_size for p in TRACKER.iterdir()) < 10 * 2**20
    config, info = read_run_config(run)
    assert info["n_clips"] > 100 and info["filter"]["split"] in ("train", "fit")  # D_T only: D_R and CMU are its test clips
    assert (TRACKER / "lineage.json").is_file()


@pytest.mark.slow
@pytest.mark.parametrize("name", HELD_OUT)
def test_it_tracks_a_held_out_walk_for_60_frames(bandai_dataset_path: Path, name: str) -> None:
    (clip_name, clip), = [(n, c) for n, c in gather_clips([bandai_dataset_path], ClipFilter(content=("walk",), split="ref")) if n == name]
    assert clip.meta["split"] == "ref"
    config, _ = read_run_config(RunFolder(TRACKER))
    env = TrackingEnv(clip=clip, config=dataclasses.replace(config.env, random_start=False))
    model = PPO.load(str(TRACKER / "final_model.zip"), device="cpu")
    stats = load_obs_normalizer(TRACKER / "vecnormalize.pkl")
    obs, _ = env.reset(seed=0)
    rewards = []
    for _ in range(60):
        action, _ = model.predict(stats.normalize_obs(obs[None]), deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action[0])
        rewards.append(reward)
        assert not terminated, f"{clip_name}: early termination at frame {info['frame']}"
    assert np.mean(rewards) > 0.5


@pytest.mark.slow
def test_evaluate_any_clip_with_the_tracker(bandai_dataset_path: Path, tmp_path: Path) -> None:
    from cosmo.data.clip import save_clip

    (_, clip), = [(n, c) for n, c in gather_clips([bandai_dataset_path], ClipFilter(content=("walk",), split="ref")) if n == HELD_OUT[0]]
    path = save_clip(tmp_path / "walk.npz", clip)  # no qpos: evaluate retargets it
    result = evaluate(TRACKER, EvalConfig(clip=path, episodes=1, json=tmp_path / "out.json"))
    assert result["summary"]["normalized_length"] > 0.3 and (tmp_path / "out.json").is_file()


def test_fine_tuning_from_it_without_a_wall_clock_limit_decays_over_the_samples(tmp_path: Path) -> None:
    """The shipped tracker was trained on the 'linear-wall' schedule (the recipe's 2-h cap); a fine-tune
    from it (`--init models/tracker`, item 4 and the demo) has no --max-wall-s, so it inherits the same
    law over its samples ('linear'), with the tracker's other PPO settings; a given schedule or limit wins."""
    from imitation.config import TrainConfig
    from imitation.train import with_init_defaults

    config, _ = read_run_config(RunFolder(TRACKER))
    assert config.ppo.learning_rate_schedule == "linear-wall"
    clip = tmp_path / "clip.npz"
    tuned = with_init_defaults(TrainConfig(clip=clip, out=tmp_path / "run", init=TRACKER), {})
    assert tuned.ppo.learning_rate_schedule == "linear" and tuned.max_wall_s is None
    assert dataclasses.replace(tuned.ppo, learning_rate_schedule="linear-wall") == config.ppo
    capped = with_init_defaults(TrainConfig(clip=clip, out=tmp_path / "run", init=TRACKER, max_wall_s=60.0), {})
    assert capped.ppo.learning_rate_schedule == "linear-wall"
    given = {"ppo": {"learning_rate_schedule": "constant"}}
    assert with_init_defaults(TrainConfig(clip=clip, out=tmp_path / "run", init=TRACKER), given).ppo.learning_rate_schedule == "constant"


@pytest.mark.slow
def test_a_continuation_from_the_committed_files_first_evaluates_the_committed_tracker_exactly(bandai_dataset_path: Path, tmp_path: Path) -> None:
    """`imitation.train --init models/tracker` continues the committed tracker: its first evaluation, before
    any update, is of the committed weights with the committed normalisation, frozen until then (not
    even the first reset's observations in it), so it scores what `imitation.evaluate` of the committed
    files scores; after it the normalisation learns again."""
    import pickle

    from cosmo.data.clip import save_clip
    from imitation import train
    from imitation.callbacks import read_curve

    (_, clip), = [(n, c) for n, c in gather_clips([bandai_dataset_path], ClipFilter(content=("walk",), split="ref")) if n == HELD_OUT[1]]
    path = save_clip(tmp_path / "walk.npz", clip)
    out = tmp_path / "continued"
    assert train.main(["--clip", str(path), "--init", str(TRACKER), "--out", str(out), "--timesteps", "128", "--envs", "1",
                       "--eval-every", "1000000", "--checkpoint-every", "1000000", "--no-progress-bar", "--no-tensorboard"]) == 0
    first, *_ = read_curve(out / "learning_curve.csv")
    assert first["samples"] == 0
    committed = evaluate(TRACKER, EvalConfig(clip=out / "clip.npz", episodes=1))["summary"]["normalized_return"]
    assert first["eval_normalized_return"] == pytest.approx(committed, abs=1e-6)  # (Monitor rounds episode returns to 1e-6)
    # what was evaluated (best/, saved at that evaluation) is the committed policy and normalisation, to the bit
    with open(TRACKER / "vecnormalize.pkl", "rb") as f, open(out / "best" / "vecnormalize.pkl", "rb") as g, open(out / "vecnormalize.pkl", "rb") as h:
        shipped, evaluated, final = pickle.load(f).obs_rms, pickle.load(g).obs_rms, pickle.load(h).obs_rms
    assert evaluated.count == shipped.count and np.array_equal(evaluated.mean, shipped.mean) and np.array_equal(evaluated.var, shipped.var)
    assert final.count == shipped.count + 128  # thawed after it: the one rollout's observations, and not the reset's
    a = PPO.load(str(TRACKER / "final_model.zip"), device="cpu").policy.state_dict()
    b = PPO.load(str(out / "best" / "best_model.zip"), device="cpu").policy.state_dict()
    assert a.keys() == b.keys() and all(np.array_equal(a[k].numpy(), b[k].numpy()) for k in a)


#: Held-out (D_R) clips of three contents the shipped tracker performs whole from frame 0 (benchmarks/results/tracker.md).
WHOLE = {"walk": "dataset-2_walk_normal_007", "run": "dataset-2_run_elderly_004", "wave-both-hands": "dataset-2_wave-both-hands_normal_002"}


@pytest.mark.slow
@pytest.mark.parametrize("content", list(WHOLE))
def test_it_performs_a_held_out_walk_run_and_gesture_whole_from_frame_0(bandai_dataset_path: Path, tmp_path: Path, content: str) -> None:
    from imitation.library import retarget_all, save_library

    (name, clip), = [(n, c) for n, c in gather_clips([bandai_dataset_path], ClipFilter(content=(content,), split="ref")) if n == WHOLE[content]]
    library = save_library(tmp_path / "clip.npz", retarget_all([(name, clip)], workers=1))
    result = evaluate(TRACKER, EvalConfig(clip=library, episodes=1))
    (episode,) = result["episodes"]
    assert episode["termination"] == "clip_end" and episode["success"], f"{name}: {episode['termination']}"
    assert result["summary"]["normalized_length"] == 1.0 and result["summary"]["normalized_return"] > 0.6
