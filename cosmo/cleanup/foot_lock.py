"""Foot locking: footprints held still, swings re-aimed, the legs solved by two-bone IK (pure numpy).

A planted foot of generated motion drifts (the networks' error), and a foot held still where it
drifts must catch up somewhere. For every run of planted frames of an ankle or toe (cosmo.data.
contacts' rule: low relative to the joint's planted height, and slower than `lock_speed_mps`; the
labels of the bank references the content came from did worse, as the re-styled feet do not
keep their timing), the joint is held at one footprint: its mean position over the run, or the
end state's position when the run touches the first or last frame, so that s_0 and s_L stay
exact. Between two footprints at most `max_step_s` apart (a step), the joint's generated swing is
kept in shape but moved, by an offset that goes smoothly from the first footprint's to the
second's, so the foot catches up while it is in the air, not while it touches the floor; before
the first footprint and after the last, and across longer gaps, the offset fades in or out over
`blend_frames`. The ankle goal is reached by two-bone IK from the hip (thigh and shank lengths
kept, the knee in the plane the generated knee gives); the toe is placed at its bone length from
the new ankle, towards its own goal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosmo.data.contacts import HEIGHT_MARGIN_M, joint_speed
from cosmo.data.skeletons import CANONICAL_JOINTS, JOINT_INDEX

#: (hip, knee, ankle, toe) per leg.
LEGS = tuple(tuple(JOINT_INDEX[f"{s}_{j}"] for j in ("hip", "knee", "ankle", "toe")) for s in ("l", "r"))


def trusted_rows(values: np.ndarray, trusted: np.ndarray | None) -> np.ndarray:
    """The rows of `values` (per frame) on the `trusted` frames; every row where none is given or none is trusted."""
    return values if trusted is None or not trusted.any() else values[trusted]


def planted_height(positions: np.ndarray, joint: int, trusted: np.ndarray | None = None) -> float:
    """The joint's planted height (m): its 5th-percentile z over the `trusted` frames (default all)."""
    return float(np.percentile(trusted_rows(positions[:, joint, 2], trusted), 5.0))


def planted(positions: np.ndarray, fps: float, joint: int, speed_mps: float | np.ndarray, height_margin_m: float = HEIGHT_MARGIN_M,
            trusted: np.ndarray | None = None, ground_z: float | None = None) -> np.ndarray:
    """(T,) bool: the joint is low (within the margin of `ground_z`, default its planted height over
    the `trusted` frames) and slower than `speed_mps` (a number, or one per frame)."""
    z = positions[:, joint, 2]
    ground = planted_height(positions, joint, trusted) if ground_z is None else ground_z
    return (z < ground + height_margin_m) & (joint_speed(positions[:, [joint]], fps)[:, 0] < speed_mps)


def ankle_angles(positions: np.ndarray, knee: int, ankle: int, toe: int) -> np.ndarray:
    """(T,) the angle between the shank (knee to ankle) and the foot (ankle to toe) (rad)."""
    shank, foot = unit(positions[:, ankle] - positions[:, knee]), unit(positions[:, toe] - positions[:, ankle])
    return np.arccos(np.clip(np.sum(shank * foot, axis=-1), -1.0, 1.0))


@dataclass(frozen=True)
class FootLockStatistics:
    """The clip-wide statistics `lock_feet` decides with, per leg (left, right). Each is a
    percentile over the clip, so a change anywhere in it moves what every frame is locked to;
    imitation.generate (the physics check) pins them at the first composition it judges, so that drawing a
    later reference again leaves the frames it has accepted as they were."""

    planted_z: tuple[tuple[float, float], tuple[float, float]]
    """(ankle, toe) planted heights (m; planted_height over the trusted frames): a joint lower than
    this plus the margin counts as low, and the ankle of a foot flat on the floor sits above it by
    their difference."""
    ankle_range_rad: tuple[tuple[float, float], tuple[float, float]]
    """(1st, 99th) percentile of the shank-foot angle over every frame (ankle_angles): a re-solved
    foot keeps within it."""

    def to_dict(self) -> dict:
        return {"planted_z": [list(p) for p in self.planted_z], "ankle_range_rad": [list(r) for r in self.ankle_range_rad]}

    @classmethod
    def from_dict(cls, d: object) -> FootLockStatistics:
        """From `to_dict`'s form; a ValueError names what is missing or malformed."""
        keys = ("planted_z", "ankle_range_rad")
        if not isinstance(d, dict) or sorted(d) != sorted(keys):
            raise ValueError(f"foot-lock statistics must be an object with exactly the keys {list(keys)}, got {d!r}")
        values = {}
        for key in keys:
            a = np.asarray(d[key], dtype=np.float64) if isinstance(d[key], list) else None
            if a is None or a.shape != (2, 2) or not np.all(np.isfinite(a)):
                raise ValueError(f"foot-lock statistics {key!r} must be 2 legs x 2 finite numbers, got {d[key]!r}")
            values[key] = tuple((float(x), float(y)) for x, y in a)
        return cls(**values)


