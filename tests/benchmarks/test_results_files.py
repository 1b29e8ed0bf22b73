"""Results files: provenance in every header, atomic writes, clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.common import header, write_results


def test_header_says_which_code_made_the_results() -> None:
    h = header()
    assert h["commit"] != "unknown" and isinstance(h["uncommitted_changes"], bool)
    assert h["commit"].endswith("+ uncommitted changes") == h["uncommitted_changes"]


def test_results_are_written_whole_or_not_at_all(tmp_path: Path) -> None:
    j, m = write_results("study", {"x": 1}, "# study", tmp_path)
    assert json.loads(j.read_text()) == {"x": 1} and m.read_text() == "# study\n"
    with pytest.raises(TypeError):  # a record that cannot be serialised: the old files stay whole
        write_results("study", {"x": object.__new__(type("Bad", (), {"__str__": None}))}, "# new", tmp_path)
    assert json.loads(j.read_text()) == {"x": 1} and m.read_text() == "# study\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.json", "study.md"]


def test_an_unwritable_results_folder_is_a_clear_error(tmp_path: Path) -> None:
    blocker = tmp_path / "results"
    blocker.write_text("a file where the folder should be")
    with pytest.raises(OSError, match=f"cannot write the results of study into {blocker}"):
        write_results("study", {"x": 2}, "# new", blocker)
    assert blocker.read_text() == "a file where the folder should be"
