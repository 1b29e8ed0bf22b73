"""The README is a user's guide: short, every command it names exists, its links resolve, and no
commit hash or date in it (history goes to CHANGELOG.md and docs/)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_the_readme_is_at_most_12000_characters() -> None:
    assert len(README) <= 12_000


def test_every_python_m_command_and_script_it_names_exists() -> None:
    modules = set(re.findall(r"python -m ([a-z_]+(?:\.[a-z_]+)+)", README))
    assert {"cosmo.generate", "imitation.generate", "imitation.train", "imitation.evaluate", "sim.retarget", "sim.play"} <= modules
    assert [m for m in sorted(modules) if importlib.util.find_spec(m) is None] == []
    scripts = set(re.findall(r"((?:benchmarks|scripts)/[\w/]+\.(?:py|sh))", README))
    assert scripts and [s for s in sorted(scripts) if not (ROOT / s).is_file()] == []


def test_its_links_resolve_and_it_cites_no_commit_or_date() -> None:
    links = [target for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README) if not target.startswith("http")]
    assert links and [t for t in links if not (ROOT / t).exists()] == []
    assert not re.search(r"\b20\d\d-\d\d-\d\d\b", README)
    assert not re.search(r"`[0-9a-f]{7,40}`", README)
