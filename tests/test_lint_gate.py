"""The complexity gate (pyproject.toml, run by scripts/test.sh's `ruff check .`) is on, at its limits,
and nothing is excused from it."""

from __future__ import annotations

import re
import subprocess
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_gate_is_selected_at_15_branches_and_50_statements() -> None:
    lint = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["ruff"]["lint"]
    assert {"C90", "PLR0915"} <= set(lint["select"])
    assert lint["mccabe"]["max-complexity"] == 15 and lint["pylint"]["max-statements"] == 50


def test_no_file_excuses_itself_from_the_gate() -> None:
    files = subprocess.run(["git", "ls-files", "*.py"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    suppression = re.compile("no" + r"qa:[^\n]*(C90|PLR0915)")  # (spelt in two so that this file does not match itself)
    excused = [f for f in files if suppression.search((ROOT / f).read_text())]
    assert excused == []
    assert not any(re.search(r"#\s*fmt:\s*(skip|off)", (ROOT / f).read_text()) for f in files)  # ruff format is not run
