"""The tracking policy's observation, as pure functions of body states (float32 vector).

Everything is expressed in the simulated humanoid's heading frame (the pelvis' forward direction
projected on the ground, origin at the pelvis), so that the policy is invariant to where on the
floor and which way the motion goes:

  own state (313)
    pelvis height above the ground (1, m)
    21 body rotations in the heading frame, 6-D (126)
    20 body origins relative to the pelvis (60, m)
    21 body linear velocities (63, m/s) and angular velocities (63, rad/s)
  phase (1): frame index / (T - 1), 0 at the clip start, 1 at its end
  per future reference frame t + k, k in `future_frames` (189 each)
    the reference's 21 body origins relative to the *simulated* pelvis (63, m): the offset of
      the reference root is the drift the policy has to correct
    the reference's 21 body rotations in the simulated heading frame, 6-D (126)

Why the next frames rather than the phase alone (DeepMimic's choice): phase identifies the target
only for one fixed clip; the reference frames themselves tell the policy what to do next for
any clip, including generated ones, and k = 1 is exactly the pose the PD targets of this step
aim at. A second frame a few steps later (default k = 3, 0.1 s ahead) lets the policy anticipate
changes that one frame of look-ahead cannot show (a push-off, a flight phase).
"""

from __future__ import annotations

import numpy as np

from imitation.frames import heading_rotation, heading_yaw, rotations_to_heading_6d, to_heading
from imitation.kinematics import BodyState

N_BODIES = 21
OWN_STATE_SIZE = 1 + 6 * N_BODIES + 3 * (N_BODIES - 1) + 3 * N_BODIES + 3 * N_BODIES
REFERENCE_FRAME_SIZE = 3 * N_BODIES + 6 * N_BODIES


def observation_size(n_future_frames: int) -> int:
    """Length of the observation vector."""
    return OWN_STATE_SIZE + 1 + n_future_frames * REFERENCE_FRAME_SIZE


def own_state_features(sim: BodyState, heading_mat: np.ndarray) -> np.ndarray:
    """(313,) the simulated humanoid's own state in its heading frame."""
    root = sim.pos_w[0]
    return np.concatenate(
        [
            root[2:3],
            rotations_to_heading_6d(sim.mat_w, heading_mat).ravel(),
            to_heading(sim.pos_w[1:] - root, heading_mat).ravel(),
            to_heading(sim.linvel_w, heading_mat).ravel(),
            to_heading(sim.angvel_w, heading_mat).ravel(),
        ]
    )


def reference_features(
    ref_pos_w: np.ndarray, ref_mat_w: np.ndarray, sim_root_w: np.ndarray, heading_mat: np.ndarray
) -> np.ndarray:
    """(189,) one reference frame relative to the simulated pelvis and heading."""
    return np.concatenate(
        [
            to_heading(ref_pos_w - sim_root_w, heading_mat).ravel(),
            rotations_to_heading_6d(ref_mat_w, heading_mat).ravel(),
        ]
    )


def build_observation(
    sim: BodyState, phase: np.ndarray | float, future_pos_w: np.ndarray, future_mat_w: np.ndarray
) -> np.ndarray:
    """The observation vector (float32), of one state or of a batch of B states (leading dimension):
    sim with (21, ...) or (B, 21, ...) fields, phase a float or (B,), future_pos_w (K, 21, 3) or
    (B, K, 21, 3), future_mat_w (K, 21, 3, 3) or (B, K, 21, 3, 3); (observation_size,) or (B, ...).

    The same features as own_state_features, the phase and reference_features per future frame,
    in that order; computed with one rotation into the heading frame for all vectors and one for
    all rotations of a state (this runs every control step)."""
    lead = sim.pos_w.shape[:-2]
    heading_mat = heading_rotation(heading_yaw(sim.mat_w[..., 0, :, :]))
    n = N_BODIES
    k = future_pos_w.shape[-3]
    root = sim.pos_w[..., :1, :]
    vectors_w = np.concatenate(
        [sim.pos_w[..., 1:, :] - root, sim.linvel_w, sim.angvel_w, (future_pos_w - root[..., None, :, :]).reshape(lead + (k * n, 3))],
        axis=-2,
    )
    vectors_h = to_heading(vectors_w, heading_mat)
    rot6 = rotations_to_heading_6d(
        np.concatenate([sim.mat_w, future_mat_w.reshape(lead + (k * n, 3, 3))], axis=-3), heading_mat
    )
    m = 3 * n - 1  # where the reference positions start in vectors_h
    flat = lead + (-1,)
    parts = [
        root[..., 0, 2:3],
        rot6[..., :n, :].reshape(flat),
        vectors_h[..., :m, :].reshape(flat),
        np.broadcast_to(np.asarray(phase, dtype=np.float64), lead)[..., None],
    ]
    for i in range(k):
        parts.append(vectors_h[..., m + i * n : m + (i + 1) * n, :].reshape(flat))
        parts.append(rot6[..., n + i * n : n + (i + 1) * n, :].reshape(flat))
    return np.concatenate(parts, axis=-1).astype(np.float32)
