"""benchmarks/physics_check.py end to end at its smallest: the demo's pair, one seed, two draws."""

from __future__ import annotations

import json
from pathlib import Path

from benchmarks.physics_check import VARIANTS, main

TRACKER = Path(__file__).resolve().parents[2] / "models" / "tracker"


def test_it_compares_checked_and_plain_clips_per_variant_and_judge(bandai_dataset_path: Path, models_dir: Path, tmp_path: Path) -> None:
    assert main(["--data", str(bandai_dataset_path), "--models", str(models_dir), "--tracker", str(TRACKER), "--judge", str(TRACKER),
                 "--pairs", "0", "--seeds", "1", "--candidates", "2", "--out", str(tmp_path)]) == 0
    record = json.loads((tmp_path / "physics_check.json").read_text())
    assert [c["variant"] for c in record["clips"]] == [label for label, _ in VARIANTS]
    for c in record["clips"]:
        assert c["plain"]["selecting"] == c["plain"]["independent"]  # the same policy judging twice agrees
        assert 0 < c["plain"]["selecting"] <= c["frames"] and len(c["draws"]) >= 1 and 1 <= c["draws"][0] <= 2
        # the check keeps the draw that got furthest, so the selecting tracker never does worse on it
        assert c["checked"]["selecting"] >= c["plain"]["selecting"]
    page = (tmp_path / "physics_check.md").read_text()
    assert "--physics-check, 2 draws" in page and record["commit"]
