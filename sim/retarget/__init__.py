"""Retargeting of clips onto the MuJoCo humanoid by inverse kinematics (mink).

    from sim.retarget import RetargetConfig, retarget_clip
    result = retarget_clip(clip, RetargetConfig())
    result.clip.qpos, result.clip.qvel, result.clip.meta["retarget"]

Command line: ``python -m sim.retarget clip.npz --out clip_qpos.npz`` (see ``--help``).
"""

from sim.retarget.config import RetargetConfig
from sim.retarget.errors import RetargetError
from sim.retarget.pipeline import RetargetResult, retarget_clip
from sim.retarget.targets import TargetFrame, make_targets

__all__ = ["RetargetConfig", "RetargetError", "RetargetResult", "TargetFrame", "make_targets", "retarget_clip"]
