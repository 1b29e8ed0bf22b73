"""experiments/throughput_ceiling.py's parts: reference states, the physics alone in one and in two
processes, and the ceiling's arithmetic."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosmo.data.clip import save_clip
from experiments.throughput_ceiling import ceiling_samples_per_s, parallel_physics, physics_seconds_per_step, reference_states
from imitation.clip_source import clip_from_motion_file, ensure_retargeted
from imitation.env import TrackingEnv


@pytest.fixture(scope="module")
def walk_path(bandai_dir: Path, tmp_path_factory) -> Path:
    clip = ensure_retargeted(clip_from_motion_file(bandai_dir / "dataset-2_walk_normal_001.bvh"))
    return save_clip(tmp_path_factory.mktemp("ceiling") / "walk.npz", clip)


@pytest.mark.slow
def test_the_physics_is_stepped_from_states_along_the_clip(walk_path: Path) -> None:
    env = TrackingEnv(clip_path=walk_path)
    states = reference_states(env, 12)
    assert len(states) == 12 and all(q.shape == (env.model.nq,) and v.shape == (env.model.nv,) for q, v in states)
    roots = np.array([q[:2] for q, _ in states])
    assert np.linalg.norm(roots[-1] - roots[0]) > 1.0  # spread over the walk, not one frame repeated
    env.data.qpos[:], env.data.qvel[:] = states[3]
    physics_seconds_per_step(env, states[3:4], repeats=1)
    once = env.data.qpos.copy()
    physics_seconds_per_step(env, states[3:4], repeats=1)
    np.testing.assert_array_equal(env.data.qpos, once)  # every pass starts from the state, not where the last ended
    times = parallel_physics(walk_path, 2, 6, 1)
    assert len(times) == 2 and all(t > 0.0 for t in times)


def test_the_ceiling_is_the_physics_over_the_cores_then_the_update() -> None:
    assert ceiling_samples_per_s(0.5e-3, 2.0, 0.25e-3) == pytest.approx(2000.0)
    assert ceiling_samples_per_s(0.5e-3, 1.0, 0.0) == pytest.approx(2000.0)
    assert ceiling_samples_per_s(0.6e-3, 1.5, 0.3e-3) < ceiling_samples_per_s(0.6e-3, 2.0, 0.3e-3)


def test_the_clean_up_probe_names_an_unknown_part(capsys) -> None:
    from experiments.cleanup_probe import main

    with pytest.raises(SystemExit, match="bogus|^2$"):
        main(["--parts", "warp,bogus"])
    assert "unknown clean-up part(s) ['bogus']; choose from ['warp', 'trunk', 'smooth', 'seams', 'bones', 'feet']" in capsys.readouterr().err
