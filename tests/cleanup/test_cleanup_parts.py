"""The clean-up parts as pure functions: properties on real mocap and on constructed signals."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.lib.generation_metrics import jerk_mm
from cosmo.cleanup import CleanupConfig, clean_up
from cosmo.cleanup.bones import bone_length_std_mm, bone_lengths, end_state_lengths, project_bone_lengths
from cosmo.cleanup.foot_lock import (
    LEGS,
    FootLockStatistics,
    bridge_short_gaps,
    foot_lock_statistics,
    lock_feet,
    lock_offsets,
    place_toe,
    runs,
    swing_clearance,
    two_bone_ik,
)
from cosmo.cleanup.seams import decay_curve, inertialize_seam
from cosmo.cleanup.smoothing import low_pass
from cosmo.data.dataset import load_dataset
from cosmo.data.skeletons import CANONICAL_PARENTS


@pytest.fixture(scope="module")
def walk(small_dataset_path) -> np.ndarray:
    ds = load_dataset(small_dataset_path)
    i = next(i for i in range(ds.n_clips) if ds.names[i].startswith("dataset-2_walk_normal"))
    return ds.clip_positions(i).astype(np.float64)[:200]


def test_decay_curve_meets_its_boundary_conditions() -> None:
    x0, v0, n = np.array([0.3, -0.2]), np.array([0.05, 0.01]), 12
    x = decay_curve(x0, v0, n + 3)  # past n the polynomial is not used; inside it must meet x0, v0
    np.testing.assert_allclose(x[0], x0)
    full = decay_curve(x0, v0, n)
    # the polynomial's own derivative at 0 is v0 and it reaches 0 with zero slope at n
    t = np.arange(n + 1, dtype=np.float64)
    T = float(n)
    A = -(6 * v0 * T + 12 * x0) / (2 * T**5)
    B = (16 * v0 * T + 30 * x0) / (2 * T**4)
    C = -(12 * v0 * T + 20 * x0) / (2 * T**3)
    poly = A * t[:, None] ** 5 + B * t[:, None] ** 4 + C * t[:, None] ** 3 + v0 * t[:, None] + x0
    np.testing.assert_allclose(full, poly[:n])
    np.testing.assert_allclose(poly[n], 0.0, atol=1e-12)
    d = np.diff(poly, axis=0)
    assert np.abs(d[-1]).max() < 0.1 * np.abs(d[0]).max()  # it arrives at rest


def test_inertialization_removes_a_seam_jump_and_keeps_the_rest(walk) -> None:
    jumped = walk.copy()
    jumped[100:] += np.array([0.08, -0.05, 0.02])  # a pop of 10 cm at frame 100
    fixed = inertialize_seam(jumped, 100, blend_frames=10)
    def peak_accel(x):  # the largest joint acceleration (m/frame^2) around the seam
        return np.linalg.norm(np.diff(x, n=2, axis=0)[96:106], axis=-1).max()

    assert peak_accel(jumped) > 3 * peak_accel(walk)  # the pop
    assert peak_accel(fixed) < 2 * peak_accel(walk)  # gone: about the motion's own
    np.testing.assert_array_equal(fixed[:100], jumped[:100])  # the earlier piece untouched
    np.testing.assert_allclose(fixed[110:], jumped[110:])  # the later piece exact past the blend
    back = inertialize_seam(jumped, 100, blend_frames=10, backwards=True)
    np.testing.assert_array_equal(back[100:], jumped[100:])
    np.testing.assert_allclose(back[:90], jumped[:90])


def test_bone_projection_makes_lengths_constant_and_keeps_directions(walk) -> None:
    rng = np.random.default_rng(0)
    stretched = walk + rng.normal(0.0, 0.01, walk.shape) * (np.arange(len(walk)) % 7 != 0)[:, None, None]
    stretched[0], stretched[-1] = walk[0], walk[-1]
    assert bone_length_std_mm(stretched) > 5.0
    out = project_bone_lengths(stretched, end_state_lengths(stretched))
    assert bone_length_std_mm(out) < 1e-3
    np.testing.assert_allclose(out[[0, -1]], walk[[0, -1]], atol=1e-12)  # end states exact
    child = np.arange(1, 21)
    d_in = stretched[:, child] - stretched[:, CANONICAL_PARENTS[child]]
    d_out = out[:, child] - out[:, CANONICAL_PARENTS[child]]
    cos = np.sum(d_in * d_out, axis=-1) / np.linalg.norm(d_in, axis=-1) / np.linalg.norm(d_out, axis=-1)
    assert cos.min() > 1 - 1e-9
    with pytest.raises(ValueError, match="topological"):
        project_bone_lengths(walk, bone_lengths(walk)[0], parents=np.array([-1, 2, 0] + [0] * 18))


def test_two_bone_ik_reaches_and_keeps_lengths() -> None:
    rng = np.random.default_rng(1)
    hip = rng.normal(size=(50, 3))
    knee = hip + rng.normal(size=(50, 3)) * 0.1 + [0.0, 0.0, -0.4]
    l1 = np.linalg.norm(knee - hip, axis=-1)
    l2 = np.full(50, 0.4)
    target = hip + rng.normal(size=(50, 3)) * 0.15 + [0.0, 0.0, -0.5]
    new_knee, ankle = two_bone_ik(hip, knee, target, l1, l2)
    np.testing.assert_allclose(np.linalg.norm(new_knee - hip, axis=-1), l1, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(ankle - new_knee, axis=-1), l2, atol=1e-9)
    reachable = np.linalg.norm(target - hip, axis=-1) < (l1 + l2) * 0.999
    np.testing.assert_allclose(ankle[reachable], target[reachable], atol=1e-9)


def test_lock_offsets_hold_each_footprint_and_re_aim_the_swing() -> None:
    T = 60
    track = np.stack([np.linspace(0, 2, T), np.zeros(T), np.zeros(T)], axis=1)  # a foot sliding forward
    mask = np.zeros(T, dtype=bool)
    mask[5:15] = mask[25:33] = True
    assert runs(mask) == [(5, 14), (25, 32)]
    off, locked = lock_offsets(track, mask, blend_frames=4, min_frames=3, max_gap=15)
    held = track + off
    assert np.ptp(held[5:15, 0]) < 1e-12 and np.ptp(held[25:33, 0]) < 1e-12  # each footprint still
    np.testing.assert_allclose(held[5, 0], track[5:15, 0].mean())
    assert locked[5:15].all() and not locked[15:25].any()
    # the swing (a gap of 10 <= max_gap) moves on continuously from one footprint to the next
    assert np.abs(np.diff(held[14:26, 0])).max() < 3 * (held[25, 0] - held[14, 0]) / 11
    # after the last footprint the offset fades out within blend_frames; frames 0 and T-1 untouched
    np.testing.assert_array_equal(off[[0, -1]], 0.0)
    np.testing.assert_array_equal(off[38:], 0.0)
    assert np.all(np.abs(off[33:37, 0]) > 0)


def test_short_gaps_are_bridged_and_long_ones_are_steps() -> None:
    mask = np.zeros(40, dtype=bool)
    mask[2:10] = mask[14:20] = mask[32:38] = True  # a 4-frame gap (a slide), then a 12-frame one (a swing)
    bridged = bridge_short_gaps(mask, 5)
    assert runs(bridged) == [(2, 19), (32, 37)]
    np.testing.assert_array_equal(bridge_short_gaps(mask, 0), mask)
    np.testing.assert_array_equal(bridge_short_gaps(mask, 3), mask)  # 4 frames is more than 3
    recorded = np.ones(40, dtype=bool)
    np.testing.assert_array_equal(bridge_short_gaps(mask, 5, where=~recorded), mask)  # recorded gaps kept
    recorded[9] = False  # the gap's edge is generated
    assert runs(bridge_short_gaps(mask, 5, where=~recorded)) == [(2, 19), (32, 37)]
    # the bridged runs get no swing bump between them; the real swing keeps its own
    assert swing_clearance(bridged, 3, 0.06, 30)[10:14].max() == 0.0
    assert swing_clearance(mask, 3, 0.06, 30)[10:14].max() > 0.0


def test_a_footprint_with_trusted_frames_is_held_where_they_put_it() -> None:
    """A transition's footprint that runs on into a reference's (one bridged run): held at the
    recorded (anchored) frames' position, not the mean that the generated frames would pull."""
    T = 40
    track = np.zeros((T, 3))
    track[:20, 0] = 0.08  # the transition put the foot 8 cm off where the reference has it
    mask = np.zeros(T, dtype=bool)
    mask[10:30] = True
    anchor = np.zeros(T, dtype=bool)
    anchor[20:] = True
    off, locked = lock_offsets(track, mask, blend_frames=4, min_frames=3, max_gap=30, anchor=anchor)
    np.testing.assert_allclose((track + off)[10:30, 0], 0.0, atol=1e-12)
    off_mean, _ = lock_offsets(track, mask, blend_frames=4, min_frames=3, max_gap=30)
    np.testing.assert_allclose((track + off_mean)[10:30, 0], 0.04, atol=1e-12)


