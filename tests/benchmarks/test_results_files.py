"""Results files: provenance in every header, atomic writes, clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.lib.common import header, machine, provenance, write_results


@pytest.mark.slow
def test_header_says_which_code_made_the_results() -> None:
    h = header()
    assert h["commit"] != "unknown" and isinstance(h["uncommitted_changes"], bool)
    assert h["commit"].endswith("+ uncommitted changes") == h["uncommitted_changes"]
    from benchmarks.lib.pairs import PROTOCOL

    assert h["protocol"] == PROTOCOL and f", benchmark protocol {PROTOCOL}, " in provenance(h)


def test_the_machine_line_gives_the_cpu_clock_where_the_kernel_reports_it(tmp_path: Path) -> None:
    """Machines sharing the model name "AMD EPYC" ran the same recipe at 472 and 1,103 samples/s: the clock tells them apart."""
    x86 = tmp_path / "x86"
    x86.write_text("processor\t: 0\nmodel name\t: AMD EPYC\ncpu MHz\t\t: 2445.414\n\nprocessor\t: 1\nmodel name\t: AMD EPYC\ncpu MHz\t\t: 2445.414\n")
    arm = tmp_path / "arm"  # no model name, no clock
    arm.write_text("processor\t: 0\nBogoMIPS\t: 50.00\nCPU implementer\t: 0x41\n")
    m = machine(x86)
    assert (m["cpu"], m["cpu_mhz"]) == ("AMD EPYC", 2445)
    assert machine(arm)["cpu_mhz"] is None and machine(tmp_path / "missing")["cpu_mhz"] is None
    record = {"command": "c", "date": "d", "commit": "x", "machine": m}
    assert provenance(record) == f"`c` — d, commit x, AMD EPYC at 2445 MHz, {m['cores']} cores"
    assert provenance({**record, "machine": {"cpu": "AMD EPYC", "cores": 2}}) == "`c` — d, commit x, AMD EPYC, 2 cores"  # an older record


def test_results_are_written_whole_or_not_at_all(tmp_path: Path) -> None:
    j, m = write_results("study", {"x": 1}, "# study", tmp_path)
    assert json.loads(j.read_text()) == {"x": 1} and m.read_text() == "# study\n"
    with pytest.raises(TypeError, match="'NoneType' object is not callable"):  # its __str__ is None: a record that cannot be serialised: the old files stay whole
        write_results("study", {"x": object.__new__(type("Bad", (), {"__str__": None}))}, "# new", tmp_path)
    assert json.loads(j.read_text()) == {"x": 1} and m.read_text() == "# study\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.json", "study.md"]


def test_an_unwritable_results_folder_is_a_clear_error(tmp_path: Path) -> None:
    blocker = tmp_path / "results"
    blocker.write_text("a file where the folder should be")
    with pytest.raises(OSError, match=f"cannot write the results of study into {blocker}"):
        write_results("study", {"x": 2}, "# new", blocker)
    assert blocker.read_text() == "a file where the folder should be"


@pytest.mark.parametrize("failure", ["disk full on the second file", "read-only folder at the rename"])
def test_a_full_disk_or_a_read_only_folder_leaves_the_earlier_pair_whole(tmp_path: Path, monkeypatch, failure) -> None:
    """Running as root, chmod cannot make a folder read-only here, so the OS errors are injected
    where a full disk (ENOSPC while writing) or a read-only file system (EROFS at the rename) meets
    the writer."""
    import errno
    import os

    write_results("study", {"x": 1}, "# old", tmp_path)
    if failure.startswith("disk full"):
        real_write = Path.write_text

        def write_text(self, data, *args, **kwargs):
            if self.name.startswith(".study.") and data.startswith("# new"):
                real_write(self, data[:3])  # part of it, then the disk is full
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            return real_write(self, data, *args, **kwargs)

        monkeypatch.setattr(Path, "write_text", write_text)
        reason = "No space left on device"
    else:
        def replace(src, dst):
            raise OSError(errno.EROFS, os.strerror(errno.EROFS))

        monkeypatch.setattr(os, "replace", replace)
        reason = "Read-only file system"
    with pytest.raises(OSError, match=f"cannot write the results of study into {tmp_path}: {reason}"):
        write_results("study", {"x": 2}, "# new", tmp_path)
    monkeypatch.undo()
    assert json.loads((tmp_path / "study.json").read_text()) == {"x": 1}  # neither file replaced
    assert (tmp_path / "study.md").read_text() == "# old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.json", "study.md"]  # no temporaries left


def test_results_name_files_relative_to_the_checkout_not_the_machine(tmp_path: Path) -> None:
    from benchmarks.lib.common import REPO

    record = {"tracker": REPO / "models" / "tracker", "clips": [str(REPO / "runs" / "a.npz") + ":30"], "n": 3}
    j, _ = write_results("study", record, "# study", tmp_path)
    assert json.loads(j.read_text()) == {"tracker": "models/tracker", "clips": ["runs/a.npz:30"], "n": 3}
