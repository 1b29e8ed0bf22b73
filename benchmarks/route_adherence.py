"""How closely does each method follow a route? (the paper's Fig. 9)

    python benchmarks/route_adherence.py [--routes R S O L] [--height-m 12] [--starts 2] [--seeds 2] [--methods ...]

For every route (a letter drawn `--height-m` tall, cosmo.routes), start state (the first --starts of the
committed evaluation pairs' starts, benchmarks/pairs.json) and seed, every method row generates along
the route (`cosmo.generate --route`); the root's ground path is measured against the route placed at
the start state (cosmo.generate.route_path_w): its mean and largest distance from the route (m), the
share of the route's waypoints it passes within WAYPOINT_RADIUS_M of, and how far its last frame ends
from the route's end. The parametric rivals (VAE, GAN) see no route: they roll forward from s_0, and
their rows say how far that is from it.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks.lib.common import REPO, RESULTS, header, provenance, publish, table_head
from benchmarks.lib.pairs import PROTOCOL, load_pairs
from benchmarks.lib.rows import ROWS
from cosmo.methods import method as method_kind
from cosmo.routes import LETTERS

#: A waypoint is reached when the root passes within this distance of it (m).
WAYPOINT_RADIUS_M = 0.5
#: The methods of the page (every row but zero-velocity's, which holds a pose between references).
METHODS = tuple(name for name, row in ROWS.items() if row.method != "zero-velocity")


def distance_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """(N,) ground distance (m) of each of `points` (N, 2) to the polyline (K, 2)."""
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    t = np.clip(((points[:, None] - a[None]) * ab[None]).sum(-1) / np.maximum((ab**2).sum(-1), 1e-12)[None], 0.0, 1.0)
    nearest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None] - nearest, axis=-1).min(axis=1)


def adherence(root_xy: np.ndarray, route_w: np.ndarray) -> dict:
    """The measures of one root path (T, 2) against its route (K, 2), both in the world (m)."""
    d = distance_to_polyline(root_xy, route_w)
    to_waypoint = np.linalg.norm(root_xy[:, None] - route_w[None, 1:], axis=-1).min(axis=0)
    return {"mean_distance_m": float(d.mean()), "max_distance_m": float(d.max()),
            "waypoints_reached": float((to_waypoint <= WAYPOINT_RADIUS_M).mean()),
            "end_error_m": float(np.linalg.norm(root_xy[-1] - route_w[-1]))}


def run(methods: list[str], routes: list[str], height_m: float, starts: list[str], seeds: int, data: Path, models: Path) -> list[dict]:
    """One record per (method, route, start, seed): the measures and the frames generated."""
    from cosmo.data.dataset import load_dataset
    from cosmo.generate import GenerateConfig, generate, parse_state, route_path_w
    from cosmo.models.features import root_xy

    ds = load_dataset(data)
    frames: dict[tuple[str, str], int] = {}  # what COSMO composes along a route: what a route-blind rival is given
    out = []
    for method in methods:
        row = ROWS[method]
        blind = method_kind(row.method).kind == "parametric"  # the VAE and GAN roll forward from s_0: no route
        for route in routes:
            for start in starts:
                route_w = route_path_w(parse_state(ds, start, is_start=True), route, height_m)
                if blind and (route, start) not in frames:
                    frames[route, start] = generate(GenerateConfig(start=start, route=route, route_height_m=height_m, data=data,
                                                                   models=models, seed=0)).n_frames
                for seed in range(seeds):
                    config = GenerateConfig(start=start, route=None if blind else route, route_height_m=height_m, data=data, models=models,
                                            method=row.method, variant=row.variant, seed=seed, length=frames[route, start] if blind else None)
                    clip = generate(config)
                    m = adherence(root_xy(clip.positions.astype(np.float64)), route_w)
                    out.append({"method": method, "route": route, "start": start, "seed": seed, "frames": clip.n_frames, **m})
                    print(method, route, start, seed, {k: round(v, 2) for k, v in m.items()}, flush=True)
    return out


def summary(records: list[dict]) -> dict[str, dict]:
    """Per method: the mean of every measure over its routes, starts and seeds, and the count."""
    keys = ("mean_distance_m", "max_distance_m", "waypoints_reached", "end_error_m")
    rows = {}
    for method in dict.fromkeys(r["method"] for r in records):
        mine = [r for r in records if r["method"] == method]
        rows[method] = {k: float(np.mean([r[k] for r in mine])) for k in keys} | {"sequences": len(mine)}
    return rows


def markdown(record: dict) -> str:
    lines = ["# Route adherence: how closely each method follows a route", "", provenance(record) + ".", "",
             f"Benchmark protocol {record['protocol']}: routes {', '.join(record['routes'])} ({record['height_m']:g} m tall letters, "
             f"cosmo.routes) from {len(record['starts'])} start states (the committed evaluation pairs' first starts) x "
             f"{record['seeds']} seeds per method; the root's ground path against the route placed at the start state. A waypoint "
             f"is reached when the root passes within {WAYPOINT_RADIUS_M:g} m of it. VAE and GAN see no route: they roll forward "
             "from s_0 for as many frames as COSMO composes along it.", ""]
    lines += table_head("method", "sequences", "mean distance from the route (m)", "largest distance (m)", "waypoints reached",
                        "end error (m)")
    for m, r in record["summary"].items():
        lines.append(f"| {m} | {r['sequences']} | {r['mean_distance_m']:.2f} | {r['max_distance_m']:.2f} | {r['waypoints_reached']:.0%} | "
                     f"{r['end_error_m']:.2f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--routes", nargs="+", default=sorted(LETTERS), help="route letters or waypoint files (cosmo.routes)")
    p.add_argument("--height-m", type=float, default=12.0, help="height of a letter route (m)")
    p.add_argument("--starts", type=int, default=2, help="start states: the first N of the committed pairs' starts")
    p.add_argument("--seeds", type=int, default=2, help="seeds per method, route and start")
    p.add_argument("--methods", nargs="+", default=list(METHODS), choices=list(METHODS))
    p.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    p.add_argument("--models", type=Path, default=REPO / "models")
    p.add_argument("--out", type=Path, default=RESULTS)
    args = p.parse_args(argv)
    pairs = load_pairs()
    if not 1 <= args.starts <= len(pairs) or args.seeds < 1 or not args.height_m > 0:
        p.error(f"--starts must be 1..{len(pairs)}, --seeds >= 1 and --height-m > 0")
    t0 = time.perf_counter()
    starts = [q.start for q in pairs[: args.starts]]
    records = run(args.methods, args.routes, args.height_m, starts, args.seeds, args.data, args.models)
    record = {**header(), "protocol": PROTOCOL, "routes": args.routes, "height_m": args.height_m, "starts": starts, "seeds": args.seeds,
              "records": records, "summary": summary(records), "seconds": time.perf_counter() - t0}
    publish("route_adherence", record, markdown(record), args.out)
    print(markdown(record))
    return 0


if __name__ == "__main__":
    sys.exit(main())