def test_a_foot_that_slides_across_a_seam_is_held_not_hopped(walk) -> None:
    """A real walk's stance foot that slides 8 cm in 3 frames mid-stance (what a seam's blend did
    between two footprints): with min_swing_s the stance is one footprint, without it the foot
    swings over to a second one with a lift between them."""
    from cosmo.cleanup.foot_lock import planted

    _, _, ankle, toe = LEGS[1]
    stance = runs(planted(walk, 30.0, toe, 0.5))
    a, b = max(stance, key=lambda r: r[1] - r[0])
    assert b - a >= 12
    mid = (a + b) // 2
    slid = walk.copy()
    slid[mid : b + 1, [ankle, toe], 0] += 0.08
    slid[mid - 3 : mid, [ankle, toe], 0] += np.array([0.02, 0.04, 0.06])[:, None]
    held, _ = lock_feet(slid, 30.0, lock_speed_mps=0.5, clearance_m=0.06, min_swing_s=0.2)
    hopped, _ = lock_feet(slid, 30.0, lock_speed_mps=0.5, clearance_m=0.06, min_swing_s=0.0)
    frames = slice(a + 1, b)
    assert np.ptp(held[frames, toe, 0]) < 0.005, np.ptp(held[frames, toe, 0])  # one footprint
    assert held[frames, toe, 2].max() - walk[frames, toe, 2].max() < 0.005
    assert hopped[frames, toe, 2].max() - walk[frames, toe, 2].max() > 0.03  # lifted between two


