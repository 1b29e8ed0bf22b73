"""Content/style labels of a source file.

Bandai Namco files carry a JSON beside them (`{"content": i, "style": j}`)
whose indices name lines of `cfg/content_label.txt` and `cfg/style_label.txt`
(looked for beside the file and one folder up). Otherwise labels come from the
file name: `dataset-N_{content}_{style}_{take}` is read as such; any other
name gives its alphabetic parts as content (`12_01_walk` -> `walk`) and
style `unlabelled`.
"""

from __future__ import annotations

import json
import re
from functools import lru_cache
from pathlib import Path

from cosmo.data.errors import MotionDataError

UNLABELLED = "unlabelled"
_PREFIX = re.compile(r"^dataset-\d+_")
_BANDAI_NAME = re.compile(r"^dataset-\d+_(?P<content>[^_]+)_(?P<style>[^_]+)_(?P<take>\d+)$")


@lru_cache(maxsize=64)
def _label_names(cfg_dir: Path, kind: str) -> tuple[str, ...] | None:
    f = cfg_dir / f"{kind}_label.txt"
    if not f.is_file():
        return None
    return tuple(_PREFIX.sub("", line.strip()) for line in f.read_text().splitlines() if line.strip())


def _from_json(path: Path, label_file: Path) -> tuple[str, str]:
    try:
        raw = json.loads(label_file.read_text())
        ci, si = int(raw["content"]), int(raw["style"])
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise MotionDataError(f"{label_file}: label file must be {{'content': int, 'style': int}} ({exc})") from exc
    for cfg in (path.parent / "cfg", path.parent.parent / "cfg"):
        contents, styles = _label_names(cfg, "content"), _label_names(cfg, "style")
        if contents is not None and styles is not None:
            if not (0 <= ci < len(contents) and 0 <= si < len(styles)):
                raise MotionDataError(
                    f"{label_file}: label index out of range (content {ci} of {len(contents)}, style {si} of {len(styles)})"
                )
            return contents[ci], styles[si]
    return f"content_{ci}", f"style_{si}"


def labels_for(path: str | Path) -> tuple[str, str]:
    """(content, style) of a motion file."""
    path = Path(path)
    label_file = path.with_suffix(".json")
    if label_file.is_file():
        return _from_json(path, label_file)
    m = _BANDAI_NAME.match(path.stem)
    if m:
        return m["content"], m["style"]
    words = [t for t in re.split(r"[_\-\s]+", path.stem) if t and not t.isdigit()]
    return ("_".join(words) if words else UNLABELLED), UNLABELLED
