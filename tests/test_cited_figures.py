"""The figures the README and docs/results.md cite come from the results they cite (issue: numbers from the JSON).

A paragraph (a table too) that names a results page (a link to, or a `path` of, a page under benchmarks/results/ or
experiments/results/), or that sits in a section (under a heading) that names one, may quote only figures
those pages show or their JSON holds: a figure copied by hand
from a run that was never committed, or left behind when the page was regenerated, fails here. A figure is
supported when it appears in the page's text, or when a number of its JSON (or that number x 100 for a
share, x 1000 or / 1000 for a unit) rounds to it at the decimals quoted. Numbers that name things rather
than measure them (stage 5, Fig 9, seed 0, protocol 2, a 31-joint rig) and everything in code spans are not
figures. A paragraph in a section that names no results page is not checked."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ("README.md", "docs/results.md")

PAGE = re.compile(r"(?:\]\(|`)((?:\.\./)?(?:benchmarks|experiments)/results/[\w/.-]+?\.md)[)`]")
NUMBER = re.compile(r"(?<![\w.])[-+]?\d+(?:,\d{3})*(?:\.\d+)?(?![\w])")
NAMING = re.compile(r"(?i)\b(?:fig\.?|figure|stages?|issue|items?|section|protocol|seeds?|pairs?|pair file|commit|rounds?)\s+"
                    r"\d+(?:\s*(?:-|to|and|,|/)\s*\d+)*|\b\d+-(?:joint|frame|bone|body|s|m|cm|fps)\b")
SCALES = (1.0, 100.0, 1000.0, 0.001)


def json_numbers(value, out: list[float]) -> list[float]:
    """Every number in a JSON value, those inside its strings too."""
    if isinstance(value, dict):
        for v in value.values():
            json_numbers(v, out)
    elif isinstance(value, list):
        for v in value:
            json_numbers(v, out)
    elif isinstance(value, bool):
        pass
    elif isinstance(value, (int, float)):
        out.append(abs(float(value)))
    elif isinstance(value, str):
        out.extend(abs(float(n.replace(",", ""))) for n in NUMBER.findall(value))
    return out


def supported(figure: str, text: str, numbers: list[float]) -> bool:
    bare = figure.lstrip("+-")
    if re.search(r"(?<![\w.])[-+]?" + re.escape(bare) + r"(?![\w])", text) or bare.replace(",", "") in text:
        return True
    value = float(bare.replace(",", ""))
    decimals = len(bare.split(".")[1]) if "." in bare else 0
    return any(round(x * s, decimals) == value for x in numbers for s in SCALES)


def pages_named(block: str, doc: Path) -> list[Path]:
    """The results pages `block` links to or names, that exist."""
    pages = []
    for target in PAGE.findall(block):
        path = (doc.parent / target).resolve() if target.startswith("..") else (ROOT / target)
        if path.is_file() and path not in pages:
            pages.append(path)
    return pages


def sections(doc: Path) -> list[list[str]]:
    """The paragraphs of `doc`, grouped by heading."""
    out: list[list[str]] = [[]]
    for block in re.split(r"\n\s*\n", doc.read_text()):
        if block.lstrip().startswith("#"):
            out.append([])
        out[-1].append(block)
    return out


def unsupported(doc: Path) -> list[str]:
    """'figure (pages): context' for every figure of `doc` that the pages its paragraph and its section name
    do not support."""
    out = []
    for section in sections(doc):
        in_section = [p for block in section for p in pages_named(block, doc)]
        for paragraph in section:
            if paragraph.lstrip().startswith(("```", "#")):
                continue  # code is not prose, headings name things
            pages = list(dict.fromkeys(pages_named(paragraph, doc) + in_section))
            if not pages:
                continue
            text = "".join(p.read_text() for p in pages)
            numbers: list[float] = []
            for p in pages:
                if p.with_suffix(".json").is_file():
                    json_numbers(json.loads(p.with_suffix(".json").read_text()), numbers)
            prose = NAMING.sub(" ", re.sub(r"\]\([^)]*\)", "]", re.sub(r"`[^`]*`", " ", paragraph)))
            for figure in NUMBER.findall(prose):
                if not supported(figure, text, numbers):
                    at = prose.find(figure)
                    out.append(f"{figure} ({', '.join(p.name for p in pages)}): ...{prose[max(0, at - 50):at + 20]!r}")
    return out


@pytest.mark.parametrize("name", DOCS)
def test_every_figure_a_paragraph_quotes_is_on_the_page_it_cites(name: str) -> None:
    assert unsupported(ROOT / name) == []


def test_a_figure_the_page_does_not_hold_is_caught(tmp_path: Path) -> None:
    page = ROOT / "benchmarks" / "results" / "tracker.md"
    shown = re.search(r"\| (\d+\.\d{3}) \|", page.read_text()).group(1)  # a figure the page shows
    doc = tmp_path / "doc.md"
    link = "`benchmarks/results/tracker.md`"
    doc.write_text(f"# Tracker\n\nThe tracker scores {shown} ({link}).\n\nIn the same section it also scores 0.123456.\n\n"
                   "# Elsewhere\n\nA section that cites no page: 0.987654.\n")
    assert [m.split(" ")[0] for m in unsupported(doc)] == ["0.123456"]
