"""cosmo.paths: the records shipped under models/ name no path of the machine that made them."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

from cosmo.paths import relative_paths, repository_root

ROOT = Path(__file__).resolve().parents[1]


def test_absolute_paths_become_relative_to_the_root_and_nothing_else_changes(tmp_path: Path) -> None:
    record = {"clips": [str(tmp_path / "data" / "a.npz")], "init": str(tmp_path.parent / "shared" / "x"), "seed": 3,
              "name": "walk", "nested": {"out": str(tmp_path / "runs" / "r"), "rel": "models/tracker", "none": None},
              "error": f"the tracker {tmp_path / 'models' / 'performer'} fell"}
    got = relative_paths(record, tmp_path)
    assert got == {"clips": ["data/a.npz"], "init": "../shared/x", "seed": 3, "name": "walk",
                   "nested": {"out": "runs/r", "rel": "models/tracker", "none": None}, "error": "the tracker models/performer fell"}
    assert repository_root(ROOT / "imitation") == ROOT and repository_root(Path("/")) is None


def strings(record) -> list[str]:
    if isinstance(record, dict):
        return [s for v in record.values() for s in strings(v)]
    if isinstance(record, list):
        return [s for v in record for s in strings(v)]
    return [record] if isinstance(record, str) else []


def test_no_shipped_model_record_holds_an_absolute_path() -> None:
    found = {str(p.relative_to(ROOT)): [s for s in strings(json.loads(p.read_text())) if os.path.isabs(s)]
             for p in sorted((ROOT / "models").rglob("*.json"))}
    assert {k: v[:3] for k, v in found.items() if v} == {}


#: An absolute path in a page: a slash-led path of two or more parts after a space, quote, bracket or backtick.
ABSOLUTE_IN_TEXT = re.compile(r"(?:^|[\s`'\"(=\[])(/(?:[\w.-]+/)+[\w.-]*)", re.MULTILINE)


def test_no_results_page_or_record_holds_an_absolute_path() -> None:
    """Every file under benchmarks/results/ and models/, at any depth: JSON strings and page text."""
    found = {}
    for folder in (ROOT / "benchmarks" / "results", ROOT / "models"):
        for p in sorted(folder.rglob("*")):
            if p.suffix == ".json":
                texts = strings(json.loads(p.read_text()))
                hits = [s for s in texts if os.path.isabs(s)] + [m for s in texts for m in ABSOLUTE_IN_TEXT.findall(s)]
            elif p.suffix in (".md", ".csv", ".txt"):
                hits = ABSOLUTE_IN_TEXT.findall(p.read_text())
            else:
                continue
            if hits:
                found[str(p.relative_to(ROOT))] = hits[:3]
    assert found == {}


def test_the_text_check_finds_an_absolute_path() -> None:
    assert ABSOLUTE_IN_TEXT.findall("made in `/work/fc2/runs` from mm/frame and F/mg") == ["/work/fc2/runs"]
    assert ABSOLUTE_IN_TEXT.findall("skate 3.1 mm/frame, 30 samples/s") == []
