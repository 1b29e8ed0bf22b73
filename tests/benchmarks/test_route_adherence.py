"""benchmarks/route_adherence.py: the root path's distance from a route and the waypoints it reaches."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks.route_adherence import adherence, distance_to_polyline, main

L_ROUTE = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]])


def test_a_path_on_the_route_is_at_distance_zero_and_one_beside_it_at_its_offset() -> None:
    along = np.concatenate([np.stack([np.linspace(0, 10, 50), np.zeros(50)], 1), np.stack([np.full(30, 10.0), np.linspace(0, 5, 30)], 1)])
    on = adherence(along, L_ROUTE)
    assert on["mean_distance_m"] == pytest.approx(0.0, abs=1e-9) and on["waypoints_reached"] == 1.0 and on["end_error_m"] == 0.0
    beside = adherence(along[:50] - [0.0, 1.0], L_ROUTE)  # a metre to the side of the first leg (away from the turn), and it never turns
    assert beside["mean_distance_m"] == pytest.approx(1.0) and beside["waypoints_reached"] == 0.0
    assert beside["end_error_m"] == pytest.approx(6.0)
    # the corner cut short: within the radius of the corner waypoint or not
    assert distance_to_polyline(np.array([[9.7, 0.3]]), L_ROUTE)[0] == pytest.approx(0.3)


def test_the_page_scores_cosmo_and_a_route_blind_rival_along_a_route(bandai_dataset_path: Path, models_dir: Path, tmp_path: Path) -> None:
    assert main(["--routes", "L", "--starts", "1", "--seeds", "1", "--methods", "cosmo", "vae", "--data", str(bandai_dataset_path),
                 "--models", str(models_dir), "--out", str(tmp_path)]) == 0
    record = json.loads((tmp_path / "route_adherence.json").read_text())
    rows = record["summary"]
    assert rows["cosmo"]["mean_distance_m"] < 0.5 < rows["vae"]["mean_distance_m"]  # COSMO follows it, the VAE cannot see it
    cosmo, vae = record["records"]
    assert cosmo["frames"] == vae["frames"] and record["protocol"] == 2
    with pytest.raises(SystemExit):
        main(["--starts", "0", "--out", str(tmp_path / "none")])
