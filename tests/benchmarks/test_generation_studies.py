"""The generation-quality studies' data protocols on real data: fractions of the training data and of
the bank applied separately, the leave-style-out split, the style judge and the plausibility gate."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from benchmarks.cleanup_ablation import WALKS
from benchmarks.generation.budget import QUICK
from benchmarks.generation.gate import Gate, gated_diversity, plausibility
from benchmarks.generation.rivals import fraction_dataset
from benchmarks.generation.style_judge import StyleJudge, window_features
from benchmarks.generation.unseen_style import style_source, unseen_style_study, without_training_style
from cosmo.data.dataset import load_dataset
from cosmo.data.errors import DatasetError


@pytest.fixture(scope="module")
def small(small_dataset_path: Path):
    return load_dataset(small_dataset_path)


def counts(ds) -> tuple[int, int]:
    return int(np.sum(ds.split == "train")), int(np.sum(ds.split == "ref"))


@pytest.mark.slow
def test_the_fraction_of_the_bank_and_of_the_training_data_are_applied_separately(small, tmp_path: Path) -> None:
    n_train, n_ref = counts(small)
    bank = load_dataset(fraction_dataset(small, 0.5, tmp_path / "bank.npz", splits=("ref",), keep=()))
    assert counts(bank) == (n_train, round(0.5 * n_ref))  # the networks' data whole, half the bank
    train = load_dataset(fraction_dataset(small, 0.5, tmp_path / "train.npz", splits=("train",), keep=()))
    assert counts(train) == (round(0.5 * n_train), n_ref)
    assert set(train.names[train.split == "ref"]) == set(small.names[small.split == "ref"])
    with pytest.raises(ValueError, match="unknown split.*'train' \\(D_T\\) and 'ref' \\(D_R\\)"):
        fraction_dataset(small, 0.5, tmp_path / "x.npz", splits=("test",))
    with pytest.raises(ValueError, match=r"\(0, 1\]"):
        fraction_dataset(small, 0.0, tmp_path / "x.npz")
    assert not (tmp_path / "x.npz").exists()


def test_leaving_a_style_out_removes_its_training_takes_only(small, tmp_path: Path) -> None:
    path, kept = without_training_style(small, "elderly", tmp_path / "no_elderly.npz")
    out = load_dataset(path)
    assert "elderly" not in set(out.style[out.split == "train"])
    assert set(out.names[out.split == "ref"]) == set(small.names[small.split == "ref"])  # the bank keeps the style
    n_train = counts(small)[0]
    assert kept == pytest.approx(counts(out)[0] / n_train) and 0 < kept < 1
    with pytest.raises(DatasetError, match="'martian'.*D_T styles are \\['active', 'elderly'"):
        without_training_style(small, "martian", tmp_path / "bad.npz")
    assert not (tmp_path / "bad.npz").exists()


@pytest.mark.slow
def test_the_style_judge_tells_real_styles_apart_on_takes_it_never_saw(small) -> None:
    def takes(split):
        idx = [i for i in small.indices(split) if small.content[i] in WALKS]
        return [small.clip_positions(i) for i in idx], [str(small.style[i]) for i in idx]

    judge = StyleJudge.fit(*takes("train"))
    assert len(judge.styles) == 7
    accuracy = judge.accuracy(*takes("ref"))
    assert accuracy["overall"] >= 0.6  # chance is 1/7
    with pytest.raises(ValueError, match="at least two styles"):
        StyleJudge.fit(*[x[:1] for x in takes("train")])


@pytest.mark.slow
def test_the_judge_sees_style_not_where_or_how_big_the_body_is(small) -> None:
    p = small.clip_positions(int(small.indices("train")[0])).astype(np.float64)
    yaw = np.deg2rad(70.0)
    rot = np.array([[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
    moved = p @ rot.T + np.array([3.0, -2.0, 0.0])
    np.testing.assert_allclose(window_features(moved), window_features(p), atol=1e-6)
    np.testing.assert_allclose(window_features(1.25 * p), window_features(p), atol=1e-6)  # a taller actor, the same walk
    assert not np.allclose(window_features(p[::2]), window_features(p[: len(p[::2])]), atol=1e-3)  # twice as fast is not
    with pytest.raises(ValueError, match=r"\(T, 21, 3\)"):
        window_features(p[:, :20])


@pytest.mark.slow
def test_the_gate_fails_a_stretching_body_and_counts_only_what_passes(small) -> None:
    real = [small.clip_positions(i).astype(np.float64) for i in small.indices("ref") if small.content[i] in WALKS]
    gate = Gate.from_real(real)
    good = min(real, key=lambda p: plausibility(p)["skate_mm_per_frame"])
    assert gate.passes(plausibility(good))
    stretched = good.copy()
    stretched[::2, 1:] += 0.1 * (stretched[::2, 1:] - stretched[::2, :1])  # limbs 10 % longer every other frame
    assert plausibility(stretched)["bone_std_mm"] > gate.bone_std_max_mm and not gate.passes(plausibility(stretched))
    shifted = good + np.array([0.0, 0.3, 0.0])
    d = gated_diversity([[good, shifted, stretched]], gate)
    assert d["plausible_fraction"] == pytest.approx(2 / 3) and d["pairs_with_two_plausible"] == 1
    assert d["apd_root_relative_plausible_cm"] == pytest.approx(0.0, abs=1e-6)  # a sideways shift is no variety
    nothing = gated_diversity([[stretched]], gate)
    assert nothing["diversity_std_plausible_cm"] is None and nothing["apd_root_relative_plausible_cm"] is None
    # the paper's ungated measure counts the broken body's stretch as variety, the gated one does not
    from benchmarks.diversity import ungated_std_cm
    assert ungated_std_cm([[good, shifted, stretched]]) > ungated_std_cm([[good, shifted]]) + 0.05
    assert ungated_std_cm([[good, shifted]]) == pytest.approx(d["diversity_std_plausible_cm"], rel=1e-9)
    with pytest.raises(ValueError, match="real motion"):
        Gate.from_real([])


@pytest.mark.slow
def test_the_unseen_style_study_runs_end_to_end(small, small_dataset_path: Path, models_dir: Path, tmp_path: Path) -> None:
    """A smoke run of the whole leave-style-out study at a tiny budget: wiring, not quality."""
    budget = dataclasses.replace(QUICK, max_steps=2, samples=1, unseen_styles=("elderly",))
    ref_walks = [str(small.names[i]) for i in small.indices("ref") if small.content[i] == "walk"]
    pairs = [(f"{ref_walks[0]}:30", f"{ref_walks[1]}:40")]
    out = unseen_style_study(tmp_path, small, budget, models_dir, pairs, small_dataset_path)
    assert out["local_epochs"] == 30 and len(out["conditions"]) == 5
    row = out["rows"]["elderly"]
    assert row["style_from"] == style_source(small, "elderly", pairs) and small.style[small.clip_index(row["style_from"])] == "elderly"
    for condition in out["conditions"]:
        assert row[condition]["sequences"] == 1
    # independently: the references in their own styles need no local network, so the shipped models compose the
    # same sequence, and a judge fitted here on the D_T walking takes gives it the same probability of X
    from benchmarks.cleanup_ablation import WALKS
    from cosmo.generate import GenerateConfig, generate

    takes = [i for i in small.indices("train") if small.content[i] in WALKS]
    judge = StyleJudge.fit([small.clip_positions(i) for i in takes], [str(small.style[i]) for i in takes])
    own = generate(GenerateConfig(start=pairs[0][0], end=pairs[0][1], data=small_dataset_path, models=models_dir, seed=0, style="own"))
    p = judge.probabilities(own.positions)
    assert row["no re-styling"]["p_x"] == pytest.approx(p[judge.styles.index("elderly")], abs=1e-9)
    assert row["no re-styling"]["judged_x"] == float(judge.styles[int(np.argmax(p))] == "elderly")


@pytest.mark.slow
def test_generation_quality_checks_unseen_styles_before_running(small_dataset_path, capsys) -> None:
    from benchmarks.generation_quality import parse_args
    from cosmo.data.dataset import load_dataset

    style = sorted(set(load_dataset(small_dataset_path).style.tolist()))[0]
    assert parse_args(["--data", str(small_dataset_path), "--unseen-styles", style]).unseen_styles == [style]
    with pytest.raises(SystemExit, match="^2$"):
        parse_args(["--data", str(small_dataset_path), "--unseen-styles", style, "sleepy"])
    err = capsys.readouterr().err
    assert "['sleepy']: not styles of" in err and repr(style) in err


@pytest.mark.slow
def test_the_kinematic_study_scores_every_row_on_the_committed_pairs_and_a_folder_of_your_own(
        bandai_dataset_path: Path, bandai_dir: Path, models_dir: Path, tmp_path: Path) -> None:
    import shutil

    from benchmarks.generation.kinematics import clip_measures, kinematic_study
    from benchmarks.lib.pairs import load_pairs
    from benchmarks.lib.rows import ROWS
    from benchmarks.lib.user_clips import read_folder
    from cosmo.data.dataset import load_dataset

    ds = load_dataset(bandai_dataset_path)
    take = "dataset-2_walk_active_001"
    folder = tmp_path / "mine"
    folder.mkdir()
    shutil.copy(bandai_dir / f"{take}.bvh", folder / "p00_s0.bvh")
    study = kinematic_study(bandai_dataset_path, models_dir, ds, load_pairs()[:1], 1, ("mine", read_folder(folder, "mine", 1)))
    rows = study["rows"]
    assert list(rows) == [*ROWS, "mine", "mocap (D_R)"] and all(r["sequences"] == 1 for n, r in rows.items() if n != "mocap (D_R)")
    # the user's BVH of a real take scores as the take itself does (converted at the edge as the dataset converts it)
    own = clip_measures(ds.clip_positions(ds.clip_index(take)).astype(np.float64), {})
    for key in ("skate_mm_per_frame", "penetration_mm", "seam_jerk_mm"):
        assert rows["mine"][key] == pytest.approx(own[key], rel=1e-3, abs=1e-6), key
    assert rows["linear"]["goal_by_construction"] == 1.0 and np.isnan(rows["linear"]["goal_root_mm"])
    assert rows["baseline1"]["goal_root_mm"] > rows["cosmo"]["goal_root_mm"]  # the rival that does not see s_L misses it
    # one pair: COSMO's paired difference to a rival is the difference of their sequences; mocap's interval is over its takes
    d = study["paired"]["baseline1"]["skate_mm_per_frame"]
    assert d["pairs"] == 1 and d["difference"] == pytest.approx(rows["cosmo"]["skate_mm_per_frame"] - rows["baseline1"]["skate_mm_per_frame"])
    lo, hi = rows["mocap (D_R)"]["ci95"]["skate_mm_per_frame"]
    assert lo < rows["mocap (D_R)"]["skate_mm_per_frame"] < hi and rows["mocap (D_R)"]["units"] == rows["mocap (D_R)"]["sequences"] > 1


def test_cosmos_differences_are_paired_pair_by_pair_and_the_interval_is_over_pairs() -> None:
    from benchmarks.generation.kinematics import HEADLINE, paired_to_reference, summarise

    def seqs(values):  # one measure dict per sequence, every HEADLINE measure the given value
        return [{k: v for k in HEADLINE} for v in values]

    units = [0, 0, 1, 1, 2, 2]  # three pairs, two seeds each
    cosmo, rival = seqs([1, 3, 10, 12, 20, 22]), seqs([2, 4, 12, 14, 23, 25])  # the rival higher by 1, 2, 3 on the pairs
    out = paired_to_reference({"cosmo": (cosmo, units), "rival": (rival, units)}, np.random.default_rng(0))
    d = out["rival"]["skate_mm_per_frame"]
    assert d["pairs"] == 3 and d["difference"] == pytest.approx(-2.0)
    assert -3.0 <= d["ci95"][0] < -2.0 < d["ci95"][1] <= -1.0  # the pair-to-pair spread of the rivals' levels cancels
    row = summarise(rival, units, np.random.default_rng(0))
    assert row["units"] == 3 and row["sequences"] == 6 and row["skate_mm_per_frame"] == pytest.approx(80 / 6)
    assert row["ci95"]["skate_mm_per_frame"][1] - row["ci95"]["skate_mm_per_frame"][0] > 5  # unpaired: the levels' spread stays


def test_the_studies_score_the_shipped_rivals_without_training_them(small, small_dataset_path: Path, models_dir: Path, tmp_path: Path) -> None:
    from benchmarks.generation.rivals import rival_models, run_folder, training_summary
    from cosmo.training.rivals import SHIPPED_RIVALS

    cache = tmp_path / "cache"
    assert rival_models(cache, small, small_dataset_path, models_dir, QUICK) == models_dir
    assert not cache.exists()  # nothing trained, nothing cached
    summary = training_summary(models_dir)
    assert set(SHIPPED_RIVALS) <= set(summary)
    for name in ("vae", "gan"):  # the rivals trained to a plateau: at least COSMO's 30 epochs
        assert run_folder(models_dir, name) == models_dir / name
        assert 30 <= summary[name]["epochs"] <= summary[name]["max_epochs"] and summary[name]["steps"] > 0
        loss = (models_dir / name / "loss.csv").read_text().splitlines()
        assert summary[name]["epochs"] == len(loss) - 1  # the epochs it ran, not the most it might have
