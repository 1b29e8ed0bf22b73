import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cosmo.data import rotations as R


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def random_quats(rng, n):
    return R.quat_from_scipy(Rotation.random(n, random_state=rng))


@pytest.mark.parametrize("order", ["XYZ", "ZXY", "ZYX", "YXZ", "XZY", "YZX"])
def test_euler_matches_matrix_product(order, rng):
    angles = rng.uniform(-180, 180, size=(50, 3))
    q = R.quat_from_euler(order, angles)
    basis = {"X": 0, "Y": 1, "Z": 2}
    for k in range(5):
        mats = [Rotation.from_rotvec(np.eye(3)[basis[a]] * np.radians(angles[k, i])).as_matrix() for i, a in enumerate(order)]
        expected = mats[0] @ mats[1] @ mats[2]
        np.testing.assert_allclose(R.quat_to_matrix(q[k]), expected, atol=1e-12)


def test_group_axioms(rng):
    a, b, c = (random_quats(rng, 100) for _ in range(3))
    identity = np.array([1.0, 0, 0, 0])
    np.testing.assert_allclose(R.quat_mul(R.quat_mul(a, b), c), R.quat_mul(a, R.quat_mul(b, c)), atol=1e-12)
    np.testing.assert_allclose(R.quat_mul(a, identity), a, atol=1e-15)
    prod = R.quat_mul(a, R.quat_conj(a))
    np.testing.assert_allclose(np.abs(prod[:, 0]), 1.0, atol=1e-12)
    np.testing.assert_allclose(prod[:, 1:], 0.0, atol=1e-12)


def test_rotate_matches_matrix_and_product(rng):
    a, b = random_quats(rng, 64), random_quats(rng, 64)
    v = rng.normal(size=(64, 3))
    np.testing.assert_allclose(R.quat_rotate(a, v), np.einsum("nij,nj->ni", R.quat_to_matrix(a), v), atol=1e-12)
    np.testing.assert_allclose(R.quat_rotate(R.quat_mul(a, b), v), R.quat_rotate(a, R.quat_rotate(b, v)), atol=1e-12)


def test_matrix_round_trip(rng):
    q = random_quats(rng, 64)
    back = R.quat_from_matrix(R.quat_to_matrix(q))
    np.testing.assert_allclose(R.angle_between(q, back), 0.0, atol=1e-6)
    assert np.all(back[:, 0] >= 0)


def test_slerp_endpoints_constant_speed_and_shortest_arc(rng):
    q0, q1 = random_quats(rng, 32), random_quats(rng, 32)
    np.testing.assert_allclose(R.angle_between(R.quat_slerp(q0, q1, 0.0), q0), 0, atol=1e-6)
    np.testing.assert_allclose(R.angle_between(R.quat_slerp(q0, q1, 1.0), q1), 0, atol=1e-6)
    total = R.angle_between(q0, q1)
    for t in (0.25, 0.5, 0.8):
        qt = R.quat_slerp(q0, q1, t)
        np.testing.assert_allclose(R.angle_between(q0, qt), t * total, atol=1e-6)
    # -q1 is the same rotation: slerp must take the same (short) path
    np.testing.assert_allclose(R.angle_between(R.quat_slerp(q0, -q1, 0.5), R.quat_slerp(q0, q1, 0.5)), 0, atol=1e-6)
    # nearly equal quaternions take the nlerp branch without NaNs
    near = R.quat_normalize(q0 + 1e-9)
    assert np.all(np.isfinite(R.quat_slerp(q0, near, 0.5)))


def test_bad_euler_order():
    with pytest.raises(ValueError, match="three of"):
        R.quat_from_euler("XYW", np.zeros(3))