def test_foot_lock_stops_a_sliding_stance_foot(walk) -> None:
    """A real walk whose feet are made to slide 15 mm/frame while planted: locking brings the
    planted slide back under 5 mm/frame, keeps the leg bones and leaves the end frames alone."""
    from cosmo.cleanup.foot_lock import planted

    sliding = walk.copy()
    for _, _, ankle, toe in LEGS:
        drift = np.cumsum(np.full(len(walk), 0.015))
        sliding[:, [ankle, toe], 0] += drift[:, None]  # the whole foot drifts forward...
    out, summary = lock_feet(sliding, 30.0)
    for hip, knee, ankle, toe in LEGS:
        stance = planted(walk, 30.0, toe, 0.5)[1:]
        slide_in = np.linalg.norm(np.diff(sliding[:, toe, :2], axis=0), axis=-1)[stance].mean() * 1e3
        slide_out = np.linalg.norm(np.diff(out[:, toe, :2], axis=0), axis=-1)[stance].mean() * 1e3
        assert slide_in > 12 and slide_out < 5, (slide_in, slide_out)
        for a, b in ((hip, knee), (knee, ankle), (ankle, toe)):
            np.testing.assert_allclose(np.linalg.norm(out[:, a] - out[:, b], axis=-1), np.linalg.norm(sliding[:, a] - sliding[:, b], axis=-1), atol=1e-6)
    np.testing.assert_array_equal(out[[0, -1]], sliding[[0, -1]])
    assert summary["l_toe"] > 0 and summary["r_toe"] > 0


def test_toes_stay_above_the_floor_at_their_bone_length() -> None:
    ankle = np.array([[0.0, 0.0, 0.03], [0.0, 0.0, 0.08]])
    goal = np.array([[0.05, 0.0, -0.02], [0.2, 0.0, 0.0]])
    length = np.array([0.118, 0.118])
    toe = place_toe(ankle, goal, length, np.zeros(2))
    np.testing.assert_allclose(np.linalg.norm(toe - ankle, axis=-1), length)
    assert np.all(toe[:, 2] >= -1e-12)
    np.testing.assert_allclose(toe[1], ankle[1] + length[1] * (goal[1] - ankle[1]) / np.linalg.norm(goal[1] - ankle[1]))


def test_low_pass_keeps_the_ends_and_removes_jitter(walk) -> None:
    rng = np.random.default_rng(2)
    noisy = walk + rng.normal(0.0, 0.01, walk.shape)
    out = low_pass(noisy, 30.0, 6.0)
    np.testing.assert_allclose(out[[0, -1]], noisy[[0, -1]], atol=1e-12)
    assert jerk_mm(out).mean() < 0.2 * jerk_mm(noisy).mean()
    assert np.abs(out - walk).mean() < np.abs(noisy - walk).mean()  # closer to the clean motion
    with pytest.raises(ValueError, match="Nyquist"):
        low_pass(walk, 30.0, 20.0)


