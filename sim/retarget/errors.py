"""The retargeter's error type."""

from __future__ import annotations

from cosmo.errors import CosmoPhysError


class RetargetError(CosmoPhysError, ValueError):
    """Bad input or settings for retargeting; the message names what is wrong."""
