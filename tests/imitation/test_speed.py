"""Real clips played faster or slower (imitation.library.time_scaled, with_speeds)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from cosmo.data.clip import Clip
from imitation import train
from imitation.config import TrainConfig
from imitation.errors import ImitationConfigError, ImitationError
from imitation.library import load_library, speed_name, time_scaled, with_content_speeds, with_speeds
from imitation.recipe import PREDATED, RecipeConfig, phase_config
from imitation.run_folder import RunFolder, read_run_config


def _root_speed_m_s(clip: Clip) -> float:
    return float(np.linalg.norm(np.diff(clip.positions[:, 0, :2], axis=0), axis=1).mean() * clip.fps)


def test_a_faster_clip_covers_the_same_path_in_less_time(walk_raw_clip: Clip) -> None:
    fast = time_scaled(walk_raw_clip, 1.25)
    n = walk_raw_clip.n_frames
    assert fast.n_frames == int((n - 1) / 1.25) + 1 and fast.fps == walk_raw_clip.fps
    # every fourth frame of the 1.25x clip is every fifth of the source, exactly
    np.testing.assert_allclose(fast.positions[::4], walk_raw_clip.positions[: 5 * len(fast.positions[::4]) : 5], atol=1e-6)
    # in between, a blend of the two source frames around it: frame 1 is source 1.25
    np.testing.assert_allclose(fast.positions[1], 0.75 * walk_raw_clip.positions[1] + 0.25 * walk_raw_clip.positions[2], atol=1e-6)
    assert _root_speed_m_s(fast) == pytest.approx(1.25 * _root_speed_m_s(walk_raw_clip), rel=0.02)
    # the contacts follow the nearer source frame
    np.testing.assert_array_equal(fast.contacts[::4], walk_raw_clip.contacts[: 5 * len(fast.contacts[::4]) : 5])
    assert fast.meta["speed_factor"] == 1.25 and fast.qpos is None


def test_slowing_down_what_was_sped_up_returns_the_clip_on_the_shared_frames(walk_raw_clip: Clip) -> None:
    back = time_scaled(time_scaled(walk_raw_clip, 2.0), 0.5)
    assert back.meta["speed_factor"] == 1.0
    np.testing.assert_allclose(back.positions[::2], walk_raw_clip.positions[: 2 * len(back.positions[::2]) : 2], atol=1e-6)


def test_with_speeds_names_each_copy_by_its_factor(walk_raw_clip: Clip) -> None:
    short = Clip(positions=walk_raw_clip.positions[:40], fps=walk_raw_clip.fps, method="mocap", meta={})
    out = with_speeds([("walk", short), ("other", short)], (1.2, 0.8))
    assert [n for n, _ in out] == ["walk", "other", "walk_x1.2", "other_x1.2", "walk_x0.8", "other_x0.8"]
    assert speed_name("walk", 1.15) == "walk_x1.15"
    assert with_speeds([("walk", short)], ()) == [("walk", short)]


def test_content_speeds_copy_only_the_clips_of_that_content(walk_raw_clip: Clip) -> None:
    walk = Clip(positions=walk_raw_clip.positions[:40], fps=walk_raw_clip.fps, method="mocap", meta={"content": "walk"})
    run = Clip(positions=walk_raw_clip.positions[:40], fps=walk_raw_clip.fps, method="mocap", meta={"content": "run"})
    out = with_content_speeds(with_speeds([("w", walk), ("r", run)], (1.1,)), {"run": (1.2, 1.3)})
    assert [n for n, _ in out] == ["w", "r", "w_x1.1", "r_x1.1", "r_x1.2", "r_x1.3"]
    assert out[-1][1].n_frames == int(39 / 1.3) + 1 and out[-1][1].meta["content"] == "run"
    with pytest.raises(ImitationError, match=r"no clip has; the clips' contents are \['run', 'walk'\]"):
        with_content_speeds([("w", walk), ("r", run)], {"jog": (1.2,)})
    with pytest.raises(ImitationError, match="already there"):  # the copy --speeds made
        with_content_speeds(with_speeds([("r", run)], (1.2,)), {"run": (1.2,)})


@pytest.mark.parametrize("given", [("run",), ("run=fast",), ("=1.2",), ("run=1.2", "run=1.2")])
def test_a_content_speed_that_is_not_content_equals_factor_is_refused(given: tuple[str, ...]) -> None:
    with pytest.raises(ImitationConfigError, match="content speed"):
        TrainConfig(clips=(Path("data.npz"),), content_speeds=given)


def test_content_speeds_must_differ_from_the_speeds_and_need_clips() -> None:
    assert TrainConfig(clips=(Path("d.npz"),), speeds=(1.1,), content_speeds=("run=1.2", "run=1.3", "walk=0.8")).speeds_by_content() == {
        "run": (1.2, 1.3), "walk": (0.8,)}
    for given in [("run=1.1",), ("run=1",), ("run=-2",)]:
        with pytest.raises(ImitationConfigError, match="content speeds must be"):
            TrainConfig(clips=(Path("d.npz"),), speeds=(1.1,), content_speeds=given)
    with pytest.raises(ImitationConfigError, match="give --clips"):
        TrainConfig(clip=Path("c.npz"), content_speeds=("run=1.2",))


@pytest.mark.parametrize("speed", [0.0, -1.0, float("nan"), float("inf")])
def test_a_speed_factor_that_is_not_a_positive_number_is_refused(walk_raw_clip: Clip, speed: float) -> None:
    with pytest.raises(ImitationError, match="speed factor"):
        time_scaled(walk_raw_clip, speed)


def test_repeated_factors_or_factor_one_and_too_short_results_are_refused(walk_raw_clip: Clip) -> None:
    two = Clip(positions=walk_raw_clip.positions[:2], fps=walk_raw_clip.fps, method="mocap", meta={})
    with pytest.raises(ImitationError, match="at least 2"):
        time_scaled(two, 1.5)
    for speeds in [(1.2, 1.2), (1.0,)]:
        with pytest.raises(ImitationError, match="must differ"):
            with_speeds([("walk", two)], speeds)


@pytest.mark.slow
def test_a_run_trains_on_its_clips_and_their_faster_copies(small_dataset_path: Path, tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert train.main(["--clips", str(small_dataset_path), "--content", "walk", "--style", "normal", "--speeds", "1.2",
                       "--out", str(out), "--timesteps", "128", "--envs", "2", "--eval-every", "128", "--no-progress-bar"]) == 0
    config, info = read_run_config(RunFolder(out))
    assert config.speeds == (1.2,)
    originals = [n for n in info["names"] if "_x" not in n]
    assert info["names"] == [*originals, *(speed_name(n, 1.2) for n in originals)] and originals
    library = dict(load_library(RunFolder(out).library))
    for name in originals:  # each copy is its clip at 1.2x: 1/1.2 the frames, retargeted like the others
        assert library[speed_name(name, 1.2)].n_frames == int((library[name].n_frames - 1) / 1.2) + 1
    # a fine-tune from it on the same clips at 1.3x takes its retargeting of the clips they share (the
    # originals) and retargets only the new copies; from an init whose record names another
    # retargeting it takes none
    tune = ["--clips", str(small_dataset_path), "--content", "walk", "--style", "normal", "--speeds", "1.3", "--init", str(out),
            "--timesteps", "128", "--envs", "2", "--eval-every", "128", "--no-progress-bar"]
    assert train.main([*tune, "--out", str(tmp_path / "tuned")]) == 0
    _, tuned = read_run_config(RunFolder(tmp_path / "tuned"))
    assert tuned["retargeted_by_init"] == len(originals) and tuned["n_clips"] == 2 * len(originals)
    tuned_library = dict(load_library(RunFolder(tmp_path / "tuned").library))
    for name in originals:
        np.testing.assert_array_equal(tuned_library[name].qpos, library[name].qpos)
    record = json.loads(RunFolder(out).config_json.read_text())
    record["clip"]["retarget_recipe"] = "another"
    RunFolder(out).config_json.write_text(json.dumps(record))
    assert train.main([*tune, "--out", str(tmp_path / "tuned_anew")]) == 0
    assert read_run_config(RunFolder(tmp_path / "tuned_anew"))[1]["retargeted_by_init"] == 0


@pytest.mark.parametrize(
    ("fields", "needle"),
    [({"speeds": (1.0,)}, "other than 1"), ({"speeds": (1.2, 1.2)}, "distinct"), ({"speeds": (-0.5,)}, "> 0"),
     ({"speeds": (1.2,), "clips": ()}, "give --clips")],
)
def test_bad_speed_settings_are_named(small_dataset_path: Path, fields: dict, needle: str) -> None:
    with pytest.raises(ImitationConfigError, match=needle):
        TrainConfig(**{"clips": (small_dataset_path,), **fields})


def test_the_recipe_gives_its_speeds_to_both_phases_and_an_older_record_reads_as_none(small_dataset_path: Path, tmp_path: Path) -> None:
    for phase in ("base", "mirror"):
        config, _ = phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path, speeds=(1.15,)), phase)
        assert config.speeds == (1.15,)
        plain, _ = phase_config(RecipeConfig(data=small_dataset_path, out=tmp_path), phase)
        assert plain.speeds == ()
    assert PREDATED["speeds"] == []