def foot_lock_statistics(positions: np.ndarray, trusted: np.ndarray | None = None) -> FootLockStatistics:
    """The statistics of `positions` (T, 21, 3) that lock_feet would compute (FootLockStatistics)."""
    planted_z = tuple((planted_height(positions, ankle, trusted), planted_height(positions, toe, trusted)) for _, _, ankle, toe in LEGS)
    ranges = []
    for _, knee, ankle, toe in LEGS:
        angle = ankle_angles(positions, knee, ankle, toe)
        ranges.append((float(np.percentile(angle, 1.0)), float(np.percentile(angle, 99.0))))
    return FootLockStatistics(planted_z, tuple(ranges))


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[(first, last)] of every run of True frames (inclusive)."""
    padded = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def bridge_short_gaps(mask: np.ndarray, max_gap: int, where: np.ndarray | None = None) -> np.ndarray:
    """(T,) `mask` with every gap of at most `max_gap` False frames between two True runs filled:
    a foot that lifts for less than a real swing takes did not step, it slid, and its two runs are
    one footprint. `where` (T,) bool: only gaps with such a frame in them or at their edges (the
    generated frames: a recorded foot that pivots or lifts briefly is left as recorded)."""
    out = np.asarray(mask, dtype=bool).copy()
    if max_gap < 1:
        return out
    found = runs(out)
    for (_, b), (a, _) in zip(found[:-1], found[1:]):
        if a - b - 1 <= max_gap and (where is None or where[b : a + 1].any()):
            out[b + 1 : a] = True
    return out


def _smoothstep(u: np.ndarray) -> np.ndarray:
    return u * u * (3.0 - 2.0 * u)


def lock_offsets(track: np.ndarray, mask: np.ndarray, blend_frames: int, min_frames: int, max_gap: int,
                 anchor: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(offsets (T, 3), locked (T,) bool) for one joint's track (T, 3): track + offsets holds every
    run of at least `min_frames` planted frames at its footprint and re-aims the swings between
    them (module docstring). Frames 0 and T-1 get a zero offset. `anchor` (T,) bool: where a run
    has anchored frames (recorded ones), its footprint is their mean, not the whole run's."""
    T = len(track)
    kept = [(a, b) for a, b in runs(mask) if b - a + 1 >= min_frames]
    off = np.zeros_like(track)
    locked = np.zeros(T, dtype=bool)
    ramp = _smoothstep(1.0 - np.arange(1, blend_frames + 1) / (blend_frames + 1))  # ramp[k-1]: k frames away
    locks = []
    for a, b in kept:
        inside = np.arange(a, b + 1)
        if anchor is not None and anchor[a : b + 1].any():
            inside = inside[anchor[a : b + 1]]
        lock = track[0] if a == 0 else track[-1] if b == T - 1 else track[inside].mean(axis=0)
        locks.append(lock)
        off[a : b + 1] = lock - track[a : b + 1]
        locked[a : b + 1] = True
    for i, (a, b) in enumerate(kept):
        start_off, end_off = off[a], off[b]
        nxt = kept[i + 1][0] if i + 1 < len(kept) else None
        if nxt is not None and nxt - b <= max_gap:  # a step: from this footprint's offset to the next's
            u = _smoothstep((np.arange(b + 1, nxt) - b) / (nxt - b))[:, None]
            off[b + 1 : nxt] = (1.0 - u) * end_off + u * off[nxt]
        else:  # fade out after the run, within the gap
            stop = nxt if nxt is not None else T - 1
            for k in range(1, blend_frames + 1):
                if b + k < stop:
                    off[b + k] = ramp[k - 1] * end_off
        prev = kept[i - 1][1] if i > 0 else None
        if prev is None or a - prev > max_gap:  # fade in before the run, within the gap
            stop = prev if prev is not None else 0
            for k in range(1, blend_frames + 1):
                if a - k > stop:
                    off[a - k] = ramp[k - 1] * start_off
    off[[0, -1]] = 0.0
    return off, locked


