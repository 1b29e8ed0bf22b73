"""A shipped policy's lineage (imitation.lineage): each export appends its stage to its init's."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cosmo.data.clip import save_clip
from imitation import train
from imitation.errors import RunFolderError
from imitation.export import export_policy
from imitation.lineage import LINEAGE, Stage, code_commit, read_lineage, with_scores, write_lineage
from imitation.run_folder import trained_samples

SMALL = ["--ppo.n-steps", "64", "--ppo.batch-size", "64", "--ppo.n-epochs", "1", "--ppo.policy-layers", "32",
         "--ppo.value-layers", "32", "--envs", "1", "--eval-every", "64", "--checkpoint-every", "64", "--no-progress-bar",
         "--no-tensorboard"]
REPO = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_two_exports_continue_one_lineage(walk_clip, tmp_path: Path) -> None:
    clip = save_clip(tmp_path / "walk.npz", walk_clip)
    assert train.main(["--clip", str(clip), "--out", str(tmp_path / "a"), "--timesteps", "64", *SMALL]) == 0
    first = read_lineage(export_policy(tmp_path / "a", tmp_path / "shipped"))
    assert [s.stage for s in first] == [1] and first[0].init is None and first[0].samples == first[0].total_samples == 64
    assert first[0].commit == code_commit(REPO) and first[0].date and first[0].hours > 0
    assert train.main(["--clip", str(clip), "--init", str(tmp_path / "shipped"), "--out", str(tmp_path / "b"), "--timesteps", "128", *SMALL]) == 0
    shipped = export_policy(tmp_path / "b", tmp_path / "shipped")  # replaces the folder it continued, as a new stage does
    stages = read_lineage(shipped)
    assert [s.stage for s in stages] == [1, 2] and stages[0] == first[0]
    assert stages[1].init == "shipped" and stages[1].samples == 128 and stages[1].total_samples == 192
    assert trained_samples(shipped / "final_model.zip") == stages[1].total_samples
    assert "--init shipped" in stages[1].how and stages[1].data["n_clips"] == 1
    record = json.loads((shipped / "config.json").read_text())  # no path of this machine: relative to where it is shipped
    assert (record["train"]["init"], record["train"]["clip"], record["train"]["out"]) == ("shipped", "walk.npz", "b")


def test_scores_go_to_the_last_stage_and_a_bad_record_is_named(tmp_path: Path) -> None:
    stage = Stage(stage=1, how="h", data={}, samples=1, total_samples=1, hours=0.1, commit=None, date="d")
    write_lineage(tmp_path, [stage, Stage(**{**stage.__dict__, "stage": 2})])
    scored = with_scores(read_lineage(tmp_path), "val", {"groups": {"validation walks": {"success_rate": 1.0}}})
    assert scored[0].scores == {} and scored[1].scores["val"]["groups"]["validation walks"]["success_rate"] == 1.0
    with pytest.raises(RunFolderError, match=r"numbered 1\.\.2 in order, got \[2, 1\]"):
        write_lineage(tmp_path, scored[::-1])
    assert len(read_lineage(tmp_path)) == 2  # the refused write left the file as it was
    with pytest.raises(RunFolderError, match="no lineage to record scores in"):
        with_scores([], "val", {})
    (tmp_path / LINEAGE).write_text(json.dumps({"stages": [{"stage": 1}]}))
    with pytest.raises(RunFolderError, match=r"lineage.json is not a lineage record .*'how'"):
        read_lineage(tmp_path)
    assert read_lineage(tmp_path / "elsewhere") == []


def test_the_shipped_tracker_records_its_lineage() -> None:
    stages = read_lineage(REPO / "models" / "tracker")
    assert stages and stages[-1].total_samples == trained_samples(REPO / "models" / "tracker" / "final_model.zip")
    assert sum(s.samples for s in stages) == stages[-1].total_samples
    assert all(s.commit and s.hours > 0 for s in stages)
