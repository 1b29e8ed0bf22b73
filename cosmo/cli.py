"""What every `python -m` entry point shares: the wrapper that maps bad input to exit 2, and
deprecated option aliases.

`cli_main` wraps a `main(argv) -> int`: a `CosmoPhysError` (cosmo.errors: every bad-input error of
the project) or a FileNotFoundError (a path given that does not exist; its message names it) is
printed as `error: <message>` on stderr and the command exits 2. Anything else, a bug or
KeyboardInterrupt, propagates with its traceback.

`deprecated_alias(parser, "--old", "--new")` keeps an option that was renamed working: hidden from
--help, it does what `--new` does and prints `warning: --old is deprecated; use --new` on stderr.
"""

from __future__ import annotations

import argparse
import functools
import sys
from collections.abc import Callable
from typing import Any

from cosmo.errors import CosmoPhysError

#: What `cli_main` reports as bad input (exit 2) rather than as a bug.
USER_ERRORS: tuple[type[BaseException], ...] = (CosmoPhysError, FileNotFoundError)

#: Exit status of a command stopped by bad input (argparse's own, for a bad option, is 2 too).
EXIT_BAD_INPUT = 2


def cli_main(main: Callable[..., int | None]) -> Callable[..., int]:
    """Decorate an entry point's `main(argv=None)`: its return value (None: 0), or 2 with
    `error: <message>` on stderr when it raises one of USER_ERRORS."""

    @functools.wraps(main)
    def run(argv: list[str] | None = None) -> int:
        try:
            return main(argv) or 0
        except USER_ERRORS as exc:
            print(f"error: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT

    run.cli_main = True  # type: ignore[attr-defined]  # tests check that every entry point has it
    return run


class _DeprecatedAlias(argparse.Action):
    """An old option string: warns, then acts as the option it was renamed to."""

    def __init__(self, option_strings: list[str], dest: str, target: argparse.Action, new: str, **kwargs: Any):
        super().__init__(option_strings, dest, **kwargs)
        self.target, self.new = target, new

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any, option_string: str | None = None) -> None:
        negated = option_string is not None and option_string.startswith("--no-") and option_string not in self._plain
        new = "--no-" + self.new[2:] if negated else self.new
        print(f"warning: {option_string} is deprecated; use {new}", file=sys.stderr)
        self.target(parser, namespace, values, new)

    _plain: tuple[str, ...] = ()


def deprecated_alias(parser: argparse.ArgumentParser, old: str, new: str) -> None:
    """Make `old` a hidden spelling of `parser`'s option `new` that warns with the new name. For a
    `--x` / `--no-x` option both spellings of the old name are kept; `new` may also be a `--no-x`
    spelling (an old `--quiet` as `--no-progress-bar`)."""
    target = parser._option_string_actions[new]
    strings = [old]
    if isinstance(target, argparse.BooleanOptionalAction) and not new.startswith("--no-"):
        strings.append("--no-" + old[2:])
    kwargs: dict[str, Any] = {"nargs": target.nargs, "help": argparse.SUPPRESS, "default": argparse.SUPPRESS}
    if target.nargs != 0:
        kwargs.update(type=target.type, choices=target.choices, metavar=target.metavar)
    if isinstance(target, argparse.BooleanOptionalAction):
        kwargs["nargs"] = 0
    action = parser.add_argument(*strings, dest=target.dest, action=_DeprecatedAlias, target=target, new=new, **kwargs)
    action._plain = (old,)  # type: ignore[attr-defined]
