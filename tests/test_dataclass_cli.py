"""cosmo.dataclass_cli: help from field metadata or attribute docstrings, namespaces, fixed tuples."""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from typing import Literal

import pytest

from cosmo.dataclass_cli import ConfigError, add_arguments, field_help, from_dict, from_namespace, inline, to_dict


@dataclass
class MetadataDocumented:
    """Help in field metadata (the cosmo.training style)."""

    steps: int = field(default=3, metadata={"help": "optimisation steps, 100% of them"})
    fast: bool = field(default=True, metadata={"help": "take the fast path"})


@dataclass
class DocstringDocumented:
    """Help in attribute docstrings (the imitation / sim.retarget style)."""

    mode: Literal["a", "b"] = "a"
    """how to run it"""
    span: tuple[float, float] = (0.0, 1.0)
    """lowest and highest value"""
    both: int = field(default=1, metadata={"help": "metadata wins"})
    """docstring loses"""


def _help(cls: type, **kw) -> str:
    parser = argparse.ArgumentParser(prog="x")
    add_arguments(parser, cls, **kw)
    return " ".join(parser.format_help().split())


def test_metadata_help_and_docstring_help_reach_help_output() -> None:
    text = _help(MetadataDocumented)
    assert "--steps STEPS optimisation steps, 100% of them (default: 3)" in text
    assert "--fast, --no-fast take the fast path (default: True)" in text
    text = _help(DocstringDocumented)
    assert "--mode {a,b} how to run it (default: a)" in text
    assert "lowest and highest value (default: 0.0 1.0)" in text
    assert "metadata wins" in text and "docstring loses" not in text
    helps = field_help(DocstringDocumented)
    assert helps == {"mode": "how to run it", "span": "lowest and highest value", "both": "metadata wins"}


def test_bool_defaults_can_be_left_off() -> None:
    text = _help(MetadataDocumented, bool_defaults=False)
    assert "take the fast path" in text and "take the fast path (default" not in text
    assert "(default: 3)" in text


def test_from_namespace_fills_defaults_and_ignores_other_options(capsys) -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--other", default="kept out")
    add_arguments(parser, MetadataDocumented, group=False)
    add_arguments(parser, DocstringDocumented)
    ns = parser.parse_args(["--no-fast", "--span", "2", "3"])
    assert from_namespace(MetadataDocumented, ns) == MetadataDocumented(steps=3, fast=False)
    assert from_namespace(DocstringDocumented, ns) == DocstringDocumented(span=(2.0, 3.0))
    with pytest.raises(SystemExit, match="^2$"):
        parser.parse_args(["--span", "1"])
    assert "--span: expected 2 arguments" in capsys.readouterr().err


def test_fixed_length_tuples_and_the_error_type() -> None:
    with pytest.raises(ConfigError, match="span must be a list of 2 values"):
        from_dict(DocstringDocumented, {"span": [1, 2, 3]})
    with pytest.raises(KeyError, match="unknown config key"):
        from_dict(DocstringDocumented, {"spam": 1}, error=KeyError)


@dataclass(frozen=True)
class Architecture:
    """A model's config."""

    width: int = 4
    """channels per layer"""
    depth: int = 2
    """layers"""


@dataclass(frozen=True)
class Training:
    """A training config holding its model's config."""

    model: Architecture = inline(Architecture(depth=3), "the architecture")
    weight: float = 0.5
    """loss weight"""


def test_an_inline_config_is_flat_on_the_command_line_and_in_dicts() -> None:
    text = _help(Training, group=False)
    assert "--width WIDTH channels per layer (default: 4)" in text and "--depth DEPTH layers (default: 3)" in text
    assert "--model" not in text and "--weight WEIGHT loss weight (default: 0.5)" in text
    parser = argparse.ArgumentParser()
    add_arguments(parser, Training, group=False)
    ns = parser.parse_args(["--width", "8", "--weight", "1"])
    config = from_namespace(Training, ns)
    assert config == Training(model=Architecture(width=8, depth=3), weight=1.0)  # the field's default, not Architecture()'s
    assert to_dict(config) == {"width": 8, "depth": 3, "weight": 1.0}
    assert from_dict(Training, to_dict(config)) == config and from_dict(Training, {}) == Training()
    with pytest.raises(ConfigError, match="unknown config key.*'model'"):
        from_dict(Training, {"model": {"width": 8}})


def test_inline_names_must_not_clash() -> None:
    @dataclass(frozen=True)
    class Clash:
        """Two fields named width."""

        model: Architecture = inline(Architecture())
        width: int = 1
        """also a width"""

    with pytest.raises(TypeError, match="clashes"):
        from_dict(Clash, {})


@dataclass(frozen=True)
class _Optional:
    rate: float | None = 0.02
    """A value by default that can be switched off."""
    limit: int | None = None
    """None by default."""


def test_an_optional_field_takes_the_word_none_and_its_type_otherwise(capsys) -> None:
    parser = argparse.ArgumentParser()
    add_arguments(parser, _Optional)
    assert from_namespace(_Optional, parser.parse_args([])) == _Optional()
    assert from_namespace(_Optional, parser.parse_args(["--rate", "None", "--limit", "3"])) == _Optional(rate=None, limit=3)
    assert from_namespace(_Optional, parser.parse_args(["--rate", "0.5", "--limit", "none"])) == _Optional(rate=0.5, limit=None)
    with pytest.raises(SystemExit, match="^2$"):  # neither a float nor none: argparse's own error
        parser.parse_args(["--rate", "fast"])
    assert "--rate" in capsys.readouterr().err


def test_help_shows_a_fields_first_sentence_and_keeps_abbreviations() -> None:
    from cosmo.dataclass_cli import first_sentence

    assert first_sentence("Physics rate (Hz). The model file says 300 Hz.") == "Physics rate (Hz)."
    assert first_sentence("Offsets, e.g. 1 and 3 frames. Detail.") == "Offsets, e.g. 1 and 3 frames."
    assert first_sentence("One sentence without a stop") == "One sentence without a stop"


@pytest.mark.slow
def test_the_train_help_is_a_summary_of_each_option() -> None:
    import subprocess
    import sys

    text = subprocess.run([sys.executable, "-m", "imitation.train", "--help"], capture_output=True, text=True, check=True).stdout
    assert len(text) <= 12_000 and "--env.velocity-feedforward" in text and "--ppo.desired-kl" in text
