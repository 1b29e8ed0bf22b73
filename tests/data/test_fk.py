import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cosmo.data.fk import bone_lengths, forward_kinematics
from cosmo.data.rotations import quat_from_scipy


def test_chain_by_hand():
    parents = np.array([-1, 0, 1])
    offsets = np.array([[1.0, 2.0, 3.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    q = np.zeros((1, 3, 4))
    q[..., 0] = 1.0
    q[0, 1] = quat_from_scipy(Rotation.from_euler("z", 90, degrees=True))  # joint 1 turns its child
    pos, rot = forward_kinematics(parents, q, offsets)
    np.testing.assert_allclose(pos[0], [[1, 2, 3], [1, 3, 3], [0, 3, 3]], atol=1e-12)
    np.testing.assert_allclose(rot[0, 2], rot[0, 1], atol=1e-12)


def test_bone_lengths_invariant_under_rotations():
    rng = np.random.default_rng(1)
    parents = np.array([-1, 0, 1, 1, 3])
    offsets = rng.normal(size=(5, 3))
    q = quat_from_scipy(Rotation.random(40 * 5, random_state=rng)).reshape(40, 5, 4)
    pos, _ = forward_kinematics(parents, q, offsets)
    lengths = bone_lengths(pos, parents)
    np.testing.assert_allclose(lengths, np.broadcast_to(np.linalg.norm(offsets[1:], axis=1), lengths.shape), atol=1e-12)


def test_rejects_unordered_parents():
    with pytest.raises(ValueError, match="topologically"):
        forward_kinematics(np.array([-1, 2, 0]), np.tile([1.0, 0, 0, 0], (1, 3, 1)), np.zeros((3, 3)))
