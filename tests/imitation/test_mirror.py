"""Left-right mirror images of real clips (imitation.library.mirrored, TrainConfig.mirror)."""

from __future__ import annotations

import numpy as np

from cosmo.data.clip import Clip
from cosmo.data.skeletons import CANONICAL_JOINTS
from imitation.library import mirrored, retarget_all, with_mirrors


def test_a_mirror_image_swaps_the_sides_and_reflects_y_and_twice_is_the_clip(walk_raw_clip: Clip) -> None:
    m = mirrored(walk_raw_clip)
    la, ra = CANONICAL_JOINTS.index("l_ankle"), CANONICAL_JOINTS.index("r_ankle")
    np.testing.assert_allclose(m.positions[:, la], walk_raw_clip.positions[:, ra] * [1, -1, 1], atol=1e-6)
    np.testing.assert_array_equal(m.contacts, walk_raw_clip.contacts[:, ::-1])
    assert m.meta["mirrored"] and m.qpos is None
    twice = mirrored(m)
    np.testing.assert_allclose(twice.positions, walk_raw_clip.positions, atol=1e-6)
    assert not twice.meta["mirrored"]


def test_the_mirrored_walk_retargets_to_the_reflected_path(walk_raw_clip: Clip) -> None:
    short = Clip(positions=walk_raw_clip.positions[:60], fps=walk_raw_clip.fps, method="mocap", meta=walk_raw_clip.meta,
                 contacts=walk_raw_clip.contacts[:60])
    (name, original), (mirror_name, image) = retarget_all(with_mirrors([("walk", short)]))
    assert mirror_name == "walk_mirror"
    # the root's ground path is reflected: same x, negated y (within the IK's fit)
    np.testing.assert_allclose(image.qpos[:, 0], original.qpos[:, 0], atol=0.02)
    np.testing.assert_allclose(image.qpos[:, 1], -original.qpos[:, 1], atol=0.02)
