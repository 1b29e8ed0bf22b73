"""Errors of the imitation stage, each naming what is wrong and what would be valid."""

from __future__ import annotations

from cosmo.errors import CosmoPhysError


class ImitationError(CosmoPhysError, ValueError):
    """Base class: bad input to the tracking environment, training or evaluation."""


class ImitationConfigError(ImitationError):
    """A configuration value out of range, or an unknown configuration key."""


class ClipTooShortError(ImitationError):
    """The clip has fewer frames than the observation horizon needs."""


class RunFolderError(ImitationError):
    """A run folder that does not exist or lacks the files a finished or resumable run has."""
