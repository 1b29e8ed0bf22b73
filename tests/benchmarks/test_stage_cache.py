"""The plausibility stages' cache entries are sealed: a truncated or corrupted entry is detected
and recomputed, never read as a result."""

from __future__ import annotations

import json
from pathlib import Path

from benchmarks.plausibility.stages import read_json, write_json


def test_a_sealed_result_reads_back_and_a_damaged_one_does_not(tmp_path: Path) -> None:
    data = tmp_path / "retargeted.npz"
    data.write_bytes(b"the clip's bytes")
    path = tmp_path / "metrics.json"
    write_json(path, {"retargeted": str(data), "kinematic": {"skate": 1.5}}, (data,))
    assert read_json(path) == {"retargeted": str(data), "kinematic": {"skate": 1.5}}
    assert read_json(tmp_path / "missing.json") is None
    text = path.read_text()
    path.write_text(text[: len(text) // 2])  # truncated
    assert read_json(path) is None
    path.write_text(text.replace("1.5", "2.5"))  # the record edited: its seal no longer matches
    assert read_json(path) is None
    path.write_text(text)
    data.write_bytes(b"the clip's bytes, corrupted")  # a file it vouches for changed
    assert read_json(path) is None
    data.unlink()
    assert read_json(path) is None
    path.write_text(json.dumps({"retargeted": "old format, unsealed"}))
    assert read_json(path) is None
