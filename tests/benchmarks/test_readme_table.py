"""The README's tables are the benchmarks' pages, rendered from their JSON (not copied by hand)."""

from __future__ import annotations

import json
from pathlib import Path

from benchmarks.plausibility.report import readme_table

REPO = Path(__file__).resolve().parents[2]


def test_the_readme_table_is_rendered_from_the_committed_results() -> None:
    record = json.loads((REPO / "benchmarks" / "results" / "physical_plausibility.json").read_text())
    table = readme_table(record)
    assert table.count("\n") == 12 and "| real mocap (D_R walks) |" in table and "| Baseline3, improved variant |" in table
    assert table in (REPO / "README.md").read_text(), "README.md's results table differs from physical_plausibility.json: paste readme_table()"


def test_the_readme_tracker_table_is_rendered_from_the_committed_test_page() -> None:
    from benchmarks.tracker import README_GROUPS
    from benchmarks.tracker import readme_table as tracker_table

    record = json.loads((REPO / "benchmarks" / "results" / "tracker.json").read_text())
    assert record["split"] == "ref"  # the test clips, not the validation takes levers are chosen on
    table = tracker_table(record)
    assert table.count("\n") == len(README_GROUPS) + 1
    assert table in (REPO / "README.md").read_text(), "README.md's tracker table differs from tracker.json: paste benchmarks.tracker.readme_table()"
