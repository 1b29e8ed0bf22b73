"""Typed dataclass configs <-> command-line options and JSON, with each field's docstring as help.

A field `name` of a top-level config is the option `--name`; a field of a nested config held in
field `env` is `--env.name`. Supported field types: bool
(`--x` / `--no-x`), int, float, str, Path, Literal[...] (choices), tuple[int | float | str, ...]
(several values), `X | None` (default None) and nested dataclasses. Underscores in field names
are dashes in option names (`residual_scale_rad` -> `--env.residual-scale-rad`).
"""

from __future__ import annotations

import argparse
import dataclasses
import types
import typing
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args, get_origin, get_type_hints

from cosmo.dataclass_docs import field_docs  # noqa: F401 (used and re-exported)
from imitation.errors import ImitationConfigError

T = TypeVar("T")



def _strip_optional(tp: Any) -> tuple[Any, bool]:
    if get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        if len(args) == 1 and len(get_args(tp)) == 2:
            return args[0], True
        raise TypeError(f"unsupported union type {tp}")
    return tp, False


def _scalar_parser(tp: Any):
    if tp in (int, float, str):
        return tp
    if tp is Path:
        return Path
    raise TypeError(f"unsupported config field type {tp}")


def add_arguments(parser: argparse.ArgumentParser, cls: type, prefix: str = "", required: tuple[str, ...] = ()) -> None:
    """Add one option per field of dataclass `cls` (recursing into nested dataclasses)."""
    hints = get_type_hints(cls)
    docs = field_docs(cls)
    group = parser.add_argument_group(prefix.rstrip(".") or None, (cls.__doc__ or "").strip().splitlines()[0] if prefix else None)
    for f in dataclasses.fields(cls):
        tp, optional = _strip_optional(hints[f.name])
        dest = prefix + f.name
        if dataclasses.is_dataclass(tp):
            add_arguments(parser, tp, prefix=dest + ".")
            continue
        flags = [f"--{dest.replace('_', '-')}"]
        default = _default(f)
        help_text = docs[f.name] if f.name in docs else ""
        kwargs: dict[str, Any] = {"dest": dest, "default": argparse.SUPPRESS}
        shown = "required" if f.name in required else f"default: {_show(default)}"
        if tp is bool:
            kwargs["action"] = argparse.BooleanOptionalAction
        elif get_origin(tp) is Literal:
            choices = get_args(tp)
            kwargs.update(type=type(choices[0]), choices=choices)
        elif get_origin(tp) is tuple:
            item = get_args(tp)[0]
            kwargs.update(type=_scalar_parser(item), nargs="+")
        else:
            kwargs["type"] = _scalar_parser(tp)
        if tp is not bool and get_origin(tp) is not Literal:
            kwargs["metavar"] = f.name.upper()
        group.add_argument(*flags, help=f"{help_text} ({shown})", **kwargs)


def _default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
        return f.default_factory()  # type: ignore[misc]
    return dataclasses.MISSING


def _show(value: Any) -> str:
    if value is dataclasses.MISSING:
        return "required"
    if isinstance(value, tuple):
        return " ".join(str(v) for v in value)
    return str(value)


def given_options(namespace: argparse.Namespace) -> dict[str, Any]:
    """The options given on the command line, as a nested dict of field values."""
    nested: dict[str, Any] = {}
    for dest, value in vars(namespace).items():
        node = nested
        *parents, leaf = dest.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return nested


def from_dict(cls: type[T], values: dict[str, Any], where: str = "config") -> T:
    """Build dataclass `cls` from a (nested) dict of JSON-able values; missing fields take their
    defaults, unknown keys are an error that lists the valid ones."""
    if not isinstance(values, dict):
        raise ImitationConfigError(f"{where} must be a mapping of field names, got {type(values).__name__}")
    hints = get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise ImitationConfigError(f"unknown {where} key(s) {unknown}; valid keys are {names}")
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.name not in values:
            continue
        kwargs[f.name] = _convert(hints[f.name], values[f.name], f"{where}.{f.name}")
    try:
        return cls(**kwargs)
    except TypeError as exc:
        raise ImitationConfigError(f"{where}: {exc}") from exc


def _convert(tp: Any, value: Any, where: str) -> Any:
    tp, optional = _strip_optional(tp)
    if value is None:
        if optional:
            return None
        raise ImitationConfigError(f"{where} must not be null")
    if dataclasses.is_dataclass(tp):
        return from_dict(tp, value, where)  # type: ignore[arg-type]
    if get_origin(tp) is tuple:
        item = get_args(tp)[0]
        if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
            raise ImitationConfigError(f"{where} must be a list of {item.__name__}, got {value!r}")
        return tuple(_convert(item, v, where) for v in value)
    if get_origin(tp) is Literal:
        if value not in get_args(tp):
            raise ImitationConfigError(f"{where} must be one of {list(get_args(tp))}, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ImitationConfigError(f"{where} must be true or false, got {value!r}")
        return value
    if tp is Path:
        return Path(value)
    if tp in (int, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (tp is int and not float(value).is_integer()):
            raise ImitationConfigError(f"{where} must be {tp.__name__}, got {value!r}")
        return tp(value)
    if tp is str:
        return str(value)
    raise TypeError(f"unsupported config field type {tp} at {where}")


def to_dict(config: Any) -> dict[str, Any]:
    """JSON-able nested dict of a dataclass config (Paths as strings, tuples as lists)."""

    def plain(v: Any) -> Any:
        if dataclasses.is_dataclass(v):
            return {f.name: plain(getattr(v, f.name)) for f in dataclasses.fields(v)}
        if isinstance(v, (tuple, list)):
            return [plain(x) for x in v]
        if isinstance(v, Path):
            return str(v)
        return v

    return plain(config)


def merge(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """Nested dict `base` with the keys of `overrides` replaced (recursively for dicts)."""
    out = dict(base)
    for k, v in overrides.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and k in out and isinstance(out[k], dict) else v
    return out
