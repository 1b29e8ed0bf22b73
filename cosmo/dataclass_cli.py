"""Typed dataclass configs <-> command-line options and JSON: the one helper every command line uses.

A field `name` of a top-level config is the option `--name`; a field of a nested config held in
field `env` is `--env.name`, unless `env` is an `inline(...)` field: its config's fields are then
options and dict keys beside the parent's own (`--name`; `to_dict` and `from_dict` flat alike), so
that a training config can hold its model's config without the command line or the recorded
config.json changing. Supported field types: bool
(`--x` / `--no-x`), int, float, str, Path, Literal[...] (choices), tuple[int | float | str | Literal, ...]
(several values; `tuple[float, float]` takes exactly two), `X | None` (the word `none` gives None) and nested
dataclasses. Underscores in field names are dashes in option names (`residual_scale_rad` ->
`--env.residual-scale-rad`). A field's help is `field(metadata={"help": ...})` when given, else
the string literal after the field (its attribute docstring, `field_docs`). A str field declared
`field(..., metadata={COMMA_LIST: True})` holds a comma-separated list: its option takes several values
too (`--content walk walk-turn-left`, joined by commas), the syntax of the tuple options. A class
decorated `@renamed(old="new")` keeps a renamed field's old name working: the option `--old` (hidden,
warns with the new name), the key of `from_dict`, a constructor keyword and an attribute.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import functools
import inspect
import textwrap
import types
import typing
import warnings
from dataclasses import field
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args, get_origin, get_type_hints

from cosmo.cli import deprecated_alias
from cosmo.errors import ConfigError

__all__ = ["ConfigError"]  # re-exported: its home was here

T = TypeVar("T")
INLINE = "inline"
COMMA_LIST = "comma_list"
RENAMED = "__renamed_fields__"


def inline(default: Any, help: str = "") -> Any:
    """A field holding a nested dataclass config whose fields stand beside the parent's own: options
    `--name` (not `--field.name`), keys of `to_dict` / `from_dict` at the parent's level. The names
    must not clash with the parent's other fields (TypeError)."""
    return field(default=default, metadata={INLINE: True, **({"help": help} if help else {})})


def is_inline(f: dataclasses.Field) -> bool:
    """Whether dataclass field `f` was declared with `inline(...)`."""
    return INLINE in f.metadata


def _inline_type(cls: type, f: dataclasses.Field) -> type:
    tp = get_type_hints(cls)[f.name]
    if not dataclasses.is_dataclass(tp):
        raise TypeError(f"inline field {cls.__name__}.{f.name} must hold a dataclass, not {tp}")
    return tp  # type: ignore[return-value]


def keys(cls: type) -> list[str]:
    """The keys of `to_dict` / `from_dict` of dataclass `cls`: its field names, an inline field's
    replaced by its config's keys. TypeError when two of them clash."""
    out: list[str] = []
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        for k in keys(_inline_type(cls, f)) if is_inline(f) else [f.name]:
            if k in out:
                raise TypeError(f"{cls.__name__}: key {k!r} of an inline field clashes with another field")
            out.append(k)
    return out


class _OldName:
    """The old name of a renamed field, as an attribute: the field's value (on the class: its default)."""

    def __init__(self, new: str):
        self.new = new

    def __get__(self, obj: Any, owner: type) -> Any:
        return getattr(owner if obj is None else obj, self.new)


def renamed(**old_to_new: str) -> Any:
    """Class decorator (above `@dataclass`) for a config whose fields `old` were renamed `new`: the old
    names stay deprecated aliases. `--old` is a hidden option that warns with the new name
    (`add_arguments`), `from_dict` reads an old key as the new one (configs recorded before the
    rename), `cls(old=...)` and `dataclasses.replace(c, old=...)` warn (DeprecationWarning) and set the
    new field, `c.old` reads it."""

    def decorate(cls: type[T]) -> type[T]:
        names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        if bad := [f"{o}->{n}" for o, n in old_to_new.items() if n not in names or o in names]:
            raise TypeError(f"{cls.__name__}: renamed() takes old=new with new a field and old not one, got {bad}")
        init = cls.__init__

        @functools.wraps(init)
        def __init__(self: Any, *args: Any, **kwargs: Any) -> None:
            for old, new in old_to_new.items():
                if old in kwargs:
                    warnings.warn(f"{cls.__name__}({old}=...) is deprecated; use {new}", DeprecationWarning, stacklevel=2)
                    kwargs[new] = kwargs.pop(old)
            init(self, *args, **kwargs)

        cls.__init__ = __init__  # type: ignore[method-assign]
        setattr(cls, RENAMED, {**getattr(cls, RENAMED, {}), **old_to_new})
        for old, new in old_to_new.items():
            setattr(cls, old, _OldName(new))
        return cls

    return decorate


def old_names(cls: type) -> dict[str, str]:
    """{old: new} of the fields of `cls` renamed with `renamed`."""
    return dict(getattr(cls, RENAMED, {}))


