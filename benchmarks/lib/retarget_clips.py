"""The real and generated clips the retargeting benchmarks run on.

Real: 20 Bandai-2 clips (walk, run, turns, wave, raise hands, several styles), every CMU clip of
../shared/mocap (the 31-joint BVH conversion, its 131_xx variant naming, native ASF/AMC), and a
rig only a user map describes: a Bandai take the benchmarks do not otherwise use, its joints
renamed and its unit left for the loader to infer (the map file is written beside it).
Generated: COSMO and linear-seam clips between the physical-plausibility benchmark's s_0, s_L.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from cosmo.data.clip import Clip
from cosmo.data.contacts import foot_contacts
from cosmo.data.loader import load_motion
from cosmo.data.skeletons import BUILTIN_MAPS, load_map

BANDAI = (
    "walk_normal_001", "walk_active_002", "walk_elderly_003", "walk_feminine_004",
    "run_normal_001", "run_active_002", "run_masculine_003", "run_youthful_004",
    "walk-turn-left_normal_001", "walk-turn-left_exhausted_002", "walk-turn-left_youthful_003",
    "walk-turn-right_normal_001", "walk-turn-right_feminine_002", "walk-turn-right_masculine_003",
    "wave-both-hands_normal_001", "wave-both-hands_active_002", "wave-both-hands_elderly_003",
    "raise-up-both-hands_normal_001", "raise-up-both-hands_exhausted_002", "raise-up-both-hands_youthful_003",
)
CMU = ("02_01.bvh", "12_01_walk.bvh", "131_01.bvh", "131_02.bvh", "01_01.bvh", "asf_amc/01_01.amc")
#: The Bandai take renamed into a user-map rig.
USER_RIG_SOURCE = "dataset-2_walk_youthful_005.bvh"


def _clip(name: str, motion, path: Path, rig: str) -> tuple[str, str, Clip]:
    pos = motion.positions.astype(np.float32)
    meta = {"source": str(path), "rig": rig}
    return name, rig, Clip(pos, motion.fps, "mocap", meta, contacts=foot_contacts(pos, motion.fps))


def renamed_rig(bvh: Path, out_dir: Path, prefix: str = "ctrl_") -> tuple[Path, Path]:
    """Write `bvh` with every joint renamed (`prefix` + lower-case name + a number) and a user map
    (JSON, no unit: the loader infers it) for the new names; returns (bvh path, map path)."""
    text = bvh.read_text()
    names = re.findall(r"^\s*(?:ROOT|JOINT)\s+(\S+)", text, flags=re.MULTILINE)
    new = {n: f"{prefix}{n.lower()}_{i:02d}" for i, n in enumerate(names)}
    renamed = re.sub(r"^(\s*(?:ROOT|JOINT)\s+)(\S+)", lambda m: m.group(1) + new[m.group(2)], text, flags=re.MULTILINE)
    out_dir.mkdir(parents=True, exist_ok=True)
    out_bvh = out_dir / f"user_rig_{bvh.stem}.bvh"
    out_bvh.write_text(renamed)
    builtin = BUILTIN_MAPS["bandai_namco"]
    mapping = {"name": "user_rig", "up": builtin.up, "joints": {c: new[s] for c, s in builtin.joints.items()}}
    out_map = out_dir / "user_rig_map.json"
    out_map.write_text(json.dumps(mapping, indent=1) + "\n")
    return out_bvh, out_map


def real_clips(mocap: Path, scratch: Path) -> list[tuple[str, str, Clip]]:
    """(name, rig, clip) of every real clip (module docstring); `scratch` holds the user rig."""
    out = []
    for stem in BANDAI:
        path = mocap / "bandai_namco_2" / f"dataset-2_{stem}.bvh"
        out.append(_clip(path.stem, load_motion(path), path, "bandai_namco"))
    for rel in CMU:
        path = mocap / "cmu" / rel
        motion = load_motion(path)
        name = path.stem + ("_amc" if path.suffix == ".amc" else "")
        rig = "cmu_asf" if path.suffix == ".amc" else ("cmu_131" if path.stem.startswith("131_") else "cmu_bvh")
        out.append(_clip(name, motion, path, rig))
    bvh, map_path = renamed_rig(mocap / "bandai_namco_2" / USER_RIG_SOURCE, scratch)
    out.append(_clip(bvh.stem, load_motion(bvh, skeleton_map=load_map(map_path)), bvh, "user_map"))
    return out


def generated_clips(data: Path, models: Path, cache: Path, n: int) -> list[tuple[str, str, Clip]]:
    """(name, method, clip) of n COSMO and n linear-seam clips: the first committed evaluation pair, seeds
    0..n-1 (benchmarks.plausibility.clips)."""
    from benchmarks.lib.pairs import load_pairs
    from benchmarks.plausibility.clips import make_clips
    from cosmo.data.clip import load_clip

    specs = make_clips(["cosmo", "linear"], load_pairs()[:1], n, data, models, cache, mocap_clips=1)
    return [(f"{s['method']}_{s['seed']}", s["method"], load_clip(s["clip"])) for s in specs if s["method"] != "mocap"]
