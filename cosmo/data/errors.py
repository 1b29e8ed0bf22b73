"""Exceptions raised by the data layer.

One small hierarchy so callers can catch `MotionDataError` for any bad input,
while each message names the file, key or joint that is wrong and, where there
is a finite set of valid choices, lists them.
"""

from __future__ import annotations

import struct
import zipfile
import zlib

from cosmo.errors import CosmoPhysError

#: What numpy's .npz reader (zipfile underneath) raises on a corrupted or truncated archive: a bad
#: header or size (BadZipFile, ValueError, EOFError, struct.error), a flipped compression method
#: (NotImplementedError) or encryption flag (RuntimeError), a damaged stream (zlib.error), a
#: mangled member name (UnicodeDecodeError, a ValueError; KeyError). The loaders turn these into their named error.
NPZ_READ_ERRORS = (ValueError, OSError, EOFError, zipfile.BadZipFile, NotImplementedError, RuntimeError, zlib.error,
                   struct.error, KeyError)


class MotionDataError(CosmoPhysError):
    """Base class for every bad-input error of the motion data layer."""


class BVHParseError(MotionDataError):
    """A BVH file is malformed (hierarchy, channels or motion block)."""


class AsfAmcParseError(MotionDataError):
    """An ASF skeleton or AMC motion file is malformed."""


class SkeletonMappingError(MotionDataError):
    """A source skeleton cannot be mapped onto the canonical 21 joints."""


class ClipFormatError(MotionDataError):
    """A clip file (.npz) does not follow the docs/DESIGN.md clip format."""


class DatasetError(MotionDataError):
    """A dataset file is malformed, or a clip/frame asked of it does not exist."""
