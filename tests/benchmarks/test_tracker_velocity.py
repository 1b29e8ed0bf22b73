"""experiments/tracker_velocity.py: both velocity estimators compare like with like, and the page is written."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from experiments.reference_smoothness import PARTS, hinge_parts, hinge_velocity_dofs
from experiments.tracker_velocity import ESTIMATORS, main, part_errors
from sim.humanoid import load_model


def test_a_simulation_on_the_reference_has_no_error_and_intra_step_noise_only_shows_instantaneously(ref_walk) -> None:
    model = load_model()
    qpos, qvel = np.asarray(ref_walk.qpos), np.asarray(ref_walk.qvel)
    exact = part_errors(model, qpos, qvel, qvel, ref_walk.fps, 0.1)
    for name in ESTIMATORS:
        assert sum(exact[name]["error_by_part"].values()) < 1e-9 and exact[name]["velocity_term"] > 1 - 1e-9
    # velocity noise inside the control step (the positions still on the reference), on the ankles only
    ankles = hinge_velocity_dofs(model)[hinge_parts(model) == "ankles"]
    assert len(ankles) == 6
    noisy = qvel.copy()
    noisy[:, ankles] += np.random.default_rng(0).normal(0, 2.0, (len(qvel), 6))
    rows = part_errors(model, qpos, noisy, qvel, ref_walk.fps, 0.1)
    inst, step = rows["instantaneous"]["error_by_part"], rows["control-step"]["error_by_part"]
    assert set(inst) == set(PARTS) and sum(step.values()) < 1e-9
    assert inst["ankles"] > 10.0 and all(inst[p] == 0.0 for p in PARTS if p != "ankles")
    assert rows["instantaneous"]["velocity_term"] < 0.5


@pytest.mark.slow
def test_the_benchmark_writes_its_page(bandai_dataset_path: Path, models_dir: Path, tmp_path: Path) -> None:
    assert main(["--data", str(bandai_dataset_path), "--tracker", str(models_dir / "tracker"), "--every", "21",
                 "--work", str(tmp_path / "work"), "--out", str(tmp_path)]) == 0
    record = json.loads((tmp_path / "tracker_velocity.json").read_text())
    ((name, row),) = record["per_clip"].items()
    assert set(ESTIMATORS) <= set(row) and row["frames"] > 1
    assert "| control-step |" in (tmp_path / "tracker_velocity.md").read_text()
    # independently: the env's own reward, stepped again with the same tracker, gives the instantaneous velocity term
    from imitation.env import TrackingEnv
    from imitation.evaluate import load_policy

    policy = load_policy(models_dir / "tracker")
    env = TrackingEnv(clip_path=tmp_path / "work" / "clips.npz", config=policy.train_config.env.for_evaluation())
    obs, _ = env.reset(options={"clip": env.clip_names.index(name), "start_frame": 0})
    velocity_terms, done = [], False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        velocity_terms.append(info["reward_velocity"])
        done = terminated or truncated
    env.close()
    assert row["instantaneous"]["velocity_term"] == pytest.approx(np.mean(velocity_terms), abs=1e-6)
    assert row["normalized_return"] == pytest.approx(info["tracking"]["normalized_return"], abs=1e-9)
