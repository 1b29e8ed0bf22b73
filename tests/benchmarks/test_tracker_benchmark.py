"""benchmarks/tracker.py's reuse of an earlier from-scratch run, and how it reports the tracker's training (no training here)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from benchmarks.tracker import recipe_summary, reusable_scratch, training_sentence
from imitation.config import TrainConfig


def _results(tmp_path: Path, **changes) -> Path:
    ppo = json.loads(json.dumps(dataclasses.asdict(TrainConfig().ppo)))
    ppo.update(changes.pop("ppo", {}))
    study = {"clip": "walk_a", "frames": 300, "budget": 1000, **changes,
             "runs": {"from scratch": {"samples_to_target": 640, "wall_s": 12.0, "curve": [], "config": ppo}}}
    path = tmp_path / "tracker.json"
    path.write_text(json.dumps({"command": "python benchmarks/tracker.py", "date": "d", "commit": "c", "machine": "m", "finetune": study}))
    return path


def test_a_matching_scratch_run_is_reused_and_says_where_from(tmp_path: Path) -> None:
    run = reusable_scratch(_results(tmp_path), "walk_a", 300, 1000)
    assert run["samples_to_target"] == 640
    assert run["reused_from"]["commit"] == "c"


@pytest.mark.parametrize(
    "changes, words",
    [({"clip": "walk_b"}, "its study was"), ({"budget": 500}, "its study was"), ({"ppo": {"n_epochs": 3}}, "other PPO settings")],
)
def test_a_scratch_run_of_another_clip_budget_or_ppo_setting_is_refused(tmp_path: Path, changes: dict, words: str) -> None:
    with pytest.raises(SystemExit, match=words):
        reusable_scratch(_results(tmp_path, **changes), "walk_a", 300, 1000)


def test_a_scratch_run_from_before_a_ppo_setting_reads_as_it_ran(tmp_path: Path) -> None:
    """A saved config without ppo.desired_kl ran on the schedule alone (run_folder.MIGRATIONS), which is
    today's default: reused. With the setting saved as something else, it is refused."""
    path = _results(tmp_path)
    record = json.loads(path.read_text())
    del record["finetune"]["runs"]["from scratch"]["config"]["desired_kl"]
    path.write_text(json.dumps(record))
    assert reusable_scratch(path, "walk_a", 300, 1000)["samples_to_target"] == 640
    with pytest.raises(SystemExit, match="other PPO settings"):
        reusable_scratch(_results(tmp_path, ppo={"desired_kl": 0.02}), "walk_a", 300, 1000)


def test_a_missing_results_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="no such file"):
        reusable_scratch(tmp_path / "absent.json", "walk_a", 300, 1000)


def test_a_recipe_trackers_whole_run_is_reported_from_its_record(tmp_path: Path) -> None:
    record = {"recipe": {"seed": 1, "velocity_feedforward": True}, "started": "2026-12-22T16:00:44+00:00",
              "phases": {"base": {"wall_s": 3900.0, "samples": 4500000}, "mirror": {"wall_s": 1900.0, "samples": 1500000}},
              "selection": {"wall_s": 100.0}, "total_wall_s": 5900.0}
    (tmp_path / "recipe.json").write_text(json.dumps(record))
    summary = recipe_summary(tmp_path)
    assert summary["seconds"] == {"base": 3900.0, "mirror": 1900.0, "selection": 100.0} and summary["velocity_feedforward"]
    sentence = training_sentence({"tracker_recipe": summary, "tracker_wall_h": 1.61})
    assert "1.64 h (base 3900 s, mirror 1900 s, selection 100 s)" in sentence and "seed 1" in sentence
    assert not summary["base_mirror"] and "mirror images" not in sentence  # a record from before base_mirror
    record["recipe"]["base_mirror"] = True
    (tmp_path / "recipe.json").write_text(json.dumps(record))
    assert "the base on the mirror images too" in training_sentence({"tracker_recipe": recipe_summary(tmp_path), "tracker_wall_h": 1.61})
    assert summary["gamma"] == 0.95 and "discount" not in sentence and not summary["prioritised_starts"]  # records from before them
    record["recipe"] |= {"gamma": 0.99, "prioritised_starts": True, "desired_kl": 0.02}
    (tmp_path / "recipe.json").write_text(json.dumps(record))
    sentence = training_sentence({"tracker_recipe": recipe_summary(tmp_path), "tracker_wall_h": 1.61})
    assert "PPO discount 0.99" in sentence and "start frames drawn by failure" in sentence and "KL-adaptive learning rate (0.02" in sentence
    assert training_sentence({"tracker_recipe": None, "tracker_wall_h": 2.29}) == "2.29 h of training."
    assert recipe_summary(tmp_path / "elsewhere") is None  # a tracker trained otherwise
    (tmp_path / "recipe.json").write_text(json.dumps({"recipe": {}}))
    with pytest.raises(SystemExit, match="not a recipe record"):
        recipe_summary(tmp_path)


