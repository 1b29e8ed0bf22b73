import numpy as np
import pytest

from cosmo.data.contacts import foot_contacts, planted_heights
from cosmo.data.skeletons import JOINT_INDEX


def feet_frames(n):
    pos = np.zeros((n, 21, 3))
    pos[:, :, 2] = 1.0
    for side in ("l", "r"):
        pos[:, JOINT_INDEX[f"{side}_ankle"], 2] = 0.08
        pos[:, JOINT_INDEX[f"{side}_toe"], 2] = 0.02
    return pos


def test_planted_foot_is_in_contact_and_sliding_or_lifted_is_not():
    n = 60
    pos = feet_frames(n)
    # right foot slides at 1 m/s for the first half, then lifts 20 cm for the second
    for j in ("r_ankle", "r_toe"):
        pos[: n // 2, JOINT_INDEX[j], 0] = np.arange(n // 2) / 30.0
        pos[n // 2 :, JOINT_INDEX[j], 0] = pos[n // 2 - 1, JOINT_INDEX[j], 0]
        pos[n // 2 :, JOINT_INDEX[j], 2] += 0.2
    pos[0, JOINT_INDEX["r_ankle"], 2] = pos[0, JOINT_INDEX["r_toe"], 2] = -5  # percentile is robust
    c = foot_contacts(pos, 30.0)
    assert c[:, 0].all()
    assert not c[2 : n // 2 - 2, 1].any()
    assert not c[n // 2 + 2 :, 1].any()


def test_real_walk_alternates_feet(bandai_dir):
    from cosmo.data.loader import load_motion

    m = load_motion(bandai_dir / "dataset-2_walk_normal_001.bvh")
    c = foot_contacts(m.positions, m.fps)
    assert 0.4 < c[:, 0].mean() < 0.9 and 0.4 < c[:, 1].mean() < 0.9
    assert c.any(axis=1).mean() > 0.9  # walking: almost always a foot down
    assert (~c).all(axis=1).mean() < 0.1
    switches = np.abs(np.diff(c[:, 0].astype(int))).sum()
    assert switches >= 4


def test_pinned_planted_heights_keep_a_late_change_from_relabelling_the_first_frames(bandai_dir):
    from cosmo.data.loader import load_motion

    pos = load_motion(bandai_dir / "dataset-2_walk_normal_001.bvh").positions[:200].astype(np.float64)
    sunk = pos.copy()
    sunk[120:, :, 2] -= 0.04  # the clip's end 4 cm lower: every percentile drops
    own = planted_heights(pos)
    np.testing.assert_array_equal(foot_contacts(pos, 30.0, planted_z=own), foot_contacts(pos, 30.0))
    early = slice(0, 118)
    assert (foot_contacts(sunk, 30.0)[early] != foot_contacts(pos, 30.0)[early]).any()
    np.testing.assert_array_equal(foot_contacts(sunk, 30.0, planted_z=own)[early], foot_contacts(pos, 30.0)[early])
    with pytest.raises(ValueError, match=r"planted_z must be \(2, 2\)"):
        foot_contacts(pos, 30.0, planted_z=np.zeros(2))
