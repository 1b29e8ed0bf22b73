"""The imitation-learning benchmark: PPO from scratch on real clips and on COSMO's generated one."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks.imitation_learning import GENERATED, GENERATED_SEED, main, source_clip
from benchmarks.lib.pairs import load_pairs


def test_the_generated_row_is_cosmos_sequence_for_the_first_committed_pair(bandai_dataset_path: Path, models_dir: Path) -> None:
    from cosmo.generate import GenerateConfig, generate

    args = argparse.Namespace(data=bandai_dataset_path, models=models_dir, mocap=None)
    name, clip = source_clip(GENERATED, args)
    pair = load_pairs()[0]
    assert pair.start in name and pair.end in name and clip.n_frames == 480
    again = generate(GenerateConfig(start=pair.start, end=pair.end, data=bandai_dataset_path, models=models_dir, seed=GENERATED_SEED))
    np.testing.assert_array_equal(clip.positions, again.positions)
    with pytest.raises(ValueError, match=r"unknown clip 'jump'.*\['walk', 'run', 'cosmo'\]"):
        source_clip("jump", args)


@pytest.mark.slow
def test_a_tiny_run_trains_the_generated_clip_from_scratch_and_reports_it(bandai_dataset_path: Path, models_dir: Path, tmp_path: Path) -> None:
    main(["--clips", GENERATED, "--timesteps", "256", "--envs", "2", "--eval-every", "128", "--rsi-episodes", "1",
          "--checkpoint-every", "256", "--data", str(bandai_dataset_path), "--models", str(models_dir),
          "--out", str(tmp_path / "out"), "--work", str(tmp_path / "work")])
    record = json.loads((tmp_path / "out" / "imitation_learning.json").read_text())
    row = record["results"][GENERATED]
    assert row["frames"] == 480 and row["timesteps"] >= 256 and 0.0 <= row["final_from_start"]["normalized_return"] <= 1.0
    assert (tmp_path / "work" / GENERATED / "config.json").is_file()  # trained from scratch in its own run folder
    assert f"| {GENERATED} (`COSMO, " in (tmp_path / "out" / "imitation_learning.md").read_text()
