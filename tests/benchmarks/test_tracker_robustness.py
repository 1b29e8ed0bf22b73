"""experiments/tracker_robustness.py: one exact draw of the held-out walks against perturbed starts."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks.lib.common import REPO
from experiments.tracker_robustness import at_least, main
from tests.benchmarks.independent import judged


def test_the_poisson_binomial_tail_matches_enumeration() -> None:
    rng = np.random.default_rng(0)
    p = list(rng.uniform(0, 1, 6))
    for k in range(8):
        brute = sum(np.prod([q if o else 1 - q for q, o in zip(p, outcome)])
                    for outcome in itertools.product([0, 1], repeat=6) if sum(outcome) >= k)
        assert at_least(p, k) == pytest.approx(brute)
    assert at_least([1.0] * 21, 17) == 1.0 and at_least([1.0] * 16 + [0.0] * 5, 17) == 0.0
    assert at_least([0.8] * 5, 5) == pytest.approx(0.8**5)


@pytest.mark.slow
def test_the_shipped_tracker_on_perturbed_held_out_walks(bandai_dataset_path: Path, tmp_path: Path) -> None:
    argv = ["--data", str(bandai_dataset_path), "--every", "10", "--episodes", "2", "--work", str(tmp_path / "work"),
            "--out", str(tmp_path), "--tracker", str(REPO / "models" / "tracker")]
    assert main(argv) == 0
    record = json.loads((tmp_path / "tracker_robustness.json").read_text())
    row = record["trackers"]["models/tracker"]
    assert record["clips"] == 3 and len(row["per_clip"]) == 3 and row["perturbed"]["episodes"] == 6
    assert row["clips_always"] + row["clips_sometimes"] + row["clips_never"] == 3
    assert all(c["perturbed_episodes"] == 2 and 0 <= c["perturbed_successes"] <= 2 for c in row["per_clip"].values())
    # the exact draws are what imitation.judge finds on the same walks, and the chance is the tail of their rates
    expected = judged(bandai_dataset_path, list(row["per_clip"]), REPO / "models" / "tracker")
    assert {n: c["exact_success"] for n, c in row["per_clip"].items()} == expected
    rates = [c["perturbed_successes"] / 2 for c in row["per_clip"].values()]
    assert row["success_target_clips"] == 3 and row["p_exact_draw_meets_success"] == pytest.approx(at_least(rates, 3))
    assert "perturbed success" in (tmp_path / "tracker_robustness.md").read_text()


@pytest.mark.parametrize(("extra", "needle"), [(["--episodes", "0"], "--episodes"), (["--noise-radps", "0"], "--noise-radps"),
                                               (["--tracker", "nowhere"], "no final_model.zip")])
def test_bad_options_are_named_before_anything_runs(extra: list[str], needle: str) -> None:
    with pytest.raises(SystemExit, match=needle):
        main(extra)
