"""Paths in the records a shipped model carries (config.json, provenance.json), relative to the
repository root, so that no file under models/ names the machine that made it."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any


def repository_root(start: Path) -> Path | None:
    """The nearest folder at or above `start` that holds pyproject.toml (the checkout's root); None
    outside a checkout."""
    start = Path(start).resolve()
    return next((folder for folder in (start, *start.parents) if (folder / "pyproject.toml").is_file()), None)


def relative_paths(record: Any, root: Path) -> Any:
    """`record` (nested dicts and lists of JSON values) with every absolute path string rewritten
    relative to `root` (os.path.relpath: '../shared/mocap/...' for a path beside the checkout), and
    `root`'s own prefix dropped where a path under it sits inside a longer string (a message)."""
    if isinstance(record, dict):
        return {k: relative_paths(v, root) for k, v in record.items()}
    if isinstance(record, list):
        return [relative_paths(v, root) for v in record]
    if isinstance(record, str) and os.path.isabs(record) and not record.startswith("//"):
        return os.path.relpath(record, Path(root).resolve())
    if isinstance(record, str):
        return record.replace(f"{Path(root).resolve()}{os.sep}", "")
    return record