@pytest.mark.slow
def test_clean_up_records_and_validates(walk) -> None:
    out, record = clean_up(walk, 30.0, [50, 120], CleanupConfig())
    assert record["config"]["feet"] is True and record["bone_length_std_mm_after"] < 5.0
    np.testing.assert_allclose(out[[0, -1]], walk[[0, -1]], atol=1e-5)
    same, _ = clean_up(walk, 30.0, [50], CleanupConfig.off())
    np.testing.assert_array_equal(same, walk)
    with pytest.raises(ValueError, match="seam_blend_frames"):
        CleanupConfig(seam_blend_frames=0)


def test_rotate_like_takes_one_direction_to_the_other() -> None:
    from cosmo.cleanup.foot_lock import rotate_like

    rng = np.random.default_rng(4)
    a, b, v = rng.normal(size=(3, 30, 3))
    out = rotate_like(a, b, a)
    np.testing.assert_allclose(out / np.linalg.norm(out, axis=-1, keepdims=True), b / np.linalg.norm(b, axis=-1, keepdims=True), atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(rotate_like(a, b, v), axis=-1), np.linalg.norm(v, axis=-1), atol=1e-12)


def test_planted_feet_are_found_from_the_trusted_frames_not_from_a_sunk_transition(walk) -> None:
    """Generated frames can put a foot below the floor; the planted height then comes from the
    recorded (trusted) frames, so the recorded stance is still found planted (with a percentile over
    every frame only the sunk frames would count as on the ground)."""
    from cosmo.cleanup.foot_lock import planted

    toe = LEGS[0][3]
    clean = walk[:200].copy()
    sunk = clean.copy()
    sunk[10:40, :, 2] -= 0.08  # a "transition" 8 cm into the floor
    trusted = np.ones(len(sunk), dtype=bool)
    trusted[10:40] = False
    recorded = slice(60, 200)
    expected = planted(clean, 30.0, toe, 1.5)[recorded]
    assert expected.sum() > 20
    np.testing.assert_array_equal(planted(sunk, 30.0, toe, 1.5, trusted=trusted)[recorded], expected)
    assert planted(sunk, 30.0, toe, 1.5)[recorded].sum() < 0.5 * expected.sum()  # the percentile of every frame loses the stance
    _, with_trust = lock_feet(sunk, 30.0, clearance_m=0.0, trusted=trusted)
    _, without = lock_feet(sunk, 30.0, clearance_m=0.0)
    assert with_trust["l_toe"] > without["l_toe"]  # the recorded footprints are held too, not only the sunk frames


def test_bone_projection_keeping_feet_leaves_planted_feet_where_they_were(walk) -> None:
    """A walk projected onto a skeleton with 4 cm longer shanks: walking down from the pelvis
    pushes every ankle 4 cm down the shank (into the floor at stance); the leg-IK projection keeps
    the ankles where the motion has them, with the new lengths, and the end frames untouched."""
    from cosmo.cleanup.bones import project_keeping_feet

    lengths = end_state_lengths(walk)
    lengths[1:-1, [LEGS[0][2], LEGS[1][2]]] += 0.04  # the shank: the bone into the ankle
    walked = project_bone_lengths(walk, lengths)
    kept = project_keeping_feet(walk, lengths)
    for hip, knee, ankle, toe in LEGS:
        moved = np.linalg.norm(walked[1:-1, ankle] - walk[1:-1, ankle], axis=-1)
        assert moved.min() > 0.035  # the shank's change, along the shank
        np.testing.assert_allclose(kept[:, ankle], walk[:, ankle], atol=1e-6)  # the knee bends a little more instead
        for a, b in ((hip, knee), (knee, ankle), (ankle, toe)):
            np.testing.assert_allclose(np.linalg.norm(kept[:, b] - kept[:, a], axis=-1), lengths[:, b], atol=1e-9)
        d_in, d_out = walk[:, toe] - walk[:, ankle], kept[:, toe] - kept[:, ankle]  # the foot keeps its direction
        cos = np.sum(d_in * d_out, axis=-1) / np.linalg.norm(d_in, axis=-1) / np.linalg.norm(d_out, axis=-1)
        assert cos.min() > 1 - 1e-9
    np.testing.assert_allclose(kept[[0, -1]], walk[[0, -1]], atol=1e-12)
    np.testing.assert_allclose(kept[:, :13], walked[:, :13], atol=1e-12)  # above the legs the same as the plain projection


