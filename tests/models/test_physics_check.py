"""imitation.generate (the physics-checked generation): rejection sampling of each reference by a judge's verdict
(Composer.checked), with a judge whose rule the test sets, on the real bank and shipped weights."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import imitation.generate as checked_generation
from cosmo.generate import GenerateConfig, generate
from imitation.generate import CheckConfig, generate_checked
from imitation.judge import Verdict
from sim import humanoid
from sim.retarget import RetargetConfig
from sim.retarget.kinematics import rest_body_positions
from sim.retarget.statistics import PINNED_KEY, ClipStatistics, clip_statistics

START, END = "dataset-2_walk_normal_004:30", "dataset-2_walk_active_004:60"


class RuleJudge:
    """A judge whose verdict is rule(meta, until_frame) -> frames tracked; it records every call."""

    def __init__(self, candidates: int, rule):
        self.candidates, self.rule, self.calls, self.clips = candidates, rule, [], []

    def verdict(self, clip, until_frame=None) -> Verdict:
        self.calls.append(([(r["clip"], r["start_frame"]) for r in clip.meta["references"]], until_frame))
        self.clips.append(clip)
        tracked = min(self.rule(clip.meta, until_frame), until_frame)
        return Verdict(tracked, until_frame, "" if tracked >= until_frame else "distance", 0.5)


@pytest.fixture
def config(bandai_dataset_path: Path, models_dir: Path) -> GenerateConfig:
    return GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, seed=0)


def checked(monkeypatch, config: GenerateConfig, judge: RuleJudge, backtracks: int = 3):
    monkeypatch.setattr(checked_generation, "load_judge", lambda check: judge)
    return generate_checked(config, CheckConfig(tracker=Path("a-tracker"), candidates=judge.candidates, backtracks=backtracks))


def window(meta: dict, k: int) -> tuple[str, int]:
    return meta["references"][k]["clip"], meta["references"][k]["start_frame"]


@pytest.mark.slow
def test_a_plain_draw_that_passes_is_kept_as_it_was(monkeypatch, config: GenerateConfig) -> None:
    plain = generate(config)
    judge = RuleJudge(4, lambda meta, until: until)
    clip = checked(monkeypatch, config, judge)
    np.testing.assert_array_equal(clip.positions, plain.positions)
    np.testing.assert_array_equal(clip.contacts, plain.contacts)
    # the statistics pinned at the first verdict are the plain clip's own, so it retargets as it did
    own = clip_statistics(plain.positions.astype(np.float64), rest_body_positions(humanoid.load_model()), RetargetConfig())
    assert ClipStatistics.from_dict(clip.meta[PINNED_KEY]) == own
    record = clip.meta["physics_check"]
    assert record["passed"] and [r["draws"] for r in record["references"]] == [1, 1, 1]
    assert record["tracker"] == "a-tracker" and record["candidates"] == 4
    assert record["perturbed"] == {"rollouts": 0, "noise_radps": 0.02}
    seams = plain.meta["seams"]  # each reference checked to its own end, the last to the clip's end
    assert [until for _, until in judge.calls] == [seams[2] - 1, seams[4] - 1, plain.n_frames - 1]


@pytest.mark.slow
def test_a_failing_reference_is_drawn_again_until_one_passes(monkeypatch, config: GenerateConfig) -> None:
    plain = generate(config)
    first = window(plain.meta, 0)
    judge = RuleJudge(8, lambda meta, until: until if window(meta, 0) != first else 20)
    clip = checked(monkeypatch, config, judge)
    record = clip.meta["physics_check"]
    assert record["passed"] and window(clip.meta, 0) != first
    draws = record["references"][0]["draws"]
    assert draws >= 2 and record["references"][0]["frames_tracked"][0] == 20
    assert len(clip.positions) == plain.n_frames and clip.meta["physics_check"]["verdict"]["passed"]


@pytest.mark.slow
def test_when_no_draw_passes_the_furthest_is_kept_and_later_references_are_not_checked(monkeypatch, config: GenerateConfig) -> None:
    tracked = iter([25, 40, 31])
    judge = RuleJudge(3, lambda meta, until: next(tracked))
    clip = checked(monkeypatch, config, judge)
    record = clip.meta["physics_check"]
    assert not record["passed"] and len(record["references"]) == 1
    assert record["references"][0] == {"reference": 0, "until_frame": record["references"][0]["until_frame"], "draws": 3,
                                       "frames_tracked": [25, 40, 31], "passed": False}
    assert window(clip.meta, 0) == judge.calls[1][0][0]  # the second draw, which got furthest
    assert record["verdict"]["frames_tracked"] == 40


def test_bad_check_options_are_errors(config: GenerateConfig) -> None:
    with pytest.raises(ValueError, match="candidates"):
        CheckConfig(candidates=0)
    with pytest.raises(ValueError, match="physics check"):
        generate_checked(replace(config, method="vae"), CheckConfig())
    with pytest.raises(ValueError, match="--backtracks must be >= 0"):
        CheckConfig(backtracks=-1)
    with pytest.raises(ValueError, match="--perturbed-rollouts must be >= 0"):
        CheckConfig(perturbed_rollouts=-1)
    with pytest.raises(ValueError, match="--start-velocity-noise-radps must be > 0"):
        CheckConfig(perturbed_rollouts=2, start_velocity_noise_radps=0.0)


@pytest.mark.slow
def test_drawing_a_later_reference_again_leaves_an_accepted_one_where_it_was(monkeypatch, config: GenerateConfig) -> None:
    """The layout shares the path's slack among all the gaps, so a new window for R_2 (another distance)
    would move R_1 and the transition before it; the check keeps what it accepted (Plan.kept)."""
    asked = []  # per verdict: (until_frame, R_1's arc span and placement, R_2's window)

    def rule(meta: dict, until: int) -> int:
        asked.append((until, (meta["references"][0]["arc_m"], meta["references"][0]["placement"]), window(meta, 1)))
        return until if until == meta["seams"][2] - 1 or len(asked) >= 5 else 10  # R_1 passes; R_2 on its 4th draw

    clip = checked(monkeypatch, config, RuleJudge(6, rule))
    record = clip.meta["physics_check"]
    assert record["passed"] and [r["draws"] for r in record["references"]] == [1, 4, 1]
    second = [(first, w) for until, first, w in asked if until == clip.meta["seams"][4] - 1]
    assert len(second) == 4 and len({w for _, w in second}) >= 3  # R_2 drawn in other windows
    assert all(first == second[0][0] for first, _ in second)  # R_1 kept, to the bit
    assert (clip.meta["references"][0]["arc_m"], clip.meta["references"][0]["placement"]) == second[0][0]
    assert clip.meta["references"][1]["arc_m"][0] >= clip.meta["references"][0]["arc_m"][1]  # R_2 laid out after R_1


@pytest.mark.slow
def test_every_judged_draw_of_a_later_reference_is_cleaned_up_and_labelled_as_the_accepted_frames_were(monkeypatch, config: GenerateConfig) -> None:
    """The foot lock, the contact labels and the retargeting read statistics over the whole clip; pinned
    at the first verdict (imitation.pinned), a new draw of R_2 leaves the frames of R_1 the check accepted as
    they were (within 1 mm), but for the last few, which the low-pass and the foot lock's blends reach (before
    pinning: 2-19 cm from frame 8 on, on this pair)."""
    judge = RuleJudge(6, lambda meta, until: until if until == meta["seams"][2] - 1 or len(judge.clips) >= 5 else 10)
    clip = checked(monkeypatch, config, judge)
    seams = clip.meta["seams"]
    second = [c for c, (_, until) in zip(judge.clips, judge.calls) if until == seams[4] - 1]
    assert len(second) == 4 and len({window(c.meta, 1) for c in second}) >= 3
    kept = slice(0, seams[2] - 12)  # R_1 ends at seams[2] - 1
    for c in second[1:]:
        assert np.abs(c.positions[kept] - second[0].positions[kept]).max() < 1e-3  # within 1 mm (the low-pass' tail)
        np.testing.assert_array_equal(c.contacts[kept], second[0].contacts[kept])
        assert c.meta[PINNED_KEY] == second[0].meta[PINNED_KEY] == judge.clips[0].meta[PINNED_KEY]
        assert c.meta["cleanup"]["foot_statistics"] == judge.clips[0].meta["cleanup"]["foot_statistics"]
    assert np.abs(second[1].positions[seams[2] :] - second[0].positions[seams[2] :]).max() > 0.05  # R_2 was drawn again
    assert clip.meta[PINNED_KEY] == judge.clips[0].meta[PINNED_KEY]  # and the output retargets as judged
    assert clip.meta["physics_check"]["pinned_statistics"]["retarget"] == clip.meta[PINNED_KEY]


@pytest.mark.slow
def test_when_no_draw_of_the_next_reference_passes_the_accepted_one_is_drawn_again(monkeypatch, config: GenerateConfig) -> None:
    """R_2 passes only after R_1's second accepted draw: the first accepted R_1 is given up (a backtrack)."""
    r1_accepted = []

    def rule(meta: dict, until: int) -> int:
        if until == meta["seams"][2] - 1:  # R_1's checkpoint: every draw passes
            return until
        if window(meta, 0) not in r1_accepted:
            r1_accepted.append(window(meta, 0))
        return until if window(meta, 0) != r1_accepted[0] else meta["seams"][2] + 5

    judge = RuleJudge(3, rule)
    clip = checked(monkeypatch, config, judge, backtracks=1)
    record = clip.meta["physics_check"]
    assert record["passed"] and record["backtracks"] == 1
    assert [(r["reference"], r["draws"], r["passed"], r.get("backtrack", False)) for r in record["references"]] == [
        (0, 1, True, False), (1, 3, False, True), (0, 1, True, False), (1, 1, True, False), (2, 1, True, False)]
    assert window(clip.meta, 0) == r1_accepted[1] != r1_accepted[0]
    assert judge.calls[4][0][0] != judge.calls[0][0][0]  # the R_1 drawn again is a new draw, not the plain one

    judge = RuleJudge(3, rule)
    r1_accepted.clear()
    clip = checked(monkeypatch, config, judge, backtracks=0)  # without: it stops at R_2, keeping the furthest
    record = clip.meta["physics_check"]
    assert not record["passed"] and [r["reference"] for r in record["references"]] == [0, 1]
    assert record["verdict"]["frames_tracked"] == clip.meta["seams"][2] + 5


def test_the_command_takes_every_generate_option_and_the_check_options() -> None:
    help_text = checked_generation.parser().format_help()
    for option in ("--start", "--end", "--refs", "--route", "--content", "--out", "--tracker", "--candidates", "--backtracks",
                   "--perturbed-rollouts", "--start-velocity-noise-radps"):
        assert option in help_text
    assert "--tracker" not in __import__("cosmo.generate", fromlist=["parser"]).parser().format_help()
