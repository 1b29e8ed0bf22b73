"""Shared bits of the benchmark scripts: where results go, what machine made them, and the pieces of
every report (the provenance line, markdown tables, numbers, learning curves)."""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import platform
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
RESULTS = REPO / "benchmarks" / "results"
DEFAULT_MOCAP = REPO.parent / "shared" / "mocap"


def machine(cpuinfo: Path = Path("/proc/cpuinfo")) -> dict:
    """What ran a benchmark: CPU model, its clock as the kernel reports it (machines that share a model
    name differ by it: 1996 and 2445 MHz "AMD EPYC" gave 472 and 1,103 samples/s on the same recipe),
    cores, memory and Python."""
    cpu = platform.processor() or platform.machine()
    cpu_mhz = None
    try:
        for line in cpuinfo.read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name":
                cpu = value.strip()
            elif key.strip() == "cpu MHz":
                cpu_mhz = round(float(value))
                break
    except (OSError, ValueError):
        pass
    mem_gib = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    return {"cpu": cpu, "cpu_mhz": cpu_mhz, "cores": os.cpu_count(), "memory_gib": round(mem_gib, 1), "python": platform.python_version()}


def _git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, check=True).stdout.strip()


def uncommitted_changes() -> bool | None:
    """Whether tracked files differ from HEAD (None outside a git checkout)."""
    try:
        return bool(_git("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.CalledProcessError):
        return None


def commit() -> str:
    """HEAD's short hash, marked when the tree has uncommitted changes (the results then come from
    code that no commit holds)."""
    try:
        sha = _git("rev-parse", "--short", "HEAD")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return f"{sha} + uncommitted changes" if uncommitted_changes() else sha


def header() -> dict:
    """What made a record: the command, date, commit (and whether the tree had uncommitted changes), the
    machine, and the benchmark protocol version (benchmarks.lib.pairs.PROTOCOL) its figures follow."""
    from benchmarks.lib.pairs import PROTOCOL

    return {
        "protocol": PROTOCOL,
        "command": " ".join([Path(sys.executable).name] + sys.argv),
        "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "commit": commit(),
        "uncommitted_changes": uncommitted_changes(),
        "machine": machine(),
    }


def made_by(record: dict) -> str:
    """What made a record (its header()), as a page says it: command, date, commit, and the benchmark protocol
    where the record has one."""
    protocol = f", benchmark protocol {record['protocol']}" if "protocol" in record else ""
    return f"`{record['command']}` — {record['date']}, commit {record['commit']}{protocol}"


def provenance(record: dict) -> str:
    """The report line that says what made a record (its header()): made_by's, then CPU and cores."""
    return f"{made_by(record)}, {cpu_label(record['machine'])}, {record['machine']['cores']} cores"


def cpu_label(machine_record: dict) -> str:
    """A record's CPU as a report names it: the model, and its clock where the record has one."""
    mhz = machine_record.get("cpu_mhz")  # records written before the field have none
    return f"{machine_record['cpu']} at {mhz} MHz" if mhz else machine_record["cpu"]


def table_head(*columns: str) -> list[str]:
    """The first two lines of a markdown table with these column titles."""
    return ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]


def fmt(v: float, nd: int = 1) -> str:
    """`v` with `nd` decimals for a table cell; a dash where it is not a finite number."""
    return "—" if not math.isfinite(v) else f"{v:.{nd}f}"


def plot_learning_curve(ax, curve: list[dict], key: str, colour: str, name: str) -> None:
    """One PPO learning curve on `ax`: the frame-0 evaluation (solid) and the random-start training
    episodes (dashed) of `key` ("normalized_return" or "normalized_length"), on a 0-1 axis."""
    s = [c["samples"] for c in curve]
    ax.plot(s, [c[f"eval_{key}"] for c in curve], color=colour, label=f"{name}: from frame 0")
    ax.plot(s, [c[f"train_{key}"] for c in curve], color=colour, ls="--", alpha=0.7, label=f"{name}: training (random starts)")
    ax.set_xlabel("samples")
    ax.set_ylabel(key.replace("_", " "))
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)


