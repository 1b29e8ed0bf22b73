"""The physical-plausibility benchmark's quick run (what CI runs), its cache and both backends."""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from benchmarks.lib.common import REPO
from benchmarks.physical_plausibility import main
from benchmarks.plausibility.backends import BackendError, run_jobs
from benchmarks.plausibility.clips import METHODS
from benchmarks.plausibility.stages import JobSettings


def copy_inputs(cache: Path, to: Path) -> None:
    """A quick run's generated clips, and its rivals when it trained them (once every rival ships in
    models/ it reads them from there and its cache holds none), into another cache."""
    shutil.copytree(cache / "clips", to / "clips")
    if (cache / "rivals").is_dir():
        shutil.copytree(cache / "rivals", to / "rivals")


#: The methods the reruns (cache, backends, interruptions, fine-tuning) run: one of each kind (the shipped
#: generator, a rival through the clean-up, a parametric rival), beside the mocap row; the first run has every method.
FEW = tuple(m for m in METHODS if m in ("cosmo", "gan", "linear-improved"))  # in the table's order


def few(table: dict) -> dict:
    """The rows of FEW and mocap, in a run's order."""
    return {m: row for m, row in table.items() if m in (*FEW, "mocap")}


def quick(data: Path, cache: Path, out: Path, *extra: str) -> dict:
    assert main(["--quick", "--workers", "2", "--data", str(data), "--cache", str(cache), "--out", str(out), *extra]) == 0
    return json.loads((out / "physical_plausibility_quick.json").read_text())


def assert_same_table(table: dict, expected: dict) -> None:
    """The same rows, columns and counts, and every figure equal to 1e-4 relative. Not bitwise: the
    same clip retargeted in another process has once differed by 1e-5 relative (a CI run; the IK's
    limit demand 45.10114 against 45.10067 deg), which every figure computed from it inherits. A
    stage's result mixed up with another clip's differs far more: the two COSMO rows' knee-bend
    errors differ by 7e-3 relative. The limit-demand columns get 1e-2: they come from an IK fit with
    no bounds, which on a nonsense pose (the quick GAN's) amplifies those round-off differences (its
    largest ask once 155.307 against 155.421 deg in two processes, 7e-4 relative); a mix-up still
    shows in every other column of the row, which keep 1e-4."""
    assert list(table) == list(expected)
    for method, row in expected.items():
        assert list(table[method]) == list(row), method
        for key, value in row.items():
            got = table[method][key]
            if isinstance(value, list):
                rel = 1e-2 if key.startswith("limit_demand") else 1e-4
                assert got == pytest.approx(value, rel=rel, abs=1e-9), (method, key)
            else:
                assert got == value, (method, key)


@pytest.fixture(scope="module")
def process_run(bandai_dataset_path: Path, tmp_path_factory) -> tuple[Path, dict]:
    """The quick run with the shipped tracker, zero-shot (what the benchmark does by default)."""
    root = tmp_path_factory.mktemp("pp_process")
    return root, quick(bandai_dataset_path, root / "cache", root / "out")


@pytest.fixture(scope="module")
def finetune_run(bandai_dataset_path: Path, process_run, tmp_path_factory) -> tuple[Path, dict]:
    """The quick run with the tracker fine-tuned on each clip (a policy and a learning curve per clip)."""
    root = tmp_path_factory.mktemp("pp_finetune")
    (root / "cache").mkdir()
    copy_inputs(process_run[0] / "cache", root / "cache")
    return root, quick(bandai_dataset_path, root / "cache", root / "out", "--finetune", "1024", "--methods", *FEW)


