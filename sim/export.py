"""`python -m sim.export CLIP --out FILE.bvh | FILE.npz`: the humanoid's own motion out of the project.

CLIP is a retargeted clip file (it carries the humanoid's qpos: `python -m sim.retarget`, or the
simulated trajectory a tracking evaluation writes). `--out FILE.bvh` writes the humanoid's 21
canonical body origins by its forward kinematics as BVH (cosmo.data.bvh_export: canonical joint
names, centimetres, Y up, the clip's frame rate); `--out FILE.npz` writes a plain qpos file for
other physics trackers: qpos (T, nq), qvel (T, nv), fps, and the names of the qpos/qvel columns
(root position xyz and quaternion wxyz, then the hinge joints in model order). Written atomically.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from cosmo.cli import cli_main
from cosmo.data.atomic import atomic_path
from cosmo.data.bvh_export import write_bvh
from cosmo.data.clip import Clip, load_clip
from cosmo.data.errors import MotionDataError
from sim import humanoid
from sim.retarget.kinematics import body_positions

ROOT_QPOS_NAMES = ("root_x", "root_y", "root_z", "root_qw", "root_qx", "root_qy", "root_qz")
ROOT_QVEL_NAMES = ("root_vx", "root_vy", "root_vz", "root_wx", "root_wy", "root_wz")


def humanoid_qpos(clip: Clip) -> tuple[np.ndarray, np.ndarray]:
    """(qpos, qvel) of a retargeted clip, checked against the humanoid; a clear error otherwise."""
    model = humanoid.load_model(scene=True)
    if clip.qpos is None or clip.qvel is None:
        raise MotionDataError("the clip has no humanoid trajectory (qpos/qvel): retarget it first with python -m sim.retarget")
    if clip.qpos.shape[1] != model.nq or clip.qvel.shape[1] != model.nv:
        raise MotionDataError(f"the clip's qpos/qvel have {clip.qpos.shape[1]}/{clip.qvel.shape[1]} columns; "
                              f"this humanoid has nq={model.nq}, nv={model.nv}: retarget it again")
    return clip.qpos, clip.qvel


def export_humanoid(source: Path, out: Path) -> str:
    """Write a retargeted clip's humanoid motion as BVH or a qpos file; a line saying what."""
    suffix = out.suffix.lower()
    if suffix not in (".bvh", ".npz"):
        raise MotionDataError(f"--out {out}: the format comes from the suffix, one of ['.bvh', '.npz']")
    clip = load_clip(source)
    qpos, qvel = humanoid_qpos(clip)
    if suffix == ".bvh":
        write_bvh(out, body_positions(humanoid.load_model(scene=True), qpos), clip.fps)
        return f"wrote {out}: the humanoid's {len(qpos)} frames at {clip.fps:g} fps as BVH"
    hinges = humanoid.hinge_joint_names(humanoid.load_model(scene=True))
    with atomic_path(out, suffix=".npz") as tmp:
        np.savez(tmp, qpos=qpos, qvel=qvel, fps=np.float64(clip.fps), qpos_names=np.array(ROOT_QPOS_NAMES + hinges),
                 qvel_names=np.array(ROOT_QVEL_NAMES + hinges), source=np.array(str(source)))
    return f"wrote {out}: qpos {qpos.shape}, qvel {qvel.shape} at {clip.fps:g} fps"


@cli_main
def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m sim.export", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("clip", type=Path, help="retargeted clip file (.npz with qpos, qvel)")
    p.add_argument("--out", type=Path, required=True, help="FILE.bvh (the humanoid's bodies) or FILE.npz (qpos, qvel)")
    args = p.parse_args(argv)
    print(export_humanoid(args.clip, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
