"""Study 6: a style the networks never saw, generated from the bank (leave-style-out).

Every D_R style also occurs in D_T, so the paper's "new styles from the memory bank" is never
tested by the ordinary split. Here, for each style X (budget.unseen_styles; none named: every style
of the held-out walking takes):

  * the local network trains on D_T without X's takes (the shipped local network's epochs / the
    kept fraction of D_T, so the same optimisation steps as the network that saw X, trained here
    on all of D_T with the shipped epochs); the bank D_R keeps X's takes;
  * COSMO generates between the diversity study's (s_0, s_L) pairs, every reference given the
    style of a held-out walking take of X (`--style-from`), seeds 0..budget.samples-1, in both
    variants (the improved one adds the style's change, the paper's decodes the new style);
  * the same with the local network that saw X ("X seen"), and with no re-styling at all (the
    references in their own styles: how often X comes out by chance).

The style judge (style_judge.py), fitted on the real walking takes of D_T, X's included (it is the
examiner, not the model), tells the share of sequences judged X and X's mean probability; its
accuracy on D_R's walking takes says how far to trust it. COSMO's global network stays the shipped
one (it saw X): it fills the gaps between restyled references and starts no style of its own.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from benchmarks.cleanup_ablation import WALKS
from benchmarks.generation.budget import Budget
from benchmarks.generation.cache import models_folder
from benchmarks.generation.rivals import fraction_dataset, local_model
from benchmarks.generation.style_judge import StyleJudge
from cosmo.data.dataset import MotionDataset
from cosmo.data.errors import DatasetError
from cosmo.generate import GenerateConfig
from cosmo.generate import generate as generate_clip

#: (label, local network, re-styled, variant): the improved variant adds the style's change to the
#: recorded reference, the paper variant decodes the reference in the new style.
CONDITIONS = (
    ("X unseen, improved", "unseen", True, "improved"),
    ("X seen, improved", "seen", True, "improved"),
    ("X unseen, paper (decoded)", "unseen", True, "paper"),
    ("X seen, paper (decoded)", "seen", True, "paper"),
    ("no re-styling", "seen", False, "improved"),
)


def walking_takes(ds: MotionDataset, split: str) -> list[int]:
    return [int(i) for i in ds.indices(split) if ds.content[i] in WALKS]


def without_training_style(ds: MotionDataset, style: str, path: Path) -> tuple[Path, float]:
    """The dataset with `style`'s D_T takes removed (D_R whole) written to `path`, and the share of
    D_T it keeps. DatasetError naming the styles where `style` has no D_T takes."""
    train = ds.indices("train")
    styles = sorted(set(ds.style[train].tolist()))
    if style not in styles:
        raise DatasetError(f"style {style!r} has no training takes to leave out; the dataset's D_T styles are {styles}")
    keep = np.array([i for i in range(ds.n_clips) if not (ds.split[i] == "train" and ds.style[i] == style)])
    kept_train = int(np.sum(ds.split[keep] == "train"))
    ds.subset(keep, {**ds.meta, "left_out_style": style}).save(path)
    return path, kept_train / len(train)


def style_source(ds: MotionDataset, style: str, pairs: list[tuple[str, str]]) -> str:
    """The held-out walking take of `style` whose style the references take (not one of the pairs')."""
    used = {Path(spec.rsplit(":", 1)[0]).stem for pair in pairs for spec in pair}
    takes = sorted(str(ds.names[i]) for i in walking_takes(ds, "ref") if ds.style[i] == style and str(ds.names[i]) not in used)
    if not takes:
        raise DatasetError(f"style {style!r} has no held-out walking take outside the pairs to take the style from")
    return takes[0]


def unseen_style_study(cache: Path, ds: MotionDataset, budget: Budget, shipped: Path, pairs: list[tuple[str, str]], data: Path) -> dict:
    """Per style X: the judge's verdict on the sequences of every CONDITION; the judge's own accuracy
    on D_R. `data`: the full dataset file; `shipped`: the --models folder whose local network's
    epochs the study trains with and whose global network it composes with."""
    train_takes, ref_takes = walking_takes(ds, "train"), walking_takes(ds, "ref")
    judge = StyleJudge.fit([ds.clip_positions(i) for i in train_takes], [str(ds.style[i]) for i in train_takes])
    judge_accuracy = judge.accuracy([ds.clip_positions(i) for i in ref_takes], [str(ds.style[i]) for i in ref_takes])
    styles = budget.unseen_styles or tuple(sorted(set(ds.style[ref_takes].tolist())))
    epochs = int(json.loads((shipped / "local" / "config.json").read_text())["epochs"])
    seen_data = fraction_dataset(ds, 1.0, cache / "data_train_100.npz", splits=("train",), keep=())
    seen = models_folder(cache, f"seen_styles_{epochs}", {"local": local_model(cache, seen_data, 1.0, budget, epochs), "global": shipped / "global" / "model.pt"})
    rows = {}
    for style in styles:
        left_out, kept = without_training_style(ds, style, cache / f"data_without_{style}.npz")
        unseen = models_folder(cache, f"without_{style}_{epochs}", {"local": local_model(cache, left_out, kept, budget, epochs),
                                                                     "global": shipped / "global" / "model.pt"})
        source = style_source(ds, style, pairs)
        k = judge.styles.index(style)
        row = {"style_from": source}
        for label, network, restyled, variant in CONDITIONS:
            models, d = (unseen, left_out) if network == "unseen" else (seen, data)
            probs = [judge.probabilities(generate_clip(GenerateConfig(start=s0, end=sl, data=d, models=models, seed=seed, variant=variant,
                                                                      style_from=source if restyled else None,
                                                                      style="bank" if restyled else "own")).positions)
                     for s0, sl in pairs for seed in range(budget.samples)]
            row[label] = {"judged_x": float(np.mean([int(np.argmax(p)) == k for p in probs])), "p_x": float(np.mean([p[k] for p in probs])),
                          "sequences": len(probs)}
        rows[style] = row
        print(f"[unseen style] {style}: {row}", flush=True)
    return {"judge_accuracy_d_r": judge_accuracy, "rows": rows, "conditions": [c[0] for c in CONDITIONS], "local_epochs": epochs}