@pytest.mark.slow
def test_the_mocap_row_is_what_sim_metrics_and_the_judge_find_on_its_clip(process_run) -> None:
    """The tests below compare the table with the benchmark's own first run; this one anchors it: the real
    clip's row recomputed outside the benchmark (retargeted and measured in this process, tracked by
    imitation.judge rather than the benchmark's evaluation)."""
    from cosmo.data.clip import load_clip
    from imitation.judge import TrackerJudge
    from sim.metrics.report import clip_metrics
    from sim.retarget.pipeline import retarget_clip

    root, record = process_run
    (clip_path,) = (root / "cache" / "clips").glob("mocap_*.npz")
    retargeted = retarget_clip(load_clip(clip_path)).clip
    humanoid = clip_metrics(retargeted)["humanoid"]
    row = record["table"]["mocap"]
    assert row["skate_mm_per_frame"][0] == pytest.approx(humanoid["skate_mm_per_frame"], rel=1e-3)
    assert row["root_force_ratio"][0] == pytest.approx(humanoid["root_force_ratio"], rel=1e-3)
    verdict = TrackerJudge(REPO / record["settings"]["tracker"]).verdict(retargeted)
    assert (row["normalized_length"][0] == 1.0) == verdict.passed


@pytest.mark.slow
def test_quick_run_measures_every_method_and_mocap(process_run) -> None:
    root, record = process_run
    assert list(record["table"]) == [*METHODS, "mocap"]
    for method, row in record["table"].items():
        assert row["clips"] == 1
        for key in ("knee_bend_error_deg", "limit_demand_fraction", "root_force_ratio", "skate_mm_per_frame",
                    "normalized_return", "normalized_length", "joint_limit_fraction"):
            assert math.isfinite(row[key][0]), (method, key)
        assert 0.0 <= row["normalized_length"][0] <= 1.0
    # retargeting real mocap keeps its pose, asks at most a few degrees beyond the joint ranges (the VAE
    # and GAN's broken poses ask for far more, on every frame), needs little root force and skates less
    # on the humanoid than the paper's COSMO, whose clean-up (the shipped default) skates less than it
    table = record["table"]
    assert table["mocap"]["knee_bend_error_deg"][0] < 3.0
    assert table["mocap"]["limit_demand_max_deg"][0] < 10.0 and table["mocap"]["limit_demand_fraction"][0] < 0.2
    for broken in ("vae", "gan"):
        assert table[broken]["limit_demand_max_deg"][0] > 45.0 and table[broken]["limit_demand_fraction"][0] > 0.5
    assert table["mocap"]["skate_mm_per_frame"][0] < table["cosmo-paper"]["skate_mm_per_frame"][0]
    assert table["cosmo"]["skate_mm_per_frame"][0] < table["cosmo-paper"]["skate_mm_per_frame"][0]
    assert record["table"]["mocap"]["root_force_ratio"][0] < record["table"]["baseline1"]["root_force_ratio"][0]
    assert record["settings"]["tracker"] and all(r["policy"] == record["settings"]["tracker"] for r in record["results"])
    for name in ("physical_plausibility_quick.md", "physical_plausibility_quick_bars.png", "physical_plausibility_quick_curves.png"):
        assert (root / "out" / name).stat().st_size > 0
    assert "Where COSMO stands" in (root / "out" / "physical_plausibility_quick.md").read_text()


