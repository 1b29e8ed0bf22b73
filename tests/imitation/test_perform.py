"""imitation.perform: the closed loop's parts against hand-made cases, its command on the shipped models."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from cosmo.data.clip import load_clip
from cosmo.data.skeletons import CANONICAL_PARENTS
from cosmo.errors import ConfigError
from cosmo.generate import GenerateConfig, setup
from cosmo.models.transition import CONTEXT
from imitation.perform import PerformConfig, plan_path
from imitation.perform.__main__ import main
from imitation.perform.skeleton import blended_fill, onto_reference, rotated

REPO = Path(__file__).resolve().parents[2]
START, END = "dataset-2_walk_normal_004:30", "dataset-2_walk_active_004:60"


def bones(pos: np.ndarray) -> np.ndarray:
    parents = np.asarray(CANONICAL_PARENTS)
    child = np.flatnonzero(parents >= 0)
    return np.linalg.norm(pos[:, child] - pos[:, parents[child]], axis=-1)


def rot_z(deg: float) -> np.ndarray:
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


@pytest.fixture(scope="module")
def frames() -> tuple[np.ndarray, np.ndarray]:
    """A real composition's frames (the reference) and the humanoid's bodies at its retargeting."""
    from imitation.clip_source import ensure_retargeted
    from sim import humanoid
    from sim.retarget.kinematics import body_positions

    s = setup(GenerateConfig(start=START, end=END, refs=2, models=REPO / "models"))
    composer = s.composer()
    composition = composer.realize(composer.draw(np.random.default_rng(0)))
    from cosmo.data.clip import Clip

    clip = ensure_retargeted(Clip(composition.positions[:40].astype(np.float32), 30.0, "cosmo", {}))
    return clip.positions.astype(np.float64), body_positions(humanoid.load_model(scene=True), clip.qpos)


def test_rotated_takes_a_onto_b_and_keeps_angles() -> None:
    rng = np.random.default_rng(0)
    a, b, u = (v / np.linalg.norm(v, axis=1, keepdims=True) for v in rng.normal(size=(3, 50, 3)))
    np.testing.assert_allclose(rotated(a, a, b), b, atol=1e-12)
    np.testing.assert_allclose(np.sum(rotated(u, a, b) * b, axis=1), np.sum(u * a, axis=1), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(rotated(u, a, b), axis=1), 1.0, atol=1e-12)


def test_a_perfect_tracker_maps_onto_the_reference_itself(frames) -> None:
    ref, body = frames
    np.testing.assert_allclose(onto_reference(ref, body, body, 1.07), ref, atol=1e-9)


def test_a_performed_pose_keeps_the_bones_and_turns_as_the_humanoid_turned(frames) -> None:
    ref, body = frames
    pelvis = body[:, :1]
    turned = pelvis + (body - pelvis) @ rot_z(30.0).T + np.array([0.2, -0.1, 0.0])  # the whole body turned 30 deg about its pelvis, moved
    mapped = onto_reference(ref, turned, body, 2.0)
    np.testing.assert_allclose(bones(mapped), bones(ref), atol=1e-9)  # the reference's bone lengths, not the humanoid's
    np.testing.assert_allclose(mapped[:, 0] - ref[:, 0], np.broadcast_to([0.1, -0.05, 0.0], (len(ref), 3)), atol=1e-9)  # over the scale
    # on the humanoid's own skeleton (the reference its bodies, scale 1) the performed pose comes back exactly
    np.testing.assert_allclose(onto_reference(body, turned, body, 1.0), turned, atol=1e-9)
    assert np.abs(bones(ref) - bones(body)).max() > 0.01  # (the two skeletons differ: the first check is not the second)


def test_a_refilled_transition_leaves_the_context_without_a_jump() -> None:
    rng = np.random.default_rng(1)
    context = np.cumsum(rng.normal(0, 0.01, (CONTEXT, 21, 3)), axis=0)
    fill = context[-1] + 0.2 + np.cumsum(rng.normal(0, 0.01, (20, 21, 3)), axis=0)
    out = blended_fill(fill, context, 8)
    np.testing.assert_allclose(out[0], 2 * context[-1] - context[-2], atol=1e-12)
    np.testing.assert_array_equal(out[8:], fill[8:])
    offsets = np.linalg.norm(out - fill, axis=-1).mean(axis=1)
    assert np.all(np.diff(offsets[:9]) < 0), offsets.round(3)  # fades out


def test_the_composer_plans_a_gap_from_the_state_reached() -> None:
    s = setup(GenerateConfig(start=START, end=END, refs=2, models=REPO / "models"))
    composer = s.composer()
    plan = composer.draw(np.random.default_rng(3))
    plain = composer.realize(plan)
    seams = plain.meta["seams"]
    r1_end, gap1 = seams[2] - 1, slice(seams[2], seams[3])
    reached = plain.positions[r1_end - CONTEXT + 1 : r1_end + 1] + np.array([0.0, 0.25, 0.0])
    moved = composer.realize(plan, {1: reached})
    after = plain.positions[seams[3] : seams[3] + CONTEXT]
    np.testing.assert_allclose(moved.positions[gap1], s.transition.fill(reached, after, gap1.stop - gap1.start), atol=1e-9)
    elsewhere = np.ones(len(plain.positions), bool)
    elsewhere[gap1] = False
    np.testing.assert_array_equal(moved.positions[elsewhere], plain.positions[elsewhere])
    assert np.abs(moved.positions[gap1] - plain.positions[gap1]).max() > 0.05
    with pytest.raises(ConfigError, match=r"gaps 1\.\.2 .*got gap 0"):
        composer.realize(plan, {0: reached})
    with pytest.raises(ConfigError, match=r"gap 1 must be \(5, 21, 3\)"):
        composer.realize(plan, {1: reached[:3]})


def test_perform_config_refuses_what_cannot_work() -> None:
    with pytest.raises(ValueError, match="--candidates must be >= 1"):
        PerformConfig(candidates=0)
    with pytest.raises(ValueError, match="--replan-every-frames must be >= 0"):
        PerformConfig(replan_every_frames=-1)
    with pytest.raises(ValueError, match="--goal-root-m must be > 0"):
        PerformConfig(goal_root_m=0.0)
    with pytest.raises(ValueError, match=r"--follow-lag must be in \[0, 1\]"):
        PerformConfig(follow_lag=1.5)
    with pytest.raises(ValueError, match=r"--cleanup-off: unknown clean-up part\(s\) \['wrap'\]"):
        PerformConfig(cleanup_off=("wrap",))
    with pytest.raises(ValueError, match="--termination-distance-m must be > 0, got -1"):
        PerformConfig(termination_distance_m=-1.0)


def test_the_plan_goes_beside_the_output() -> None:
    assert plan_path(Path("out/walk.npz")) == Path("out/walk.plan.npz")


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--tracker", "no/such/run"], "no/such/run"),
        (["--end-offset-m", "100,0"], "cannot be covered"),
        (["--start", "CORRUPT:10"], "corrupt.npz"),
    ],
)
def test_bad_requests_are_refused_by_name_and_nothing_is_written(tmp_path, capsys, extra, message) -> None:
    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(b"PK\x03\x04 not a clip")
    extra = [e.replace("CORRUPT", str(corrupt)) for e in extra]
    out = tmp_path / "p.npz"
    args = ["--models", str(REPO / "models"), "--start", START, "--end", END, "--refs", "2", "--out", str(out), *extra]
    assert main(args) == 2
    assert message in capsys.readouterr().err
    assert not out.exists() and not plan_path(out).exists()


@pytest.fixture(scope="module")
def performed(tmp_path_factory) -> list[Path]:
    """One short request performed twice (the same seed)."""
    outs = []
    for n in range(2):
        out = tmp_path_factory.mktemp(f"perform{n}") / "p.npz"
        args = ["--models", str(REPO / "models"), "--start", START, "--end", END, "--refs", "2", "--content", "walk",
                "--jitter-m", "0", "--seed", "0", "--candidates", "4", "--backtracks", "1", "--out", str(out)]
        outs.append((main(args), out))
    return outs


@pytest.mark.slow
def test_a_short_walking_request_is_performed_whole(performed) -> None:
    code, out = performed[0]
    record = load_clip(out).meta["performed"]
    assert code == 0 and record["whole"], record["history"]
    assert record["frames_performed"] == record["frames_requested"] == 330
    goal = record["goal_error"]
    assert goal["root_m"] <= 0.3 and goal["heading_deg"] <= 15.0  # the bounds the last piece was accepted within
    # the record adds up: every redraw is an attempt, and each piece's deviation is measured
    assert record["attempts"] >= 3 and record["redraws"] <= record["attempts"]
    assert all(p["root_relative_mpjpe_mm"] > 0 for p in record["plan_deviation"]["pieces"])


@pytest.mark.slow
def test_the_same_seed_performs_the_same_motion(performed) -> None:
    a, b = (load_clip(p) for _, p in performed)
    np.testing.assert_array_equal(a.qpos, b.qpos)
    np.testing.assert_array_equal(a.positions, b.positions)


@pytest.mark.slow
def test_the_output_is_the_humanoids_motion_with_its_plan_beside_it(performed, tmp_path) -> None:
    from sim import humanoid
    from sim.export import main as export_main
    from sim.retarget.kinematics import body_positions

    out = performed[0][1]
    clip = load_clip(out)
    record = clip.meta["performed"]
    assert clip.method == "cosmo-performed"
    assert clip.n_frames == record["frames_performed"] and record["frames_requested"] == 330
    np.testing.assert_allclose(clip.positions, body_positions(humanoid.load_model(scene=True), clip.qpos), atol=1e-6)
    plan = load_clip(plan_path(out))
    assert plan.n_frames == clip.n_frames and plan.qpos is not None
    # every accepted piece is on record with its deviation from the open-loop plan
    assert [p["piece"] for p in record["plan_deviation"]["pieces"]] == list(range(len(record["plan_deviation"]["pieces"])))
    assert record["tracker"]["sha256"] and json.dumps(record)
    bvh = tmp_path / "p.bvh"
    assert export_main([str(out), "--out", str(bvh)]) == 0
    assert bvh.read_text().startswith("HIERARCHY")


@pytest.mark.slow
def test_the_performed_clip_can_be_performed_again_as_a_reference(performed, tmp_path) -> None:
    """The output is a reference a tracker can follow: the performer that made it performs it again from frame 0.
    Its qvel follows the clip format (smoothed differences of qpos, as every retargeted clip's): with the simulator's
    instantaneous qvel, whose contact chatter the PD targets' velocity lead then follows, the same performer fell
    at frame 57 of 330."""
    from imitation.config import EvalConfig
    from imitation.evaluate import evaluate
    from sim import humanoid
    from sim.retarget.velocity import qpos_differences

    clip = load_clip(performed[0][1])
    steps = qpos_differences(humanoid.load_model(), clip.qpos, 1.0 / clip.fps)
    assert np.abs(clip.qvel[1:-1] - 0.5 * (steps[:-1] + steps[1:])).mean() < 0.1 * np.abs(clip.qvel).mean()
    result = evaluate(REPO / "models" / "performer", EvalConfig(clip=performed[0][1], episodes=1))
    assert result["summary"]["success_rate"] == 1.0, result["summary"]
