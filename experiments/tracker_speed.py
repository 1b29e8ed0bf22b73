"""Is walking speed itself what the tracker falls on? The held-out D_R walks played faster and slower.

    python experiments/tracker_speed.py [--tracker models/tracker ...] [--speeds 0.85,1,1.15,1.3]
        [--every N] [--data data/bandai2.npz] [--work runs/tracker_speed] [--name tracker_speed]

Every held-out walk is time-scaled (imitation.library.time_scaled: the same path at `speed` times the
cadence, at the clip's own frame rate), retargeted, and tracked zero-shot from frame 0 by each tracker
(one deterministic episode per clip, as benchmarks/tracker.py scores item 3's targets). A tracker whose
falls rise with the factor on walks it tracks at 1x falls on speed, not on the styles' other features;
the factor-1 column is the tracker's own held-out row, so the page compares every speed with it in the
same run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from benchmarks.lib.common import add_tracker_study_arguments, header, provenance, publish, require_trackers, tracker_label
from benchmarks.tracker import GROUPS, HELD_OUT_WALKS, fallen_clips, zero_shot
from cosmo.data.build import ensure_dataset
from experiments import RESULTS
from experiments.tracker_falls import walk_speeds
from imitation.library import gather_clips, retarget_all, time_scaled


def speed_groups(data: Path, speeds: list[float], every: int = 1) -> dict[str, list]:
    """{"x<speed>": the held-out walks (every `every`-th) played that many times as fast, retargeted}
    (names unchanged)."""
    walks = gather_clips([data], GROUPS[HELD_OUT_WALKS])[::every]
    return {f"x{s:g}": retarget_all([(n, c if s == 1.0 else time_scaled(c, s)) for n, c in walks], workers=2) for s in speeds}


def markdown(record: dict) -> str:
    lines = [
        "# Held-out falls against walking speed: the D_R walks played faster and slower",
        "",
        provenance(record["header"]),
        "",
        f"The {len(next(iter(record['frames'].values())))} held-out D_R walks, each time-scaled by the factor (the same path at that many times its cadence and "
        "speed; factor 1: the walks themselves), retargeted, and tracked zero-shot from frame 0 (one deterministic episode "
        f"per clip). Their mean root speed at factor 1: {record['mean_speed_m_s']:.2f} m/s "
        f"(range {record['min_speed_m_s']:.2f}-{record['max_speed_m_s']:.2f}).",
        "",
        "| tracker | speed factor | success | normalized return | normalized length | G-MPJPE (mm) | falls on |",
        "|---|---:|---:|---:|---:|---:|---|",
    ]
    for tracker, rows in record["trackers"].items():
        for key, row in rows.items():
            s = row["summary"]
            falls = sorted(n.replace("dataset-2_walk_", "") for n in fallen_clips(row))
            lines.append(f"| `{tracker}` | {key[1:]} | {s['success_rate']:.0%} | {s['normalized_return']:.3f} | "
                         f"{s['normalized_length']:.3f} | {s['g_mpjpe_mm']:.0f} | {', '.join(falls) or 'none'} |")
    lines += ["", "Success at each factor against factor 1, per tracker, from the rows above: a tracker that fell only on "
              "speed would keep its factor-1 success when the walks are slowed down."]
    for tracker, rows in record["trackers"].items():
        base = rows.get("x1", {}).get("summary")
        if base is not None:
            parts = ", ".join(f"{k[1:]}x {r['summary']['success_rate'] - base['success_rate']:+.0%}" for k, r in rows.items() if k != "x1")
            lines.append(f"- `{tracker}`: {parts}")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_tracker_study_arguments(ap, "tracker_speed", "libraries of the scaled walks", out=RESULTS)
    ap.add_argument("--speeds", default="0.85,1,1.15,1.3", help="comma-separated time-scale factors (1: the walks themselves)")
    args = ap.parse_args(argv)
    try:
        speeds = [float(s) for s in args.speeds.split(",") if s]
    except ValueError as e:
        raise SystemExit(f"--speeds: {e}") from None
    if args.every < 1:
        raise SystemExit(f"--every must be >= 1, got {args.every}")
    if not speeds or len(set(speeds)) != len(speeds) or min(speeds) <= 0:
        raise SystemExit(f"--speeds: give distinct factors > 0, got {args.speeds!r}")
    require_trackers(args.tracker)
    record = {"header": header()}
    ensure_dataset(args.data, args.mocap)
    speeds_m_s = walk_speeds(args.data)
    record |= {"mean_speed_m_s": sum(speeds_m_s.values()) / len(speeds_m_s), "min_speed_m_s": min(speeds_m_s.values()),
               "max_speed_m_s": max(speeds_m_s.values()), "speeds": speeds}
    groups = speed_groups(args.data, speeds, args.every)
    record["frames"] = {key: {n: c.n_frames for n, c in clips} for key, clips in groups.items()}
    record["trackers"] = {}
    for t in args.tracker:
        label = tracker_label(t)
        work = args.work / label.replace("/", "_")
        work.mkdir(parents=True, exist_ok=True)
        record["trackers"][label] = zero_shot(t, groups, work)
    publish(args.name, record, markdown(record), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
