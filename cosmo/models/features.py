"""Motion features shared by the COSMO networks: root frames, alignment and normalisation.

All functions are pure and batched over leading axes. Positions are world
joint positions (..., T, 21, 3), Z up, metres. The *root* is the pelvis
projected on the ground; the *heading* is the pelvis' forward direction on
the ground plane (docs/DESIGN.md), estimated from the hips and shoulders:
left = (l_hip - r_hip) + (l_shoulder - r_shoulder), forward = left x up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from cosmo.data.skeletons import FOOT_JOINTS, JOINT_INDEX

_LH, _RH = JOINT_INDEX["l_hip"], JOINT_INDEX["r_hip"]
_LS, _RS = JOINT_INDEX["l_shoulder"], JOINT_INDEX["r_shoulder"]
_PELVIS = JOINT_INDEX["pelvis"]
FEET = np.array([j for pair in FOOT_JOINTS.values() for j in pair])
STATE_DIM = 63
AUX_DIM = 8  # root velocity (vx, vy, yaw rate), root position (x, y, pelvis z), contacts (l, r)


def heading_angle(positions: np.ndarray) -> np.ndarray:
    """(...,) yaw in radians of the forward direction (0 = +x, counter-clockwise)."""
    left = (positions[..., _LH, :] - positions[..., _RH, :]) + (positions[..., _LS, :] - positions[..., _RS, :])
    # forward = left x up = (left_y, -left_x, 0)
    return np.arctan2(-left[..., 0], left[..., 1])


def root_xy(positions: np.ndarray) -> np.ndarray:
    """(..., 2) ground projection of the pelvis."""
    return positions[..., _PELVIS, :2]


def rot_z(angle: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices about +z."""
    c, s = np.cos(angle), np.sin(angle)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


@dataclass(frozen=True)
class Frame2D:
    """A ground frame: origin (x, y) and yaw, mapping local -> world."""

    origin_xy: np.ndarray
    yaw: float

    def to_local(self, positions: np.ndarray) -> np.ndarray:
        shifted = positions - np.array([self.origin_xy[0], self.origin_xy[1], 0.0])
        return shifted @ rot_z(np.asarray(self.yaw))  # R^T x for row vectors: x @ R

    def to_world(self, positions: np.ndarray) -> np.ndarray:
        return positions @ rot_z(np.asarray(self.yaw)).T + np.array([self.origin_xy[0], self.origin_xy[1], 0.0])

    def then(self, local: Frame2D) -> Frame2D:
        """The world frame of `local` expressed in this frame."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        ox = self.origin_xy + np.array([c * local.origin_xy[0] - s * local.origin_xy[1], s * local.origin_xy[0] + c * local.origin_xy[1]])
        return Frame2D(ox, float(self.yaw + local.yaw))


def frame_at(positions: np.ndarray, t: int = 0) -> Frame2D:
    """The ground frame of frame t of a (T, 21, 3) clip."""
    return Frame2D(root_xy(positions[t]).astype(np.float64), float(heading_angle(positions[t])))


def wrap_angle(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def aux_features(local: np.ndarray, contacts: np.ndarray) -> np.ndarray:
    """(..., T, 8) content side inputs of a window already in its own frame:
    root velocity (vx, vy per frame, yaw rate), root position (x, y, pelvis z), contacts."""
    xy = root_xy(local)
    yaw = np.unwrap(heading_angle(local), axis=-1)
    vel = np.concatenate([np.diff(xy, axis=-2), np.diff(yaw, axis=-1)[..., None]], axis=-1)
    vel = np.concatenate([vel[..., :1, :], vel], axis=-2)
    pos = np.concatenate([xy, local[..., _PELVIS, 2:3]], axis=-1)
    return np.concatenate([vel, pos, contacts.astype(np.float64)], axis=-1)


@dataclass
class Normalizer:
    """Per-dimension mean/std, fitted on training data and saved with a model."""

    mean: np.ndarray
    std: np.ndarray

    @classmethod
    def fit(cls, x: np.ndarray, min_std: float = 1e-3) -> Normalizer:
        flat = x.reshape(-1, x.shape[-1]).astype(np.float64)
        return cls(flat.mean(0), np.maximum(flat.std(0), min_std))

    def encode(self, x):
        if isinstance(x, torch.Tensor):
            return (x - torch.as_tensor(self.mean, dtype=x.dtype)) / torch.as_tensor(self.std, dtype=x.dtype)
        return (x - self.mean) / self.std

    def decode(self, x):
        if isinstance(x, torch.Tensor):
            return x * torch.as_tensor(self.std, dtype=x.dtype) + torch.as_tensor(self.mean, dtype=x.dtype)
        return x * self.std + self.mean

    def state_dict(self) -> dict:
        return {"mean": torch.as_tensor(self.mean), "std": torch.as_tensor(self.std)}

    @classmethod
    def from_state_dict(cls, d: dict) -> Normalizer:
        return cls(d["mean"].numpy().astype(np.float64), d["std"].numpy().astype(np.float64))
