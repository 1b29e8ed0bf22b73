"""docs/DESIGN.md's seam jerk: one statistic, at the same junction frames, for every row."""

from __future__ import annotations

from pathlib import Path

from cosmo.generate import GenerateConfig, generate


def test_every_row_s_seam_jerk_is_taken_at_the_default_layouts_junctions_when_it_has_none(bandai_dataset_path: Path, models_dir: Path) -> None:
    from benchmarks.lib.generation_metrics import DEFAULT_JUNCTIONS, junctions_of

    clip = generate(GenerateConfig(start="dataset-2_walk_normal_004:30", end="dataset-2_walk_active_004:60", data=bandai_dataset_path,
                                   models=models_dir, seed=0))
    assert tuple(clip.meta["seams"]) == DEFAULT_JUNCTIONS  # the default composition's own junctions
    assert junctions_of(clip.meta, clip.n_frames) == list(DEFAULT_JUNCTIONS)
    assert junctions_of({}, 300) == [1, 31, 151, 181]  # real mocap of 300 frames: the junctions within it
