"""experiments/reference_smoothness.py: the velocity-term ceiling compares like with like, and the
high-frequency share tells smooth motion from jittery motion."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from experiments.reference_smoothness import (
    PARTS,
    RECIPES,
    clip_row,
    high_frequency_share,
    hinge_parts,
    hinge_velocities,
    hinge_velocity_dofs,
    main,
)
from imitation.library import ClipFilter, gather_clips, retarget_all
from imitation.reward import RewardConfig
from sim.humanoid import load_model


def test_the_high_frequency_share_is_small_for_smooth_motion_and_large_for_jitter() -> None:
    t = np.arange(300) / 30.0
    smooth = np.stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * 0.5 * t), 0.1 * t], axis=-1)[:, None, :]
    jitter = smooth + np.random.default_rng(0).normal(0, 0.01, smooth.shape)
    assert high_frequency_share(smooth, 1.0) < 0.05
    assert high_frequency_share(jitter, 1.0) > 0.4


@pytest.mark.slow
def test_the_reference_velocities_are_recomputed_as_the_retargeting_stored_them(ref_walk) -> None:
    model = load_model()
    dofs = hinge_velocity_dofs(model)
    assert len(dofs) == 48
    np.testing.assert_allclose(hinge_velocities(model, np.asarray(ref_walk.qpos), ref_walk.fps, dofs), np.asarray(ref_walk.qvel)[:, dofs], atol=1e-6)


@pytest.mark.slow
def test_almost_no_smoothing_reaches_the_ceiling_and_a_frame_of_it_does_not(ref_walk) -> None:
    model = load_model()
    dofs, k_v = hinge_velocity_dofs(model), RewardConfig().velocity_scale
    assert clip_row(model, ref_walk, 0.05, k_v, dofs)["velocity_term_ceiling"] > 0.99
    row = clip_row(model, ref_walk, 1.0, k_v, dofs)
    assert 0.0 < row["velocity_term_ceiling"] < 0.99 and 0.0 < row["high_frequency_share_source"] < 1.0


@pytest.mark.slow
def test_every_hinge_has_a_body_part() -> None:
    parts = hinge_parts(load_model())
    assert len(parts) == 48 and set(parts) == set(PARTS) and (parts == "toes").sum() == 2


@pytest.mark.slow
def test_toes_that_ease_back_leave_less_of_the_gap_to_the_toes(bandai_dataset_path: Path) -> None:
    """On a real held-out walk the default toes (snapping back at lift-off) carry a large share of
    the reference's high-frequency hinge velocity; toes that ease back carry less, and the ceiling rises."""
    model = load_model()
    dofs, k_v = hinge_velocity_dofs(model), RewardConfig().velocity_scale
    source = gather_clips([bandai_dataset_path], ClipFilter(content=("walk",), split="ref"))[:1]
    rows = {r: clip_row(model, retarget_all(source, retarget_config=c)[0][1], 1.0, k_v, dofs) for r, c in RECIPES.items()}
    snapping, easing = rows.values()
    assert snapping["gap_share_by_part"]["toes"] > 0.3
    assert easing["gap_share_by_part"]["toes"] < snapping["gap_share_by_part"]["toes"] - 0.1
    assert easing["velocity_term_ceiling"] > snapping["velocity_term_ceiling"]


@pytest.mark.slow
def test_the_benchmark_writes_its_page(bandai_dataset_path: Path, tmp_path: Path) -> None:
    assert main(["--data", str(bandai_dataset_path), "--every", "11", "--out", str(tmp_path)]) == 0
    record = json.loads((tmp_path / "reference_smoothness.json").read_text())
    assert list(record["recipes"]) == list(RECIPES) and all(len(r) == 2 for r in record["recipes"].values())
    page = (tmp_path / "reference_smoothness.md").read_text()
    assert "| all | 2 |" in page and "toes ease back" in page
    with pytest.raises(SystemExit, match="--sigma-frames must be > 0"):
        main(["--data", str(bandai_dataset_path), "--sigma-frames", "0"])
