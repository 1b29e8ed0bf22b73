"""benchmarks/performed.py's parts: the request cache, the measures on real motion, the row summaries."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks.lib.generation_metrics import DEFAULT_JUNCTIONS
from benchmarks.lib.pairs import load_pairs
from benchmarks.performing import requests
from benchmarks.performing.measures import kinematic_measures
from benchmarks.performing.report import summarize
from cosmo.data.clip import Clip, save_clip
from imitation.perform import PerformConfig


@pytest.mark.slow
def test_a_request_is_made_once_and_then_read_from_its_cache(tmp_path: Path, monkeypatch, models_dir: Path) -> None:
    made = []
    real = requests.generate

    def counted(args):
        made.append(args)
        return real(args)

    monkeypatch.setattr(requests, "generate", counted)
    pair = load_pairs()[0]
    first = requests.run_request("COSMO, kinematic", 0, pair, 0, tmp_path, models_dir, None, 480, PerformConfig())
    again = requests.run_request("COSMO, kinematic", 0, pair, 0, tmp_path, models_dir, None, 480, PerformConfig())
    assert len(made) == 1 and made[0].start == pair.start and made[0].content == requests.CONTENT
    assert again == first and (tmp_path / first["clip_file"]).is_file()
    other = requests.run_request("COSMO, kinematic", 0, pair, 1, tmp_path, models_dir, None, 480, PerformConfig())
    assert len(made) == 2 and other["clip_file"] != first["clip_file"]


@pytest.mark.slow
def test_jerk_and_seam_jerk_rise_when_a_real_walk_is_shaken(ref_walk: Clip) -> None:
    """Independent expectation: noise at the default junction frames raises the seam jerk far more than the mean."""
    clean = kinematic_measures(ref_walk)
    shaken = np.array(ref_walk.positions, dtype=np.float64)
    for s in DEFAULT_JUNCTIONS:
        if s < len(shaken):
            shaken[s] += 0.02  # a 2 cm step of every joint at each junction
    noisy = kinematic_measures(Clip(shaken.astype(np.float32), ref_walk.fps, "mocap", dict(ref_walk.meta)))
    assert noisy["seam_jerk_mm"] > clean["seam_jerk_mm"] + 10
    assert noisy["seam_jerk_mm"] - clean["seam_jerk_mm"] > 3 * (noisy["jerk_mm"] - clean["jerk_mm"])
    assert 0 < clean["root_force_ratio"] < 0.5 and clean["skate_mm_per_frame"] > 0


def _record(row: str, pair: int, seed: int, whole: bool | None, exact: bool, clip_file: str) -> dict:
    r = {"row": row, "pair": pair, "seed": seed, "seconds": 10.0, "clip_file": clip_file,
         "measures": {"judge": {"exact_whole": exact, "perturbed_whole": 1.0 if exact else 0.0}, "root_force_ratio": 0.1,
                      "skate_mm_per_frame": 5.0, "jerk_mm": 1.0, "seam_jerk_mm": 2.0}}
    if whole is not None:
        r["performed"] = {"whole": whole, "goal_error": {"root_m": 0.2, "heading_deg": 5.0} if whole else None,
                          "plan_deviation": {"root_relative_mpjpe_mm": 80.0}}
    return r


def test_a_performed_row_is_judged_over_its_whole_clips_only(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    for name in ("k0", "k1", "p0", "p1"):
        save_clip(tmp_path / f"{name}.npz", Clip(rng.normal(size=(20, 21, 3)).astype(np.float32), 30.0, "cosmo", {}))
    results = [_record("COSMO, kinematic", 0, 0, None, False, "k0.npz"), _record("COSMO, kinematic", 0, 1, None, False, "k1.npz"),
               _record("COSMO, performed", 0, 0, True, True, "p0.npz"), _record("COSMO, performed", 0, 1, False, False, "p1.npz")]
    kinematic, performed = summarize(results, tmp_path)
    assert kinematic["whole_share"] is None and kinematic["judge_exact_whole"] == 0.0 and kinematic["judged_clips"] == 2
    assert performed["whole_share"] == 0.5
    assert performed["judge_exact_whole"] == 1.0 and performed["judged_clips"] == 1  # the clip that was not whole is not judged
    assert performed["goal_root_m"] == pytest.approx(0.2)
    # APD of the performed pair against the kinematic pair: other clips, another ratio than 1
    assert performed["apd_vs_kinematic_cosmo"] != pytest.approx(1.0)
    json.dumps(summarize(results, tmp_path))  # the page's JSON takes it
