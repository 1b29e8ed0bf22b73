"""The decision records and diagnostics behind COSMO-Phys's defaults: one script per study, each
writing its page into experiments/results/ (indexed, script -> page -> decision, in
experiments/README.md). The headline benchmarks a user runs are in benchmarks/."""

from __future__ import annotations

from benchmarks.lib.common import REPO

#: Where the experiments' pages are written (their --out default).
RESULTS = REPO / "experiments" / "results"