def write_results(name: str, record: dict, markdown: str, out_dir: Path = RESULTS) -> tuple[Path, Path]:
    """Write <name>.json and <name>.md together atomically: the earlier pair stays whole until both
    replacements are complete (a full disk or a read-only folder part-way leaves it as it was),
    and a folder that cannot be written is an error naming it and the reason. Every absolute path in
    the record is written relative to the repository root (cosmo.paths.relative_paths), so no page
    names the machine that made it."""
    from cosmo.data.atomic import atomic_paths
    from cosmo.paths import relative_paths

    j = out_dir / f"{name}.json"
    m = out_dir / f"{name}.md"
    record = relative_paths(json.loads(json.dumps(record, default=str)), REPO)
    text = json.dumps(record, indent=2) + "\n"
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        with atomic_paths([j, m]) as (tj, tm):
            tj.write_text(text)
            tm.write_text(markdown.rstrip() + "\n")
    except OSError as exc:
        raise OSError(f"cannot write the results of {name} into {out_dir}: {exc.strerror or exc}") from exc
    return j, m


def publish(name: str, record: dict, markdown: str, out_dir: Path = RESULTS) -> tuple[Path, Path]:
    """write_results, then the page and where both went, on stdout."""
    j, m = write_results(name, record, markdown, out_dir)
    print(markdown)
    print(f"wrote {j} and {m}")
    return j, m


def pin_to_one_cpu() -> str | None:
    """Pin this process to its last allowed CPU (single-core timings); what was pinned, or None."""
    if not hasattr(os, "sched_setaffinity"):
        return None
    cpu = sorted(os.sched_getaffinity(0))[-1]
    os.sched_setaffinity(0, {cpu})
    return f"cpu {cpu}"


def add_tracker_study_arguments(ap, name: str, work_help: str, out: Path = RESULTS) -> None:
    """The options of a study of trackers on the held-out walks (experiments/tracker_speed.py,
    experiments/tracker_robustness.py): --tracker, --every, --data, --mocap, --work, --out (default
    `out`), --name (default `name`)."""
    ap.add_argument("--tracker", type=Path, nargs="+", default=[REPO / "models" / "tracker"], help="policies (run folders or exports)")
    ap.add_argument("--every", type=int, default=1, help="score every N-th held-out walk (1: all 21)")
    ap.add_argument("--data", type=Path, default=REPO / "data" / "bandai2.npz")
    ap.add_argument("--mocap", type=Path, default=DEFAULT_MOCAP, help="built into --data first if it does not exist")
    ap.add_argument("--work", type=Path, default=REPO / "runs" / name, help=work_help)
    ap.add_argument("--out", type=Path, default=out)
    ap.add_argument("--name", default=name, help="results page name (<out>/<name>.md and .json)")


def require_trackers(trackers: list[Path]) -> None:
    """Exit naming the first --tracker that holds no policy (final_model.zip)."""
    for t in trackers:
        if not (t / "final_model.zip").is_file():
            raise SystemExit(f"--tracker {t}: no final_model.zip there (a run folder or an export)")


def tracker_label(tracker: Path) -> str:
    """A tracker's path as the pages name it: relative to the repository where it lies inside it."""
    return str(tracker.resolve().relative_to(REPO)) if tracker.resolve().is_relative_to(REPO) else str(tracker)


def evenly_spread(count: int, n: int) -> list[int]:
    """Indices of min(n, count) items spread evenly over `count` (first and last included): the physical
    benchmark's real-mocap walks among the D_R walks, which are ordered by style."""
    import numpy as np

    return [int(i) for i in np.unique(np.linspace(0, count - 1, min(n, count)).round().astype(int))]
