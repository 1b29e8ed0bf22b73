"""The root of every error the project raises for bad input.

`CosmoPhysError` is the one base: the data layer's `MotionDataError` (cosmo.data.errors), the config
readers' `ConfigError` (cosmo.dataclass_cli), the retargeter's `RetargetError`, the viewer's
`RenderError` and the imitation stage's `ImitationError` all derive from it (some also from the
built-in class callers have long caught: ValueError, RuntimeError). Every `python -m` entry point runs
its `main` through `cosmo.cli.cli_main`, which turns one of these into `error: <message>` and exit 2.
This module is the lowest layer: it imports nothing of the project, so sim/ and imitation/ may use it.
"""

from __future__ import annotations


class CosmoPhysError(Exception):
    """Base class of every bad-input error of the project; the message names what is wrong."""


class ConfigError(CosmoPhysError, ValueError):
    """An unknown key or a wrongly typed value in a config dict (cosmo.dataclass_cli.from_dict's
    default error), or a setting out of range."""
