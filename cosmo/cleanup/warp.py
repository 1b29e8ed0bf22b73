"""Transitions warped to meet their neighbours (motion warping, Witkin & Popovic 1995), pure numpy.

A generated transition is conditioned on the frames either side of its gap, but it does not
always get there: the global network can keep walking at the start's heading and leave the turn
to the next piece, which then starts 80 degrees away (a pop that inertialization alone spreads
over a few frames of recorded motion: 10 rad/s of pelvis spin). The warp moves the error into the
transition itself, rigidly: where the transition would go on after its last frame (its last
velocity) is compared with the next piece's first frame, and where it would come from before its
first frame with the previous piece's last; each error (a yaw about the vertical through the
pelvis and a ground shift) is blended in across the whole transition with a quintic smoothstep,
the start's error from full to nothing and the end's from nothing to full. The pieces either side
are not touched; the pose within each frame is only turned and shifted, so the bones keep their
lengths.
"""

from __future__ import annotations

import numpy as np

from cosmo.models.features import heading_angle, root_xy, rot_z, wrap_angle


def smootherstep(u: np.ndarray) -> np.ndarray:
    """6u^5 - 15u^4 + 10u^3: 0 -> 1 on [0, 1] with zero slope and curvature at both ends."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (u * (u * 6.0 - 15.0) + 10.0)


def rigid_error(predicted: np.ndarray, target: np.ndarray) -> tuple[float, np.ndarray]:
    """(yaw, xy shift) that turn `predicted` (21, 3) about its pelvis and move it onto `target`'s
    ground frame."""
    yaw = float(wrap_angle(heading_angle(target) - heading_angle(predicted)))
    return yaw, root_xy(target) - root_xy(predicted)


def turn_and_shift(frames: np.ndarray, yaw: np.ndarray, shift_xy: np.ndarray) -> np.ndarray:
    """Each frame (n, 21, 3) turned by yaw[i] about the vertical through its pelvis, then moved by
    shift_xy[i]."""
    pivot = np.concatenate([root_xy(frames), np.zeros((len(frames), 1))], axis=-1)[:, None, :]
    turned = np.einsum("nij,nkj->nki", rot_z(yaw), frames - pivot) + pivot
    turned[..., :2] += shift_xy[:, None, :]
    return turned


def warp_transition(positions: np.ndarray, first: int, end: int) -> np.ndarray:
    """Positions (T, 21, 3) with the transition frames first..end-1 warped to meet frame first-1
    and frame end (module docstring); unchanged where the transition has no neighbour both sides
    or fewer than 2 frames."""
    out = np.asarray(positions, dtype=np.float64).copy()
    n = end - first
    if n < 2 or first < 1 or end > len(out) - 1:
        return out
    seg = out[first:end]
    before = 2.0 * seg[0] - seg[1]  # where the transition comes from
    after = 2.0 * seg[-1] - seg[-2]  # where it goes on to
    yaw_s, xy_s = rigid_error(before, out[first - 1])
    yaw_e, xy_e = rigid_error(after, out[end])
    w_end = smootherstep(np.arange(1, n + 1) / (n + 1))
    w_start = 1.0 - w_end
    yaw = w_start * yaw_s + w_end * yaw_e
    shift = w_start[:, None] * xy_s + w_end[:, None] * xy_e
    out[first:end] = turn_and_shift(seg, yaw, shift)
    return out


def transition_spans(seams: list[int], n_frames: int) -> list[tuple[int, int]]:
    """The transitions of COSMO's layout s_0 | T_1 | R_1 | ... | R_N | T_N+1 | s_L from its seams
    (the first frame of every piece after s_0): (first, end) of T_1, T_2, ..."""
    bounds = sorted(set(int(s) for s in seams)) + [n_frames]
    pieces = list(zip(bounds[:-1], bounds[1:]))
    return [p for p in pieces[0::2] if p[1] < n_frames]


def warp_transitions(positions: np.ndarray, seams: list[int]) -> np.ndarray:
    """Every transition of the layout warped (warp_transition)."""
    out = np.asarray(positions, dtype=np.float64)
    for first, end in transition_spans(seams, len(out)):
        out = warp_transition(out, first, end)
    return out
