"""One name per concept across the command lines, units as suffixes; each old name still works as
a deprecated alias that names the new one (issue 49 item 6)."""

from __future__ import annotations

import argparse
import dataclasses
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import pytest

from cosmo.cli import deprecated_alias
from cosmo.dataclass_cli import add_arguments, from_dict, from_namespace, renamed, to_dict


def _generate_parser():
    from cosmo.generate import parser

    return parser()


def _checked_generate_parser():
    from imitation.generate import parser

    return parser()


def _train_parser():
    from cosmo.train import parser

    return parser()


def _evaluate_parser():
    from imitation.config import EvalConfig

    p = argparse.ArgumentParser()
    add_arguments(p, EvalConfig)
    return p


def _play_parser():
    from sim.play import _parser

    return _parser()


def _retarget_parser():
    from sim.retarget.__main__ import _parser

    return _parser()


GEN = ["--out", "o.npz", "--start", "a:0"]
#: (parser, the command line before the old or new option, old option + values, new option + values, dest, value)
RENAMES = [
    (_generate_parser, GEN, ["--tolerance", "0.5"], ["--tolerance-m", "0.5"], "tolerance_m", 0.5),
    (_generate_parser, GEN, ["--jitter", "0.1"], ["--jitter-m", "0.1"], "jitter_m", 0.1),
    (_generate_parser, GEN, ["--end-offset", "2,1"], ["--end-offset-m", "2", "1"], "end_offset_m", "2,1"),
    (_generate_parser, GEN, ["--end-heading", "30"], ["--end-heading-deg", "30"], "end_heading_deg", 30.0),
    (_generate_parser, GEN, ["--route-height", "16"], ["--route-height-m", "16"], "route_height_m", 16.0),
    (_generate_parser, GEN, ["--heading-tolerance", "20"], ["--heading-tolerance-deg", "20"], "heading_tolerance_deg", 20.0),
    (_checked_generate_parser, GEN, ["--check-noise-radps", "0.05"], ["--start-velocity-noise-radps", "0.05"],
     "start_velocity_noise_radps", 0.05),
    (_checked_generate_parser, GEN, ["--check-perturbed", "2"], ["--perturbed-rollouts", "2"], "perturbed_rollouts", 2),
    (_checked_generate_parser, GEN, ["--physics-check", "runs/t"], ["--tracker", "runs/t"], "tracker", Path("runs/t")),
    (_train_parser, ["local"], ["--threads", "2"], ["--torch-threads", "2"], "torch_threads", 2),
    (_train_parser, ["vae"], ["--no-progress"], ["--no-progress-bar"], "progress_bar", False),
    (_train_parser, ["gan"], ["--progress"], ["--progress-bar"], "progress_bar", True),
    (_evaluate_parser, [], ["--start-noise-radps", "0.02"], ["--start-velocity-noise-radps", "0.02"], "start_velocity_noise_radps", 0.02),
    (_play_parser, ["c.npz"], ["--width", "96"], ["--video-width", "96"], "video_width", 96),
    (_play_parser, ["c.npz"], ["--height", "64"], ["--video-height", "64"], "video_height", 64),
    (_play_parser, ["c.npz"], ["--ref-offset", "0.8", "0", "0"], ["--ref-offset-m", "0.8", "0", "0"], "ref_offset_m", [0.8, 0.0, 0.0]),
    (_retarget_parser, ["c.npz", "--out", "o.npz"], ["--quiet"], ["--no-progress-bar"], "progress_bar", False),
]


@pytest.mark.slow
@pytest.mark.parametrize(("make", "base", "old", "new", "dest", "value"), RENAMES, ids=[r[2][0] for r in RENAMES])
def test_old_option_still_works_and_names_the_new_one(capsys, make, base, old, new, dest, value) -> None:
    parser = make()
    got_new = vars(parser.parse_args(base + new))[dest]
    assert capsys.readouterr().err == ""
    got_old = vars(parser.parse_args(base + old))[dest]
    assert got_new == got_old == value
    assert capsys.readouterr().err == f"warning: {old[0]} is deprecated; use {new[0]}\n"
    if make is not _train_parser:  # (its options are in the subcommands' help)
        assert not re.search(rf"(?<![\w-]){old[0]}(?![\w-])", parser.format_help())  # aliases stay out of --help


def test_comma_lists_also_take_several_values() -> None:
    """The tuple options' syntax (imitation.train --clips A B) works for cosmo.generate's comma lists."""
    from cosmo.generate import GenerateConfig

    p = _generate_parser()
    spaced = from_namespace(GenerateConfig, p.parse_args([*GEN, "--content", "walk", "walk-turn-left"]))
    commas = from_namespace(GenerateConfig, p.parse_args([*GEN, "--content", "walk,walk-turn-left"]))
    assert spaced.content == commas.content == "walk,walk-turn-left"
    assert from_namespace(GenerateConfig, p.parse_args([*GEN, "--end-offset-m", "3", "-1"])).end_offset_m == "3,-1"


def test_renamed_fields_keep_their_old_keywords_keys_and_attributes() -> None:
    from cosmo.generate import GenerateConfig
    from cosmo.training.config import TrainConfig
    from imitation.config import EvalConfig

    with pytest.warns(DeprecationWarning, match=r"EvalConfig\(start_noise_radps=...\) is deprecated; use start_velocity_noise_radps"):
        old = EvalConfig(start_noise_radps=0.02)
    assert old == EvalConfig(start_velocity_noise_radps=0.02) and old.start_noise_radps == 0.02
    with pytest.warns(DeprecationWarning):
        again = dataclasses.replace(TrainConfig(), threads=2, progress=False)
    assert (again.torch_threads, again.progress_bar, again.threads, again.progress) == (2, False, 2, False)
    assert GenerateConfig.jitter == GenerateConfig.jitter_m == 0.3  # a class's default
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        recorded = from_dict(TrainConfig, {"threads": 3, "progress": False})  # a config.json from before the rename
    assert recorded.torch_threads == 3 and "threads" not in to_dict(recorded) and "torch_threads" in to_dict(recorded)


def test_deprecated_alias_helper(capsys) -> None:
    @renamed(size="size_m")
    @dataclass(frozen=True)
    class Config:
        size_m: float = 1.0
        """Size."""
        loud: bool = True
        """Loudness."""

    p = argparse.ArgumentParser()
    add_arguments(p, Config)
    p.add_argument("--verbose", action="store_true")
    p.add_argument("--level", choices=("a", "b"), default="a")
    deprecated_alias(p, "--chatty", "--verbose")
    deprecated_alias(p, "--lvl", "--level")
    deprecated_alias(p, "--noisy", "--loud")
    ns = p.parse_args(["--size", "2", "--chatty", "--lvl", "b", "--no-noisy"])
    assert from_namespace(Config, ns) == Config(size_m=2.0, loud=False) and ns.verbose and ns.level == "b"
    with pytest.raises(SystemExit, match="^2$"):
        p.parse_args(["--lvl", "z"])  # the new option's choices still hold
    assert "invalid choice: 'z'" in capsys.readouterr().err
    text = p.format_help()
    assert "--size-m" in text and all(f"--{o}" not in text for o in ("size ", "chatty", "lvl", "noisy"))
    with pytest.raises(TypeError, match="renamed"):
        renamed(size_m="size_m")(Config)
