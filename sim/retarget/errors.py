"""The retargeter's error type."""

from __future__ import annotations


class RetargetError(ValueError):
    """Bad input or settings for retargeting; the message names what is wrong."""