def swing_clearance(mask: np.ndarray, min_frames: int, height_m: float, max_gap: int) -> np.ndarray:
    """(T,) the least height above the floor a joint keeps between two of its locks: a sin^2 bump
    of peak `height_m` over each gap of at most `max_gap` frames between runs of at least
    `min_frames` planted frames (0 elsewhere: before the first lock, after the last, and in long
    gaps, which are not a step). Generated swing feet skim the floor (their toes move at ~1 m/s
    within 4 cm of it, where real ones are lifted); this lifts them as a real step does."""
    T = len(mask)
    out = np.zeros(T)
    kept = [(a, b) for a, b in runs(mask) if b - a + 1 >= min_frames]
    for (_, b), (a, _) in zip(kept[:-1], kept[1:]):
        gap = a - b
        if gap < 2 or gap > max_gap:
            continue
        u = (np.arange(b, a + 1) - b) / gap
        out[b : a + 1] = np.maximum(out[b : a + 1], height_m * np.sin(np.pi * u) ** 2)
    return out


def two_bone_ik(hip: np.ndarray, knee: np.ndarray, target: np.ndarray, l1: np.ndarray, l2: np.ndarray,
                forward: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(knee, ankle) (N, 3) placing the ankle at `target` (or as near as the leg reaches) with
    |knee - hip| = l1 and |ankle - knee| = l2, the knee on the side of the given knee. `forward`
    (N, 3), the body's forward direction, steadies the bending plane where the given leg is
    nearly straight (its knee's side is then noise, and a knee solved to the wrong side bends
    backwards): it is added to the knee's offset from the hip-ankle line at a tenth of the thigh's
    length, which a bent knee outweighs."""
    d_vec = target - hip
    d = np.linalg.norm(d_vec, axis=-1, keepdims=True)
    reach = np.clip(d, np.abs(l1 - l2)[:, None] + 1e-6, (l1 + l2)[:, None] * (1 - 1e-6))
    u = d_vec / np.maximum(d, 1e-9)
    x = (l1[:, None] ** 2 - l2[:, None] ** 2 + reach**2) / (2 * reach)
    r = np.sqrt(np.maximum(l1[:, None] ** 2 - x**2, 0.0))
    pole = knee - hip
    if forward is not None:
        f = forward / np.maximum(np.linalg.norm(forward, axis=-1, keepdims=True), 1e-9)
        pole = pole - np.sum(pole * u, axis=-1, keepdims=True) * u + 0.1 * l1[:, None] * f
    v = pole - np.sum(pole * u, axis=-1, keepdims=True) * u
    vn = np.linalg.norm(v, axis=-1, keepdims=True)
    v = np.divide(v, vn, out=np.zeros_like(v), where=vn > 1e-9)
    return hip + x * u + r * v, hip + reach * u


def body_forward(positions: np.ndarray) -> np.ndarray:
    """(T, 3) the body's horizontal forward direction per frame (not normalised): up x (right hip -> left hip)."""
    return np.cross(positions[:, LEGS[0][0]] - positions[:, LEGS[1][0]], [0.0, 0.0, 1.0])


def unit(v: np.ndarray) -> np.ndarray:
    """Rows of `v` scaled to length 1 (zero rows stay zero)."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 1e-9)


def turn_towards(a: np.ndarray, b: np.ndarray, max_rad: float) -> np.ndarray:
    """(N, 3) unit directions from unit `a` towards unit `b`, by at most `max_rad` (slerp)."""
    cos = np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)
    angle = np.arccos(cos)
    t = np.minimum(1.0, max_rad / np.maximum(angle, 1e-12))[:, None]
    sin = np.sin(angle)[:, None]
    small = sin < 1e-6
    wa = np.where(small, 1.0 - t, np.sin((1.0 - t) * angle[:, None]) / np.where(small, 1.0, sin))
    wb = np.where(small, t, np.sin(t * angle[:, None]) / np.where(small, 1.0, sin))
    return unit(wa * a + wb * b)


def rotate_like(a: np.ndarray, b: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(N, 3) `v` turned by the shortest rotation that takes direction `a` to direction `b`."""
    a, b = unit(a), unit(b)
    axis = np.cross(a, b)
    sin = np.linalg.norm(axis, axis=-1, keepdims=True)
    cos = np.sum(a * b, axis=-1, keepdims=True)
    k = np.divide(axis, sin, out=np.zeros_like(axis), where=sin > 1e-12)
    return v * cos + np.cross(k, v) * sin + k * np.sum(k * v, axis=-1, keepdims=True) * (1.0 - cos)


def clamp_angle_to(axis: np.ndarray, v: np.ndarray, lo_rad: float, hi_rad: float) -> np.ndarray:
    """(N, 3) unit `v` turned, in its plane with unit `axis`, into [lo_rad, hi_rad] from `axis`."""
    angle = np.arccos(np.clip(np.sum(axis * v, axis=-1), -1.0, 1.0))
    target = np.clip(angle, lo_rad, hi_rad)
    perp = unit(v - np.sum(axis * v, axis=-1, keepdims=True) * axis)
    out = np.cos(target)[:, None] * axis + np.sin(target)[:, None] * perp
    return np.where((angle != target)[:, None], out, v)


def place_toe(ankle: np.ndarray, goal: np.ndarray, length: np.ndarray, min_z: np.ndarray,
              original_dir: np.ndarray | None = None, max_turn_rad: float = np.pi,
              shank: np.ndarray | None = None, ankle_range_rad: tuple[float, float] = (0.0, np.pi)) -> np.ndarray:
    """(N, 3) toes at `length` from their ankles, towards their goals but turned at most
    `max_turn_rad` from the foot's original direction (ankle to toe: a foot re-aimed further
    would ask the ankle beyond its range), with the angle between `shank` (knee to ankle) and the
    foot kept in `ankle_range_rad`, and no lower than `min_z` (the foot pitched up just enough
    where the direction would put the toe below it; the floor wins over the range)."""
    d = goal - ankle
    direction = unit(d)
    if original_dir is not None:
        direction = turn_towards(unit(original_dir), direction, max_turn_rad)
    if shank is not None:
        direction = clamp_angle_to(unit(shank), direction, *ankle_range_rad)
    toe = ankle + length[:, None] * direction
    low = toe[:, 2] < min_z
    if low.any():
        horizontal = direction[low].copy()
        horizontal[:, 2] = 0.0
        hn = np.linalg.norm(horizontal, axis=-1, keepdims=True)
        horizontal = np.divide(horizontal, hn, out=np.tile([1.0, 0.0, 0.0], (len(hn), 1)), where=hn > 1e-9)
        sin = np.clip((min_z[low] - ankle[low, 2]) / length[low], -1.0, 1.0)[:, None]
        toe[low] = ankle[low] + length[low, None] * (np.sqrt(1.0 - sin**2) * horizontal + sin * np.array([0.0, 0.0, 1.0]))
    return toe


def lock_feet(positions: np.ndarray, fps: float, blend_frames: int = 4, lock_speed_mps: float = 1.5, min_frames: int = 3,
              clearance_m: float = 0.0, max_step_s: float = 1.0, max_foot_turn_rad: float = np.radians(20.0),
              trusted: np.ndarray | None = None, trusted_lock_speed_mps: float | None = None,
              min_swing_s: float = 0.0, statistics: FootLockStatistics | None = None) -> tuple[np.ndarray, dict]:
    """Positions (T, 21, 3) with footprints held and swings re-aimed (module docstring), no foot
    joint below the floor (z = 0, or the end state's own height where that is lower), and, with
    `clearance_m`, toes at least that high at mid-swing between two footprints (swing_clearance).
    The foot turns at most `max_foot_turn_rad` from its generated angle to the shank (place_toe),
    so the ankle is asked little more than the generated motion asks of it. Frames 0 and T-1 are
    never moved. The summary counts the locked frames per joint. `trusted` (T,) bool: the frames
    whose feet are known to meet the ground as recorded (a composition's reference pieces), from
    which a planted foot's heights are taken; default all. Generated frames can have feet below
    the floor or stuck to it, and a percentile over them would move every other frame's idea of
    the ground. `trusted_lock_speed_mps`: on the trusted frames, a foot counts as planted only
    below this speed (default `lock_speed_mps` everywhere): recorded feet do not drift, and
    holding a lifting or landing foot there asks the humanoid for force. `min_swing_s`: a foot
    unplanted for less than this between two planted runs slid rather than stepped (where a seam
    joins a transition's footprint to a reference's a few centimetres away, the blend drags the
    planted foot across); the two runs are held as one footprint, at the trusted frames' position
    where it has some, instead of a hop between them (0: every gap is a step). Gaps within the
    trusted frames are left as recorded. `statistics`: the clip-wide statistics to decide with
    (FootLockStatistics; default this clip's own, foot_lock_statistics)."""
    out = np.asarray(positions, dtype=np.float64).copy()
    stats = statistics if statistics is not None else foot_lock_statistics(out, trusted)
    max_gap = int(round(max_step_s * fps))
    summary = {}
    speed = lock_speed_mps
    if trusted_lock_speed_mps is not None and trusted is not None:
        speed = np.where(trusted, trusted_lock_speed_mps, lock_speed_mps)
    bridge = int(np.ceil(min_swing_s * fps)) - 1  # gaps of fewer frames than a swing takes
    bridgeable = None if trusted is None else ~trusted
    for leg, (hip, knee, ankle, toe) in enumerate(LEGS):
        ankle_z, toe_z = stats.planted_z[leg]
        ankle_planted = bridge_short_gaps(planted(out, fps, ankle, speed, ground_z=ankle_z), bridge, bridgeable)
        toe_planted = bridge_short_gaps(planted(out, fps, toe, speed, ground_z=toe_z), bridge, bridgeable)
        a_off, a_locked = lock_offsets(out[:, ankle], ankle_planted, blend_frames, min_frames, max_gap, anchor=trusted)
        t_off, t_locked = lock_offsets(out[:, toe], toe_planted, blend_frames, min_frames, max_gap, anchor=trusted)
        summary[CANONICAL_JOINTS[ankle]] = int(a_locked.sum())
        summary[CANONICAL_JOINTS[toe]] = int(t_locked.sum())
        floor_z = min(0.0, out[0, toe, 2], out[-1, toe, 2])
        # the ankle of a foot flat on the floor sits above it by the foot's own planted heights
        ankle_floor_z = floor_z + max(ankle_z - toe_z, 0.0)
        ankle_floor_z = min(ankle_floor_z, out[0, ankle, 2], out[-1, ankle, 2])
        lift = np.full(len(out), floor_z)
        if clearance_m > 0:
            lift += swing_clearance(toe_planted, min_frames, clearance_m, max_gap)
        goal_ankle = out[:, ankle] + a_off
        goal_toe = out[:, toe] + t_off
        raise_toe = np.maximum(lift - goal_toe[:, 2], 0.0)  # nothing below the floor or the clearance
        goal_toe[:, 2] += raise_toe
        goal_ankle[:, 2] = np.maximum(goal_ankle[:, 2] + np.where(a_locked, 0.0, raise_toe), ankle_floor_z)
        moved = (np.abs(goal_ankle - out[:, ankle]).max(axis=1) > 0) | (np.abs(goal_toe - out[:, toe]).max(axis=1) > 0)
        moved[[0, -1]] = False
        if not moved.any():
            continue
        idx = np.flatnonzero(moved)
        ankle_range = stats.ankle_range_rad[leg]  # the ankle bends no further than the generated motion bends it anywhere
        l1 = np.linalg.norm(out[idx, knee] - out[idx, hip], axis=-1)
        l2 = np.linalg.norm(out[idx, ankle] - out[idx, knee], axis=-1)
        l3 = np.linalg.norm(out[idx, toe] - out[idx, ankle], axis=-1)
        forward = body_forward(out[idx])
        floor = np.full(len(idx), floor_z)
        goal = goal_ankle[idx]
        for _ in range(2):  # where the foot, at its angle, would put the toe below the floor: lift the ankle
            new_knee, new_ankle = two_bone_ik(out[idx, hip], out[idx, knee], goal, l1, l2, forward)
            # the foot keeps its generated angle to the shank, re-aimed by at most max_foot_turn_rad
            foot_dir = rotate_like(out[idx, ankle] - out[idx, knee], new_ankle - new_knee, out[idx, toe] - out[idx, ankle])
            new_toe = place_toe(new_ankle, goal_toe[idx], l3, np.full(len(idx), -np.inf), foot_dir, max_foot_turn_rad,
                                new_ankle - new_knee, ankle_range)
            deficit = np.maximum(floor - new_toe[:, 2], 0.0)
            if not deficit.any():
                break
            goal = goal + deficit[:, None] * np.array([0.0, 0.0, 1.0])
        new_toe = place_toe(new_ankle, goal_toe[idx], l3, floor, foot_dir, max_foot_turn_rad, new_ankle - new_knee, ankle_range)
        out[idx, knee], out[idx, ankle], out[idx, toe] = new_knee, new_ankle, new_toe
    return out, summary
