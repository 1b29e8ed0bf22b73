"""Routes for long-range generation: waypoint files and letters drawn as routes.

A route is a ground polyline in the start state's frame (x forward, y left,
metres), starting at the start state's root. Waypoint files are JSON:
`{"waypoints": [[x, y], ...]}`. Letters (like the paper's "R") are drawn with a
given height in metres.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from cosmo.data.errors import MotionDataError

#: Letters as polylines in a unit box (x right, y up), starting at the lower left.
LETTERS: dict[str, list[tuple[float, float]]] = {
    "R": [(0, 0), (0, 1), (0.45, 1), (0.62, 0.93), (0.68, 0.78), (0.62, 0.6), (0.45, 0.52), (0, 0.52), (0.2, 0.52), (0.7, 0)],
    "S": [(0.7, 0.9), (0.5, 1), (0.15, 1), (0, 0.85), (0, 0.65), (0.15, 0.52), (0.55, 0.48), (0.7, 0.35), (0.7, 0.15), (0.55, 0), (0.15, 0), (0, 0.1)],
    "O": [(0.35, 0), (0.7, 0.2), (0.7, 0.8), (0.35, 1), (0, 0.8), (0, 0.2), (0.35, 0)],
    "L": [(0, 1), (0, 0), (0.6, 0)],
}


def letter_route(letter: str, height_m: float) -> np.ndarray:
    """The letter drawn `height_m` tall, moved so it starts at the origin, the letter's
    up direction along +x (forward)."""
    if letter.upper() not in LETTERS:
        raise MotionDataError(f"unknown route letter {letter!r}; letters: {sorted(LETTERS)}")
    pts = np.array(LETTERS[letter.upper()], dtype=np.float64) * height_m
    pts -= pts[0]
    # drawing coordinates (right, up) -> ground (x forward = up, y left = -right)
    return np.stack([pts[:, 1], -pts[:, 0]], axis=1)


def load_route(spec: str, height_m: float = 12.0) -> np.ndarray:
    """A letter name (e.g. 'R') or a waypoints JSON file -> (K, 2) polyline from the origin."""
    if spec.upper() in LETTERS and not Path(spec).exists():
        return letter_route(spec, height_m)
    path = Path(spec)
    if not path.is_file():
        raise FileNotFoundError(f"route file not found: {path} (or give a letter: {sorted(LETTERS)})")
    try:
        raw = json.loads(path.read_text())
        pts = np.asarray(raw["waypoints"], dtype=np.float64)
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise MotionDataError(f"{path}: a route file is {{\"waypoints\": [[x, y], ...]}} in metres ({exc})") from exc
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 1 or not np.all(np.isfinite(pts)):
        raise MotionDataError(f"{path}: 'waypoints' must be a list of at least one finite [x, y] pair")
    if np.linalg.norm(pts[0]) > 1e-6:
        pts = np.concatenate([[[0.0, 0.0]], pts])
    if len(pts) < 2:
        raise MotionDataError(f"{path}: a route needs a waypoint away from the start")
    return pts