def field_docs(cls: type) -> dict[str, str]:
    """The string literal after each field of dataclass `cls`, whitespace-normalised."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body  # type: ignore[attr-defined]
    docs: dict[str, str] = {}
    for node, nxt in zip(body, body[1:]):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            if isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant) and isinstance(nxt.value.value, str):
                docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def field_help(cls: type) -> dict[str, str]:
    """Help text of each documented field of `cls`: its metadata["help"], else its attribute docstring."""
    docs = field_docs(cls)
    out = {}
    for f in dataclasses.fields(cls):
        if "help" in f.metadata:
            out[f.name] = f.metadata["help"]
        elif f.name in docs:
            out[f.name] = docs[f.name]
    return out


_ABBREVIATIONS = ("e.g.", "i.e.", "vs.", "cf.", "etc.", "approx.")


def first_sentence(text: str) -> str:
    """The first sentence of a field's description (up to the first full stop followed by a space,
    abbreviations such as "e.g." aside): what --help shows of it; the whole description stays the
    field's docstring."""
    start = 0
    while (end := text.find(". ", start)) != -1:
        if not any(text[: end + 1].endswith(a) for a in _ABBREVIATIONS):
            return text[: end + 1]
        start = end + 2
    return text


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


def none_or(parse: Any) -> Any:
    """An option parser for an `X | None` field: the word `none` (any case) gives None, anything
    else is parsed as X (so a field whose default is a value can still be switched off)."""

    def parse_optional(text: str) -> Any:
        return None if text.strip().lower() == "none" else parse(text)

    parse_optional.__name__ = getattr(parse, "__name__", "value")  # argparse names it in its errors
    return parse_optional


def add_arguments(
    parser: argparse.ArgumentParser,
    cls: type,
    prefix: str = "",
    required: tuple[str, ...] = (),
    *,
    group: bool = True,
    bool_defaults: bool = True,
) -> None:
    """Add one option per field of dataclass `cls` (recursing into nested dataclasses, each in a
    group titled by its prefix). Options left out are absent from the parsed namespace
    (`given_options`, `from_namespace`). `group=False` puts the top-level options straight into
    `parser`'s options section instead of an untitled group of their own; `bool_defaults=False`
    leaves "(default: ...)" off the help of `--x` / `--no-x` options."""
    title = (cls.__doc__ or "").strip().splitlines()[0] if prefix else None
    target = parser.add_argument_group(prefix.rstrip(".") or None, title) if group or prefix else parser
    keys(cls)  # no clashing inline names
    _add_fields(parser, target, cls, prefix, required, bool_defaults)


def _add_fields(
    parser: argparse.ArgumentParser, target: Any, cls: type, prefix: str, required: tuple[str, ...], bool_defaults: bool, defaults: Any = None
) -> None:
    """The options of `cls`'s fields into `target` (an inline field's into the same `target`, with
    the field's default config's values as the defaults shown: `defaults`)."""
    hints = get_type_hints(cls)
    helps = field_help(cls)
    for f in dataclasses.fields(cls):
        tp, optional = _strip_optional(hints[f.name])
        dest = prefix + f.name
        default = _default(f) if defaults is None else getattr(defaults, f.name)
        if is_inline(f):
            _add_fields(parser, target, _inline_type(cls, f), prefix, required, bool_defaults, default)
            continue
        if dataclasses.is_dataclass(tp):
            add_arguments(parser, tp, prefix=dest + ".", bool_defaults=bool_defaults)
            continue
        flags = [f"--{dest.replace('_', '-')}"]
        help_text = first_sentence(helps.get(f.name, ""))
        kwargs: dict[str, Any] = {"dest": dest, "default": argparse.SUPPRESS}
        shown = "required" if f.name in required else f"default: {_show(default)}"
        if tp is bool:
            kwargs["action"] = argparse.BooleanOptionalAction
        elif get_origin(tp) is Literal:
            choices = get_args(tp)
            kwargs.update(type=type(choices[0]), choices=choices)
        elif get_origin(tp) is tuple:
            items = get_args(tp)
            fixed = Ellipsis not in items
            kwargs.update(nargs=len(items) if fixed else "+")
            if get_origin(items[0]) is Literal:  # several values, each one of the choices
                choices = get_args(items[0])
                kwargs.update(type=type(choices[0]), choices=choices)
            else:
                kwargs["type"] = _scalar_parser(items[0])
        elif f.metadata.get(COMMA_LIST):  # several values or one comma-separated: joined by commas
            kwargs.update(nargs="+", type=str, action=_JoinCommas)
        else:
            kwargs["type"] = none_or(_scalar_parser(tp)) if optional else _scalar_parser(tp)
        if tp is not bool and get_origin(tp) is not Literal:
            kwargs["metavar"] = f.name.upper()
        if tp is not bool or bool_defaults:
            help_text = f"{help_text} ({shown})"
        target.add_argument(*flags, help=help_text.replace("%", "%%"), **kwargs)
        for old in [o for o, n in old_names(cls).items() if n == f.name]:
            deprecated_alias(parser, f"--{(prefix + old).replace('_', '-')}", flags[0])


