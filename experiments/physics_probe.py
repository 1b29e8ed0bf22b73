"""A quick physics verdict on composed clips: the residual root force their retargeted motion needs,
and whether the shipped tracker performs each of their pieces.

Tracking a whole generated clip from frame 0 fails on the first piece that cannot be performed,
and says nothing of the rest. The probe starts the shipped tracker (zero-shot, deterministic) at
the first frame of every piece after s_0 (each transition and each reference: the layout's seams)
and at the middle of every reference, and counts how many of these starts it tracks for
`horizon_frames` (2 s) without early termination (or to the clip's end): the survival rate. Real
motion survives nearly every start; a piece that no body can perform, none.

    from experiments.physics_probe import probe
    probe([(name, clip, seams), ...], tracker=Path("models/tracker"))
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from cosmo.data.clip import Clip
from imitation.library import retarget_all, save_library

HORIZON_FRAMES = 60


def probe_starts(seams: list[int] | None, n_frames: int, horizon: int = HORIZON_FRAMES) -> list[int]:
    """Start frames: every seam (the first frame of every piece after s_0) and the middle of every
    other piece (the references), only starts with at least 2 frames after them; for a clip without
    seams, every `horizon` frames while a whole horizon fits."""
    if not seams:  # whole horizons only (a short tail would count as tracked)
        return list(range(0, max(n_frames - horizon, 1), horizon))
    else:
        bounds = sorted(set(int(s) for s in seams))
        pieces = list(zip(bounds[:-1], bounds[1:]))
        starts = sorted(set(bounds) | {(a + b) // 2 for a, b in pieces[1::2]})
    return [s for s in starts if s <= n_frames - 3]


def root_force_ratio(clip: Clip, model) -> float:
    """Mean |residual root force| / (m g) of a retarget's qpos/qvel on the humanoid `model` (sim.metrics.dynamics)."""
    from sim.metrics.dynamics import residual_root_wrench, root_force_ratios

    return root_force_ratios(residual_root_wrench(model, clip.qpos, clip.qvel, clip.fps), model)[0]


def track_starts(library: Path, tracker: Path, starts: list[list[int]], horizon: int = HORIZON_FRAMES) -> list[list[int]]:
    """Frames tracked (at most `horizon`; the clip's end counts as the whole horizon) from each start of each clip of a library."""
    from imitation.env import TrackingEnv
    from imitation.evaluate import load_policy
    from imitation.judge import track

    policy = load_policy(tracker)
    env = TrackingEnv(clip_path=library, config=policy.train_config.env.for_evaluation())
    out = []
    try:
        for k, clip_starts in enumerate(starts):
            tracked = []
            for start in clip_starts:
                steps, termination, _ = track(env, policy, start, start + horizon, clip=k)
                tracked.append(horizon if termination == "clip_end" else steps)
            out.append(tracked)
    finally:
        env.close()
    return out


def probe(clips: list[tuple[str, Clip, list[int] | None]], tracker: Path, workers: int = 2,
          horizon: int = HORIZON_FRAMES) -> dict:
    """Per clip and pooled: root force ratio, survival rate over the probe starts and mean frames
    tracked (of `horizon`). clips: (name, canonical clip, seams or None)."""
    retargeted = retarget_all([(n, c) for n, c, _ in clips], workers=workers)
    starts = [probe_starts(s, c.n_frames, horizon) for (_, c, s) in clips]
    with tempfile.TemporaryDirectory() as tmp:
        library = save_library(Path(tmp) / "probe.npz", retargeted)
        tracked = track_starts(library, tracker, starts, horizon)
    from sim.humanoid import load_model

    model = load_model()
    per_clip = {}
    for (name, clip), t in zip(retargeted, tracked):
        per_clip[name] = {"root_force_ratio": root_force_ratio(clip, model), "survival": float(np.mean(np.array(t) >= horizon)),
                          "tracked_frames": float(np.mean(t)), "starts": len(t)}
    all_t = np.concatenate([np.array(t) for t in tracked])
    return {
        "horizon_frames": horizon,
        "root_force_ratio": float(np.mean([v["root_force_ratio"] for v in per_clip.values()])),
        "survival": float(np.mean(all_t >= horizon)),
        "tracked_frames": float(all_t.mean()),
        "starts": int(len(all_t)),
        "per_clip": per_clip,
    }
