"""Tiny handwritten BVH files for edge cases (written by the tests themselves)."""

from __future__ import annotations

CHAIN = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition {root_order}
  JOINT Arm
  {
    OFFSET 0 10 0
    CHANNELS {arm_channels}
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: {n}
Frame Time: {dt}
{data}
"""


def chain_bvh(data: str, n: int, dt: float = 0.0333333, root_order: str = "Zrotation Xrotation Yrotation",
              arm_channels: str = "3 Zrotation Xrotation Yrotation") -> str:
    fields = {"{root_order}": root_order, "{arm_channels}": arm_channels, "{n}": str(n), "{dt}": str(dt), "{data}": data}
    text = CHAIN
    for key, value in fields.items():
        text = text.replace(key, value)
    return text


def skeleton_bvh(joint_names: list[str], frames: int = 3) -> str:
    """A star skeleton: every joint a child of the first, 3 rotation channels each."""
    root, rest = joint_names[0], joint_names[1:]
    body = "".join(
        f"  JOINT {name}\n  {{\n    OFFSET {i + 1} 0 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
        f"    End Site\n    {{\n      OFFSET 1 0 0\n    }}\n  }}\n"
        for i, name in enumerate(rest)
    )
    n_ch = 6 + 3 * len(rest)
    line = " ".join(["0"] * n_ch)
    return (
        f"HIERARCHY\nROOT {root}\n{{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
        f"{body}}}\nMOTION\nFrames: {frames}\nFrame Time: 0.0333333\n" + "\n".join([line] * frames) + "\n"
    )
