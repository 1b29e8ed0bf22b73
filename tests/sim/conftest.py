"""Fixtures of the sim tests: the humanoid model and its rest pose."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim import humanoid
from sim.retarget.kinematics import rest_body_positions


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return humanoid.load_model(scene=True)


@pytest.fixture(scope="module")
def rest(model) -> np.ndarray:
    return rest_body_positions(model)
