import numpy as np

from cosmo.data.skeletons import JOINT_INDEX
from cosmo.models.batches import mirror
from cosmo.models.features import Frame2D, aux_features, frame_at, heading_angle


def t_pose(yaw: float, origin=(0.0, 0.0)) -> np.ndarray:
    """A crude pose facing `yaw`: hips and shoulders across the left direction."""
    p = np.zeros((21, 3))
    left = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    for side, sign in (("l", 1), ("r", -1)):
        p[JOINT_INDEX[f"{side}_hip"]] = 0.1 * sign * left + [0, 0, 0.9]
        p[JOINT_INDEX[f"{side}_shoulder"]] = 0.2 * sign * left + [0, 0, 1.4]
    p[:, :2] += origin
    return p


def test_heading_of_known_poses():
    for yaw in (0.0, 0.5, -2.0, 3.0):
        np.testing.assert_allclose(heading_angle(t_pose(yaw)), yaw, atol=1e-9)


def test_frame_round_trip_and_composition():
    rng = np.random.default_rng(0)
    f = Frame2D(np.array([1.0, -2.0]), 0.7)
    x = rng.normal(size=(10, 21, 3))
    np.testing.assert_allclose(f.to_world(f.to_local(x)), x, atol=1e-12)
    g = Frame2D(np.array([0.5, 0.1]), -0.3)
    np.testing.assert_allclose(f.then(g).to_world(x), f.to_world(g.to_world(x)), atol=1e-12)
    clip = np.stack([t_pose(1.2, (3.0, 4.0))] * 4)
    local = frame_at(clip).to_local(clip)
    np.testing.assert_allclose(heading_angle(local), 0.0, atol=1e-9)


def test_mirror_is_an_involution_and_swaps_feet():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(5, 21, 3))
    c = rng.random((5, 2)) > 0.5
    m, mc = mirror(x, c)
    back, bc = mirror(m, mc)
    np.testing.assert_allclose(back, x)
    np.testing.assert_array_equal(bc, c)
    np.testing.assert_allclose(m[:, JOINT_INDEX["l_hip"], 1], -x[:, JOINT_INDEX["r_hip"], 1])


def test_aux_features_root_velocity_and_position():
    clip = np.stack([t_pose(0.0, (0.1 * t, 0.0)) for t in range(6)])
    aux = aux_features(clip, np.ones((6, 2), bool))
    np.testing.assert_allclose(aux[1:, 0], 0.1)  # vx per frame
    np.testing.assert_allclose(aux[:, 3], 0.1 * np.arange(6))  # root x
    np.testing.assert_allclose(aux[:, 6:], 1.0)
