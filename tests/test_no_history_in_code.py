"""Code, docstrings and --help say what a thing does and its unit; the story of a decision (dates,
commit hashes, "the rule of commit ...") lives in docs/experiments, CHANGELOG.md and git."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ISO_DATE = re.compile(r"\b20\d\d-[01]\d-[0-3]\d\b")
COMMIT = re.compile(r"\bcommits? `?[0-9a-f]{7,40}\b|`[0-9a-f]{7,40}`")


@pytest.mark.parametrize("package", ["cosmo", "sim", "imitation"])
def test_no_date_or_commit_hash_in_the_code(package: str) -> None:
    found = [f"{p.relative_to(ROOT)}:{n}: {line.strip()[:80]}" for p in sorted((ROOT / package).rglob("*.py"))
             for n, line in enumerate(p.read_text().splitlines(), 1) if ISO_DATE.search(line) or COMMIT.search(line)]
    assert found == []


def test_the_patterns_find_what_they_are_for() -> None:
    assert ISO_DATE.search("measured 2026-12-18") and COMMIT.search("the rule of commit 6aecf44") and COMMIT.search("at `9eb2f12`")
    assert not ISO_DATE.search("rl_model_20000_steps") and not COMMIT.search("sha256:deadbeef")
