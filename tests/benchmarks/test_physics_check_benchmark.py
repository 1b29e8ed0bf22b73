"""benchmarks/physics_check.py end to end at its smallest: the first committed pair, one seed, two draws."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.lib.pairs import PROTOCOL, load_pairs
from benchmarks.physics_check import VARIANTS, main

MODELS = Path(__file__).resolve().parents[2] / "models"


def test_it_compares_checked_and_plain_clips_per_variant_and_judge(bandai_dataset_path: Path, models_dir: Path, tmp_path: Path) -> None:
    from cosmo.generate import GenerateConfig, generate
    from imitation.judge import TrackerJudge

    assert main(["--data", str(bandai_dataset_path), "--models", str(models_dir), "--tracker", str(MODELS / "tracker"),
                 "--judge", str(MODELS / "judge"), "--pairs", "1", "--seeds", "1", "--candidates", "2", "--out", str(tmp_path), "--name", "pc_small"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pc_small.json", "pc_small.md"]  # the page under its --name
    record = json.loads((tmp_path / "pc_small.json").read_text())
    assert [c["variant"] for c in record["clips"]] == [label for label, _ in VARIANTS]
    judge = TrackerJudge(MODELS / "judge")
    for c, (_, settings) in zip(record["clips"], VARIANTS):
        assert 0 < c["plain"]["selecting"] <= c["frames"] and len(c["draws"]) >= 1 and 1 <= c["draws"][0] <= 2
        # the check keeps the draw that got furthest, so the selecting tracker never does worse on it
        assert c["checked"]["selecting"] >= c["plain"]["selecting"]
        # the independent figure is the judge's own verdict on the same clip, made again outside the benchmark
        plain = generate(GenerateConfig(start=c["start"], end=c["end"], data=bandai_dataset_path, models=models_dir, seed=c["seed"], **settings))
        assert c["plain"]["independent"] == judge.verdict(plain).frames_tracked
    page = (tmp_path / "pc_small.md").read_text()
    assert "Headline: the independent judge" in page and "2 draws" in page and record["commit"]
    assert record["pairs"] == [[q.start, q.end] for q in load_pairs()[:1]] and record["protocol"] == PROTOCOL
    with pytest.raises(SystemExit):  # a pair count the committed file does not hold
        main(["--pairs", "0", "--out", str(tmp_path / "none")])
    assert not (tmp_path / "none").exists()