def _row(successes: list[bool], g_mm: list[float]) -> dict:
    per_clip = {f"c{i}": {"normalized_return": 0.5 + 0.1 * ok, "normalized_length": 1.0 if ok else 0.5, "success_rate": float(ok),
                          "g_mpjpe_mm": g, "joint_limit_fraction": 0.0, "action_bound_fraction": 0.0}
                for i, (ok, g) in enumerate(zip(successes, g_mm))}
    return {"per_clip": per_clip}


def test_a_subset_of_a_group_is_scored_from_its_own_clips_and_whole_g_mpjpe_only_from_the_clips_performed_whole() -> None:
    from benchmarks.tracker import subset_row

    row = subset_row(_row([True, False, True, True], [100.0, 300.0, 60.0, 999.0]), ["c0", "c1", "c2"])
    s = row["summary"]
    assert row["clips"] == 3 and s["success_rate"] == pytest.approx(2 / 3)
    assert s["whole_g_mpjpe_mm"] == pytest.approx(80.0) and s["g_mpjpe_mm"] == pytest.approx(460 / 3)
    assert subset_row(_row([False], [50.0]), ["c0"])["summary"]["whole_g_mpjpe_mm"] is None


def test_the_targets_are_checked_per_group_and_a_missed_one_says_so() -> None:
    from benchmarks.tracker import CMU_WALKS_GROUP, HELD_OUT_WALKS, targets

    groups = {HELD_OUT_WALKS: {"summary": {"success_rate": 20 / 21, "whole_g_mpjpe_mm": 81.0}},
              CMU_WALKS_GROUP: {"summary": {"success_rate": 0.75, "whole_g_mpjpe_mm": 70.0}}}
    checks = {c["what"]: c for c in targets(groups)}
    assert checks["held-out walks: success"]["met"]  # 95.2 % >= 95 %
    assert not checks[f"{CMU_WALKS_GROUP}: success"]["met"]  # all 4 needed
    assert not checks["held-out walks performed whole: G-MPJPE"]["met"] and checks["held-out walks performed whole: G-MPJPE"]["value"] == "81 mm"
    assert set(checks) == {"held-out walks: success", f"{CMU_WALKS_GROUP}: success", "held-out walks performed whole: G-MPJPE"}


@pytest.mark.slow
def test_the_physical_row_is_the_physical_benchmarks_real_walks(bandai_dataset_path: Path, tmp_path: Path) -> None:
    from benchmarks.plausibility.clips import make_clips
    from benchmarks.tracker import GROUPS, HELD_OUT_WALKS, physical_walks
    from cosmo.data.clip import load_clip
    from imitation.library import gather_clips

    specs = make_clips([], [], 1, bandai_dataset_path, tmp_path, tmp_path)
    theirs = [load_clip(s["clip"]).meta["clip"] for s in specs if s["method"] == "mocap"]
    ours = [n for n, _ in physical_walks(gather_clips([bandai_dataset_path], GROUPS[HELD_OUT_WALKS]))]
    assert ours == theirs and len(set(ours)) == 21 and len({n.split("_")[2] for n in ours}) == 7  # every walk, every style
