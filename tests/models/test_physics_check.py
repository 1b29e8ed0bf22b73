"""cosmo.generate --physics-check: rejection sampling of each reference by a judge's verdict
(Composer.checked), with a judge whose rule the test sets, on the real bank and shipped weights."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import cosmo.generate as gen
from cosmo.generate import GenerateConfig, generate
from imitation.judge import Verdict

START, END = "dataset-2_walk_normal_004:30", "dataset-2_walk_active_004:60"


class RuleJudge:
    """A judge whose verdict is rule(meta, until_frame) -> frames tracked; it records every call."""

    def __init__(self, candidates: int, rule):
        self.candidates, self.rule, self.calls = candidates, rule, []

    def verdict(self, clip, until_frame=None) -> Verdict:
        self.calls.append(([(r["clip"], r["start_frame"]) for r in clip.meta["references"]], until_frame))
        tracked = min(self.rule(clip.meta, until_frame), until_frame)
        return Verdict(tracked, until_frame, "" if tracked >= until_frame else "distance", 0.5)


@pytest.fixture
def config(bandai_dataset_path: Path, models_dir: Path) -> GenerateConfig:
    return GenerateConfig(start=START, end=END, data=bandai_dataset_path, models=models_dir, seed=0)


def checked(monkeypatch, config: GenerateConfig, judge: RuleJudge):
    monkeypatch.setattr(gen, "load_judge", lambda tracker, candidates: judge)
    return generate(replace(config, physics_check=Path("a-tracker"), candidates=judge.candidates))


def window(meta: dict, k: int) -> tuple[str, int]:
    return meta["references"][k]["clip"], meta["references"][k]["start_frame"]


def test_a_plain_draw_that_passes_is_kept_as_it_was(monkeypatch, config: GenerateConfig) -> None:
    plain = generate(config)
    judge = RuleJudge(4, lambda meta, until: until)
    clip = checked(monkeypatch, config, judge)
    np.testing.assert_array_equal(clip.positions, plain.positions)
    record = clip.meta["physics_check"]
    assert record["passed"] and [r["draws"] for r in record["references"]] == [1, 1, 1]
    assert record["tracker"] == "a-tracker" and record["candidates"] == 4
    seams = plain.meta["seams"]  # each reference checked to its own end, the last to the clip's end
    assert [until for _, until in judge.calls] == [seams[2] - 1, seams[4] - 1, plain.n_frames - 1]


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


def test_when_no_draw_passes_the_furthest_is_kept_and_later_references_are_not_checked(monkeypatch, config: GenerateConfig) -> None:
    tracked = iter([25, 40, 31])
    judge = RuleJudge(3, lambda meta, until: next(tracked))
    clip = checked(monkeypatch, config, judge)
    record = clip.meta["physics_check"]
    assert not record["passed"] and len(record["references"]) == 1
    assert record["references"][0] == {"reference": 0, "until_frame": record["references"][0]["until_frame"], "draws": 3,
                                       "frames_tracked": [25, 40, 31], "passed": False}  # fmt: skip
    assert window(clip.meta, 0) == judge.calls[1][0][0]  # the second draw, which got furthest
    assert record["verdict"]["frames_tracked"] == 40


def test_bad_check_options_are_errors(config: GenerateConfig) -> None:
    with pytest.raises(ValueError, match="candidates"):
        generate(replace(config, physics_check=Path("models/tracker"), candidates=0))
    with pytest.raises(ValueError, match="physics-check"):
        generate(replace(config, method="vae", physics_check=Path("models/tracker")))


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
