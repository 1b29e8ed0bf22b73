"""Every generation-quality study in one run, on one machine: the results record and its plots."""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import torch

from benchmarks.generation.budget import Budget
from benchmarks.generation.diversity import diversity_study, plot_diversity
from benchmarks.generation.kinematics import kinematic_study
from benchmarks.generation.nonlinearity import nonlinearity_study
from benchmarks.generation.rivals import rival_models, run_folder, training_summary
from benchmarks.generation.style_space import style_space_study
from benchmarks.generation.transitions import transition_study
from benchmarks.generation.unseen_style import unseen_style_study
from benchmarks.lib.common import header
from benchmarks.lib.pairs import PROTOCOL, load_pairs
from cosmo.data.dataset import load_dataset
from cosmo.methods import METHODS
from cosmo.models.baselines.classical import FILLS, ClassicalFill
from cosmo.models.loaded import LocalModel, TransitionNet
from cosmo.models.transition import BASELINE_SWITCHES


def run_studies(data: Path, models: Path, out: Path, cache: Path, budget: Budget, quick: bool, user: tuple[str, list] | None = None) -> dict:
    """Run the six studies with the shipped COSMO weights in `models` against the rivals (trained
    into, or taken from, `cache`); the plots go into `out`, named generation_quality[_quick]_*.png.
    `user`: a --clips-dir row (its name and benchmarks.lib.user_clips.read_folder's clips) for the kinematic
    study. Returns the results record (header() included)."""
    cache.mkdir(parents=True, exist_ok=True)
    out.mkdir(parents=True, exist_ok=True)  # the plots are written before the tables
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    ds = load_dataset(data)
    local = LocalModel.load(models / "local" / "model.pt")
    cosmo_net = TransitionNet.load(models / "global" / "model.pt")

    # every rival's weights: the shipped ones in models/, else trained with COSMO's settings (cached)
    full_folder = rival_models(cache, ds, data, models, budget)
    nets = {"COSMO (shipped)": cosmo_net}
    for k in BASELINE_SWITCHES:  # labelled by what each run recorded it trained for
        epochs = json.loads((run_folder(full_folder, k) / "config.json").read_text())["epochs"]
        nets[f"Baseline{k[-1]} ({epochs} epochs, COSMO's settings)"] = TransitionNet.load(full_folder / k / "model.pt", kinds=(k,))
    nets.update({METHODS[m].label: ClassicalFill(m) for m in FILLS})  # linear, SLERP, zero-velocity

    pairs = load_pairs()[: budget.kinematic_pairs]
    record = {**header(), "quick": quick, "budget": dataclasses.asdict(budget), "protocol": PROTOCOL,
              "kinematic_pairs": [{"start": q.start, "end": q.end} for q in pairs]}
    suffix = "_quick" if quick else ""
    timing = {}
    t = time.perf_counter()
    record["transition"] = transition_study(ds, nets, budget.gap_stride)
    print("[transition]", record["transition"]["rows"])
    timing["transition"] = time.perf_counter() - t
    t = time.perf_counter()
    record["nonlinearity_r_ankle_cm"] = nonlinearity_study(ds, cosmo_net, out / f"generation_quality{suffix}_nonlinearity.png")
    record["style_space"] = style_space_study(ds, local, budget.tsne_points, out / f"generation_quality{suffix}_style_tsne.png")
    timing["nonlinearity_and_style"] = time.perf_counter() - t
    t = time.perf_counter()
    record["diversity"] = diversity_study(cache, ds, data, budget, models)
    plot_diversity(record["diversity"], out / f"generation_quality{suffix}_diversity.png")
    timing["diversity"] = time.perf_counter() - t
    t = time.perf_counter()
    record["unseen_style"] = unseen_style_study(cache, ds, budget, models, record["diversity"]["pairs"], data)
    timing["unseen_style"] = time.perf_counter() - t
    t = time.perf_counter()
    record["plausibility"] = kinematic_study(data, full_folder, ds, pairs, budget.kinematic_seeds, user)
    record["training"] = training_summary(full_folder)
    timing["plausibility"] = time.perf_counter() - t
    record["section_seconds"] = timing
    record["wall_seconds"] = time.perf_counter() - t0
    return record
