"""Deterministic split of clips into the training set D_T and the held-out
reference bank D_R, by take (whole clips, so no window of a clip is on both
sides).

Rule: within each (content, style) group, clips are ordered by
sha256(f"{seed}:{name}") and the first round(ref_fraction * n) go to D_R
(none when a group has fewer than 3 clips, so every group keeps training
data). Hash ordering makes a clip's side independent of which other files
are built alongside it, except through its group's size.
"""

from __future__ import annotations

import hashlib
from collections import defaultdict

import numpy as np

TRAIN = "train"
REF = "ref"
SPLITS = (TRAIN, REF)
DEFAULT_REF_FRACTION = 0.2
DEFAULT_SEED = 0
MIN_GROUP_FOR_REF = 3


def split_rule(ref_fraction: float, seed: int) -> str:
    return (
        f"per (content, style) group, order clips by sha256('{seed}:' + name); the first "
        f"round({ref_fraction} * n) go to D_R ('{REF}'), the rest to D_T ('{TRAIN}'); "
        f"groups under {MIN_GROUP_FOR_REF} clips are all D_T"
    )


def hash_order(members: list[int], names, seed: object) -> list[int]:
    """The clip indices `members` ordered by sha256(f"{seed}:{name}"): an order that depends on the
    names alone."""
    return sorted(members, key=lambda i: hashlib.sha256(f"{seed}:{names[i]}".encode()).hexdigest())


def assign_split(
    names: list[str], content: list[str], style: list[str], ref_fraction: float = DEFAULT_REF_FRACTION, seed: int = DEFAULT_SEED
) -> np.ndarray:
    if not 0.0 <= ref_fraction < 1.0:
        raise ValueError(f"ref_fraction must be in [0, 1), got {ref_fraction}")
    groups: dict[tuple[str, str], list[int]] = defaultdict(list)
    for i, key in enumerate(zip(content, style)):
        groups[key].append(i)
    split = np.full(len(names), TRAIN, dtype="<U5")
    for members in groups.values():
        if len(members) < MIN_GROUP_FOR_REF:
            continue
        order = hash_order(members, names, seed)
        for i in order[: int(round(ref_fraction * len(members)))]:
            split[i] = REF
    return split


#: Whole takes of D_T that a tracker's choices are made on (imitation's split "val"); the rest of D_T
#: is "fit". D_R and every other source stay test data.
VALIDATION_TAKES_PER_GROUP = 1
VALIDATION_SEED = "val"


def validation_takes(names, content, style, split) -> np.ndarray:
    """Which clips are validation takes: within each (content, style) group of D_T (split 'train')
    with at least MIN_GROUP_FOR_REF clips, the first VALIDATION_TAKES_PER_GROUP by
    sha256('val:' + name). A boolean mask over the clips; D_R clips are never validation takes.
    Like the D_T/D_R rule it depends only on the names of the group's D_T clips."""
    names, content, style, split = (np.asarray(a).astype(str) for a in (names, content, style, split))
    if not len(names) == len(content) == len(style) == len(split):
        raise ValueError(f"names, content, style and split must have one entry a clip, got {len(names)}, "
                         f"{len(content)}, {len(style)} and {len(split)}")
    groups: dict[tuple[str, str], list[int]] = defaultdict(list)
    for i in np.flatnonzero(split == TRAIN):
        groups[(content[i], style[i])].append(int(i))
    mask = np.zeros(len(names), dtype=bool)
    for members in groups.values():
        if len(members) < MIN_GROUP_FOR_REF:
            continue
        mask[hash_order(members, names, VALIDATION_SEED)[:VALIDATION_TAKES_PER_GROUP]] = True
    return mask