def test_references_lock_only_their_slow_feet(walk) -> None:
    """On trusted (recorded) frames a foot counts as planted below the references' own lock speed;
    the same frames untrusted are locked up to the looser speed of generated motion."""
    from cosmo.cleanup.foot_lock import planted

    toe = LEGS[0][3]
    trusted = np.ones(len(walk), dtype=bool)
    loose, strict = planted(walk, 30.0, toe, 1.5), planted(walk, 30.0, toe, np.where(trusted, 0.5, 1.5))
    assert strict.sum() < loose.sum() and not (strict & ~loose).any()
    _, everywhere = lock_feet(walk, 30.0, lock_speed_mps=1.5, trusted=trusted)
    _, own_speed = lock_feet(walk, 30.0, lock_speed_mps=1.5, trusted=trusted, trusted_lock_speed_mps=0.5)
    _, untrusted = lock_feet(walk, 30.0, lock_speed_mps=1.5, trusted=~trusted, trusted_lock_speed_mps=0.5)
    assert own_speed["l_toe"] < everywhere["l_toe"] and untrusted["l_toe"] == everywhere["l_toe"]
    with pytest.raises(ValueError, match="reference_lock_speed_mps"):
        CleanupConfig(reference_lock_speed_mps=0.0)


def test_the_states_seams_continue_their_recorded_velocity(walk) -> None:
    from cosmo.cleanup.pipeline import inertialize_with_context

    # s_0 is walk[10] with its 4 recorded frames before; T_1 (frames 1..30) starts 6 cm behind
    # where s_0 was going, as the global network's first frames can; s_L is the last frame, with 4 after
    before, clip, after = walk[6:10], walk[10:110].copy(), walk[110:114]
    clip[1:31] -= np.array([0.06, 0.0, 0.0]) * np.linspace(1, 0, 30)[:, None, None]
    clip[-31:-1] += np.array([0.0, 0.05, 0.0]) * np.linspace(0, 1, 30)[:, None, None]
    seams = [1, 31, 69, 99]
    recorded_v0 = walk[10] - walk[9]
    recorded_vl = walk[110] - walk[109]
    with_ctx = inertialize_with_context(clip, seams, 10, (before, after))
    without = inertialize_with_context(clip, seams, 10, None)
    np.testing.assert_array_equal(with_ctx[[0, -1]], clip[[0, -1]])  # s_0 and s_L never move
    # with the context, T_1's first step is s_0's recorded one (to 5 mm); without, it keeps the jump
    assert np.abs((with_ctx[1] - with_ctx[0]) - recorded_v0).max() < 0.005
    assert np.abs((without[1] - without[0]) - recorded_v0).max() > 0.03
    assert np.abs((with_ctx[-1] - with_ctx[-2]) - recorded_vl).max() < 0.005
    np.testing.assert_array_equal(with_ctx[31:69], clip[31:69])  # the reference between is kept


def test_pinned_foot_lock_statistics_keep_a_late_change_from_moving_the_first_frames(walk) -> None:
    """The foot lock's planted heights are percentiles over the clip: sinking the last 80 frames 4 cm
    moves the lock of frames a second before them. With the statistics pinned, only the frames near
    the change move (a step's swing is re-aimed at most max_step_s = 1 s ahead)."""
    sunk = walk.copy()
    sunk[120:-1, :, 2] -= 0.04
    own = foot_lock_statistics(walk)
    assert FootLockStatistics.from_dict(own.to_dict()) == own
    plain, _ = lock_feet(walk, 30.0, clearance_m=0.06)
    pinned_plain, _ = lock_feet(walk, 30.0, clearance_m=0.06, statistics=own)
    np.testing.assert_array_equal(pinned_plain, plain)  # its own statistics: the same to the bit
    moved, _ = lock_feet(sunk, 30.0, clearance_m=0.06)
    pinned, _ = lock_feet(sunk, 30.0, clearance_m=0.06, statistics=own)
    early = slice(0, 120 - 35)
    assert np.abs(moved[early] - plain[early]).max() > 0.01
    np.testing.assert_array_equal(pinned[early], plain[early])


@pytest.mark.parametrize("bad", [{"planted_z": [[0.0, 0.0]], "ankle_range_rad": [[0, 1], [0, 1]]},
                                 {"planted_z": [[0.0, 0.0], [0.0, float("nan")]], "ankle_range_rad": [[0, 1], [0, 1]]},
                                 {"planted_z": [[0.0, 0.0], [0.0, 0.0]]}, "x"])
def test_malformed_foot_lock_statistics_are_an_error_that_names_them(bad) -> None:
    with pytest.raises(ValueError, match="foot-lock statistics"):
        FootLockStatistics.from_dict(bad)