def _retarget_killed_first(clip: str, settings):
    """The retarget stage, whose Ray worker process is killed (SIGKILL) the first time any clip's
    stage runs (one marker file per cache, created atomically)."""
    import os
    import signal

    from benchmarks.plausibility.stages import retarget_stage

    try:
        fd = os.open(Path(settings.cache) / "killed-worker.pid", os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return retarget_stage(clip, settings)
    os.write(fd, str(os.getpid()).encode())
    os.close(fd)
    os.kill(os.getpid(), signal.SIGKILL)


def _retarget_always_killed(clip: str, settings):
    import os
    import signal

    os.kill(os.getpid(), signal.SIGKILL)


def ship_to_ray_workers(monkeypatch, stage) -> None:
    """Ray's workers are processes of their own, not forks of this one: send `stage` by value as
    the backend's retarget stage."""
    import sys

    import ray.cloudpickle

    import benchmarks.plausibility.backends as backends

    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    monkeypatch.setattr(backends, "retarget_stage", stage)


@pytest.mark.slow
def test_ray_backend_gives_the_same_table_with_a_worker_killed(process_run, bandai_dataset_path: Path, tmp_path: Path,
                                                               monkeypatch) -> None:
    """Every stage on Ray, and the Ray worker of the first retarget stage killed while it runs: Ray
    runs the task again (--max-retries) and the table is the process backend's."""
    root, record = process_run
    cache = tmp_path / "cache"
    cache.mkdir()
    copy_inputs(root / "cache", cache)  # the same inputs; every retarget / train / evaluate stage is redone
    ship_to_ray_workers(monkeypatch, _retarget_killed_first)
    ray_record = quick(bandai_dataset_path, cache, tmp_path / "out", "--backend", "ray", "--methods", *FEW)
    killed = int((cache / "killed-worker.pid").read_text())
    assert killed != os.getpid()  # a Ray worker was killed, not this process
    assert ray_record["backend"] == "ray"
    assert not (cache / "policy").exists() or any((cache / "policy").iterdir())
    assert_same_table(ray_record["table"], few(record["table"]))


@pytest.mark.slow
def test_a_ray_stage_that_keeps_losing_its_worker_is_a_clear_error(tmp_path: Path, monkeypatch) -> None:
    ship_to_ray_workers(monkeypatch, _retarget_always_killed)
    specs = [{"clip": str(tmp_path / "c0.npz"), "method": "m", "seed": 0}]
    with pytest.raises(BackendError, match="c0.npz lost its Ray worker or node 2 time.*--max-retries 1 exhausted"):
        run_jobs(specs, JobSettings(cache=str(tmp_path), timesteps=256), "ray", workers=1, max_retries=1)


@pytest.mark.slow
def test_fine_tuned_policies_have_their_own_curves(finetune_run) -> None:
    _, record = finetune_run
    assert all(r["curve"] for r in record["results"]), "every fine-tuned policy has a learning curve"
    assert "fine-tuned on each clip for 1024 samples" in (finetune_run[0] / "out" / "physical_plausibility_quick.md").read_text()


@pytest.mark.slow
def test_rerun_reuses_the_cache_and_resumes_interrupted_work(finetune_run, bandai_dataset_path: Path) -> None:
    root, record = finetune_run
    policies = sorted((root / "cache" / "policy").iterdir())
    assert len(policies) == len(record["table"])
    stamps = {p: (p / "final_model.zip").stat().st_mtime_ns for p in policies}
    # an interrupted training (no final model yet, checkpoints left) resumes; the rest is reused
    victim = policies[0]
    (victim / "final_model.zip").unlink()
    again = quick(bandai_dataset_path, root / "cache", root / "out2", "--finetune", "1024", "--methods", *FEW)
    assert (victim / "final_model.zip").is_file()
    resumed = next(r["method"] for r in again["results"] if (REPO / r["policy"]).resolve() == victim.resolve())  # paths relative to the checkout
    # SB3 checkpoints mid-rollout, so the resumed policy may lack the last update; the rest is reused as is
    assert {m: row for m, row in again["table"].items() if m != resumed} == {m: row for m, row in record["table"].items() if m != resumed}
    assert math.isfinite(again["table"][resumed]["normalized_return"][0])
    assert all((p / "final_model.zip").stat().st_mtime_ns == stamps[p] for p in policies if p != victim)
    assert sorted((root / "cache" / "policy").iterdir()) == policies


def test_bad_backend_options_are_named(tmp_path: Path, capsys) -> None:
    settings = JobSettings(cache=str(tmp_path), timesteps=256)
    with pytest.raises(BackendError, match="unknown backend 'dask'.*'process', 'ray'"):
        run_jobs([], settings, "dask", 1)
    with pytest.raises(BackendError, match="needs --backend ray"):
        run_jobs([], settings, "process", 1, address="127.0.0.1:6379")
    with pytest.raises(SystemExit, match="^2$"):
        main(["--quick", "--address", "127.0.0.1:6379"])
    assert "--address needs --backend ray" in capsys.readouterr().err


@pytest.mark.slow
def test_missing_weights_are_named(bandai_dataset_path: Path, tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="method 'vae' needs .*vae/model.pt"):
        main(["--quick", "--methods", "vae", "--models", str(tmp_path), "--data", str(bandai_dataset_path),
              "--cache", str(tmp_path / "cache"), "--out", str(tmp_path / "out")])


@pytest.mark.slow
def test_a_corrupted_cache_entry_is_recomputed_not_read(process_run, bandai_dataset_path: Path, tmp_path: Path) -> None:
    """A retargeted clip truncated in the cache (a disk that filled, a killed copy): the seal of its
    stage no longer matches, so the stage runs again and the table is the undisturbed run's."""
    root, record = process_run
    cache = tmp_path / "cache"
    shutil.copytree(root / "cache", cache)
    from cosmo.data.clip import load_clip

    victim = sorted((cache / "retarget").glob("*/retargeted.npz"))[0]
    before = load_clip(victim)
    victim.write_bytes(victim.read_bytes()[: victim.stat().st_size // 3])
    again = quick(bandai_dataset_path, cache, tmp_path / "out")
    assert_same_table(again["table"], record["table"])
    after = load_clip(victim)  # recomputed whole: it reads, and holds the same motion (its meta names this cache)
    np.testing.assert_array_equal(after.qpos, before.qpos)
    np.testing.assert_array_equal(after.positions, before.positions)


@pytest.mark.slow
def test_two_runs_at_once_on_one_cache_agree(process_run, bandai_dataset_path: Path, tmp_path: Path) -> None:
    """Two benchmark processes started together on one --cache: each stage is computed under a lock
    by one of them and read by the other; both tables are the undisturbed run's."""
    import subprocess
    import sys

    root, record = process_run
    cache = tmp_path / "cache"
    cache.mkdir()
    copy_inputs(root / "cache", cache)
    repo = Path(__file__).resolve().parents[2]
    cmd = [sys.executable, "benchmarks/physical_plausibility.py", "--quick", "--workers", "1", "--data", str(bandai_dataset_path), "--cache", str(cache),
           "--methods", *FEW]
    procs = [subprocess.Popen([*cmd, "--out", str(tmp_path / f"out{k}")], cwd=repo, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for k in range(2)]
    for p in procs:
        _, err = p.communicate(timeout=900)
        assert p.returncode == 0, err.decode()[-2000:]
    for k in range(2):
        table = json.loads((tmp_path / f"out{k}" / "physical_plausibility_quick.json").read_text())["table"]
        assert_same_table(table, few(record["table"]))


def _dies_once(spec: dict, settings) -> dict:
    """A clip job whose worker process is killed (SIGKILL) the first time it runs."""
    import os
    import signal

    marker = Path(spec["clip"]).with_suffix(".attempted")
    if not marker.exists():
        marker.write_text("1")
        os.kill(os.getpid(), signal.SIGKILL)
    return {"clip": spec["clip"], "ok": True}


@pytest.mark.slow
def test_a_killed_worker_process_is_retried(tmp_path: Path, monkeypatch) -> None:
    import benchmarks.plausibility.backends as backends

    monkeypatch.setattr(backends, "clip_job", _dies_once)  # the pool's workers are forked: they see it
    settings = JobSettings(cache=str(tmp_path), timesteps=256)
    specs = [{"clip": str(tmp_path / f"c{k}.npz"), "method": "m", "seed": k} for k in range(3)]
    results = run_jobs(specs, settings, "process", workers=2, max_retries=2)
    assert [r["clip"] for r in results] == [s["clip"] for s in specs] and all(r["ok"] for r in results)
    for p in tmp_path.glob("*.attempted"):
        p.unlink()
    with pytest.raises(BackendError, match="lost its worker process 1 time.*--max-retries 0 exhausted"):
        run_jobs(specs, settings, "process", workers=1, max_retries=0)


@pytest.mark.slow
def test_killed_halfway_then_rerun_gives_the_same_table(process_run, bandai_dataset_path: Path, tmp_path: Path) -> None:
    """SIGKILL the benchmark (and its workers) once some stages are done, run the same command
    again: the table is the undisturbed run's and no finished stage is computed again."""
    import os
    import signal
    import subprocess
    import sys
    import time

    root, record = process_run
    cache = tmp_path / "cache"
    cache.mkdir()
    copy_inputs(root / "cache", cache)
    repo = Path(__file__).resolve().parents[2]
    cmd = [sys.executable, "benchmarks/physical_plausibility.py", "--quick", "--workers", "2", "--data", str(bandai_dataset_path),
           "--cache", str(cache), "--out", str(tmp_path / "out"), "--methods", *FEW]
    proc = subprocess.Popen(cmd, cwd=repo, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 600
    while len(list((cache / "retarget").glob("*/metrics.json"))) < 2 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = {p: p.stat().st_mtime_ns for stage in ("retarget", "policy", "eval") for p in (cache / stage).rglob("*.json")}
    assert done, "nothing had finished when the benchmark was killed"
    again = quick(bandai_dataset_path, cache, tmp_path / "out", "--methods", *FEW)
    stages = [p for stage in ("retarget", "policy", "eval") for p in (cache / stage).rglob("*.json")]
    assert len(done) < len(stages), f"every stage ({len(stages)}) had finished before the kill: the rerun resumed nothing"
    assert_same_table(again["table"], few(record["table"]))
    assert all(p.stat().st_mtime_ns == t for p, t in done.items()), "a finished stage was computed again"


def test_methods_that_need_only_the_shipped_weights_do_not_train_the_rivals(tmp_path: Path, monkeypatch) -> None:
    import benchmarks.physical_plausibility as pp

    trained: list[Path] = []
    monkeypatch.setattr(pp, "rival_models", lambda data, quick, cache: trained.append(cache) or tmp_path / "rivals")
    shipped = tmp_path / "models"  # COSMO's weights only, as models/ was before the rivals shipped
    for w in ("local", "global"):
        (shipped / w).mkdir(parents=True)
        (shipped / w / "model.pt").symlink_to(pp.REPO / "models" / w / "model.pt")
    assert pp.models_for(["cosmo", "cosmo-paper", "copy-paste", "linear", "slerp"], tmp_path / "d.npz", False, tmp_path, shipped) == shipped
    assert trained == []
    rivals = ("vae", "gan", "baseline1", "baseline2", "baseline3")
    for rival in rivals:
        assert pp.models_for(["cosmo", rival], tmp_path / "d.npz", False, tmp_path, shipped) == tmp_path / "rivals"
    assert len(trained) == len(rivals)
    for rival in rivals:  # shipped one by one (`python -m cosmo.train_rivals`): only when all are there is nothing trained
        (shipped / rival).mkdir()
        (shipped / rival / "model.pt").write_bytes(b"")
        expected = shipped if rival == rivals[-1] else tmp_path / "rivals"
        assert pp.models_for(["cosmo", *rivals], tmp_path / "d.npz", False, tmp_path, shipped) == expected


@pytest.mark.slow
def test_a_folder_of_your_own_clips_is_a_row_and_the_real_takes_bvh_scores_as_the_mocap_row(
        process_run, bandai_dataset_path: Path, bandai_dir: Path, tmp_path: Path) -> None:
    """--clips-dir: the quick mocap row's own take, handed in as a BVH file, goes through the user's path
    (converted at the edge, cached, retargeted, tracked) and scores as that row does."""
    root, record = process_run
    from cosmo.data.clip import load_clip

    (mocap,) = [r for r in record["results"] if r["method"] == "mocap"]
    name = load_clip(root / "cache" / "clips" / Path(mocap["clip"]).name).meta["clip"]
    folder = tmp_path / "my-generator"
    folder.mkdir()
    shutil.copy(bandai_dir / f"{name}.bvh", folder / "p00_s0.bvh")
    (tmp_path / "cache").mkdir()
    copy_inputs(root / "cache", tmp_path / "cache")
    mine = quick(bandai_dataset_path, tmp_path / "cache", tmp_path / "out", "--methods", "linear", "--clips-dir", str(folder))
    assert list(mine["table"]) == ["linear", "my-generator", "mocap"]
    own, real = mine["table"]["my-generator"], mine["table"]["mocap"]
    for key in ("skate_mm_per_frame", "root_force_ratio", "normalized_return", "normalized_length", "knee_bend_error_deg"):
        assert own[key][0] == pytest.approx(real[key][0], rel=1e-3, abs=1e-6), key
    assert mine["paired"] == {} and "my-generator" in (tmp_path / "out" / "physical_plausibility_quick.md").read_text()