class _JoinCommas(argparse.Action):
    """A comma-list option's values (several, each maybe comma-separated) as one comma-separated string."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any, option_string: str | None = None) -> None:
        setattr(namespace, self.dest, ",".join(values))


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


def from_namespace(cls: type[T], namespace: argparse.Namespace, where: str = "config", error: type[Exception] = ConfigError) -> T:
    """Dataclass `cls` from a namespace parsed with `add_arguments(parser, cls)`: the options given,
    defaults for the rest; the namespace's other entries (other configs' fields) are ignored."""
    given = given_options(namespace)
    names = set(keys(cls))
    return from_dict(cls, {k: v for k, v in given.items() if k in names}, where, error)


def from_dict(cls: type[T], values: dict[str, Any], where: str = "config", error: type[Exception] = ConfigError) -> T:
    """Build dataclass `cls` from a (nested) dict of JSON-able values; missing fields take their
    defaults, unknown keys are an error that lists the valid ones (an inline field's keys stand
    beside the others, `keys`). Errors are raised as `error`."""
    if not isinstance(values, dict):
        raise error(f"{where} must be a mapping of field names, got {type(values).__name__}")
    hints = get_type_hints(cls)
    names = keys(cls)
    old = old_names(cls)
    if any(k in old for k in values):  # a config recorded before its fields were renamed
        values = {old.get(k, k): v for k, v in values.items()}
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise error(f"unknown {where} key(s) {unknown}; valid keys are {names}")
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        if is_inline(f):
            sub = _inline_type(cls, f)
            given = {k: values[k] for k in keys(sub) if k in values}
            if given:  # over the field's default config, not the sub-config's defaults
                kwargs[f.name] = from_dict(sub, {**to_dict(_default(f)), **given}, where, error)
            continue
        if f.name not in values:
            continue
        kwargs[f.name] = _convert(hints[f.name], values[f.name], f"{where}.{f.name}", error)
    try:
        return cls(**kwargs)
    except TypeError as exc:
        raise error(f"{where}: {exc}") from exc


def _convert(tp: Any, value: Any, where: str, error: type[Exception]) -> Any:
    """`value` (JSON-able) as field type `tp`; an error naming `where` when it does not fit."""
    tp, optional = _strip_optional(tp)
    if value is None:
        if optional:
            return None
        raise error(f"{where} must not be null")
    if dataclasses.is_dataclass(tp):
        return from_dict(tp, value, where, error)  # type: ignore[arg-type]
    if get_origin(tp) is tuple:
        return _convert_tuple(tp, value, where, error)
    if get_origin(tp) is Literal:
        if value not in get_args(tp):
            raise error(f"{where} must be one of {list(get_args(tp))}, got {value!r}")
        return value
    return _convert_scalar(tp, value, where, error)


def _convert_tuple(tp: Any, value: Any, where: str, error: type[Exception]) -> tuple:
    items = get_args(tp)
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise error(f"{where} must be a list of {getattr(items[0], '__name__', items[0])}, got {value!r}")
    value = list(value)
    if Ellipsis in items:
        items = (items[0],) * len(value)
    elif len(value) != len(items):
        raise error(f"{where} must be a list of {len(items)} values, got {len(value)}")
    return tuple(_convert(item, v, where, error) for item, v in zip(items, value))


def _convert_scalar(tp: Any, value: Any, where: str, error: type[Exception]) -> Any:
    if tp is bool:
        if not isinstance(value, bool):
            raise error(f"{where} must be true or false, got {value!r}")
        return value
    if tp is Path:
        return Path(value)
    if tp in (int, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (tp is int and not float(value).is_integer()):
            raise error(f"{where} must be {tp.__name__}, got {value!r}")
        return tp(value)
    if tp is str:
        return str(value)
    raise TypeError(f"unsupported config field type {tp} at {where}")


def to_dict(config: Any) -> dict[str, Any]:
    """JSON-able nested dict of a dataclass config (Paths as strings, tuples as lists; an inline
    field's keys beside the others)."""

    def plain(v: Any) -> Any:
        if dataclasses.is_dataclass(v):
            out: dict[str, Any] = {}
            for f in dataclasses.fields(v):
                value = plain(getattr(v, f.name))
                out.update(value if is_inline(f) else {f.name: value})
            return out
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


def flatten(values: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """A nested dict as {"section.field": value} (what `to_dict` gives, one level deep per dot)."""
    out: dict[str, Any] = {}
    for k, v in values.items():
        if isinstance(v, dict):
            out.update(flatten(v, f"{prefix}{k}."))
        else:
            out[prefix + k] = v
    return out
