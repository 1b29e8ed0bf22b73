"""Every `python -m` entry point maps the project's errors to `error: <message>` and exit 2
(cosmo.cli.cli_main), and lets bugs through; issue 49 item 7."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosmo.cli import cli_main
from cosmo.data.errors import DatasetError
from cosmo.errors import ConfigError, CosmoPhysError

ROOT = Path(__file__).resolve().parents[1]
TRACKER = ROOT / "models" / "tracker"

#: Every module run as `python -m`, with a command line whose input file does not exist.
ENTRY_POINTS = {
    "cosmo.data": ["info", "{missing}"],
    "cosmo.generate": ["--start", "x:0", "--out", "{tmp}/out.npz", "--data", "{missing}"],
    "cosmo.train": ["local", "--data", "{missing}", "--out", "{tmp}/run"],
    "cosmo.train_rivals": ["--methods", "vae", "--models", "{missing}"],
    "sim.metrics": ["{missing}"],
    "sim.retarget": ["{missing}", "--out", "{tmp}/out.npz"],
    "sim.export": ["{missing}", "--out", "{tmp}/out.bvh"],
    "sim.play": ["{missing}", "--video", "{tmp}/out.mp4"],
    "imitation.recipe": ["--data", "{missing}", "--out", "{tmp}/run"],
    "imitation.interpolate": ["{missing}", "{missing}", "--alpha", "0.5", "--out", "{tmp}/out"],
    "imitation.export": ["{missing}", "--out", "{tmp}/out"],
    "imitation.evaluate": ["{missing}"],
    "imitation.generate": ["--start", "x:0", "--out", "{tmp}/out.npz", "--data", "{missing}", "--tracker", "{missing}"],
    "imitation.train": ["--clips", "{missing}", "--out", "{tmp}/run", "--timesteps", "64"],
    "imitation.perform": ["--start", "x:0", "--out", "{tmp}/out.npz", "--data", "{missing}", "--tracker", "{missing}"],
    "imitation.generated_library": ["--data", "{missing}", "--out", "{tmp}/out"],
}


def _main_module(name: str):
    module = importlib.import_module(name)
    return importlib.import_module(f"{name}.__main__") if hasattr(module, "__path__") else module


def _run(module: str, args: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", module, *args], cwd=ROOT, capture_output=True, text=True, timeout=120)


def test_every_entry_point_is_listed_and_wrapped() -> None:
    """Each module with an `if __name__ == "__main__"` block is here, and its main wears cli_main."""
    found = set()
    for package in ("cosmo", "sim", "imitation"):
        for path in (ROOT / package).rglob("*.py"):
            if '__name__ == "__main__"' in path.read_text():
                parts = path.relative_to(ROOT).with_suffix("").parts
                found.add(".".join(parts[:-1] if parts[-1] == "__main__" else parts))
    assert found == set(ENTRY_POINTS)
    for name in ENTRY_POINTS:
        assert getattr(_main_module(name).main, "cli_main", False), f"{name}.main is not wrapped by cosmo.cli.cli_main"


@pytest.mark.slow
@pytest.mark.parametrize("module", sorted(ENTRY_POINTS))
def test_missing_input_exits_2_naming_it(tmp_path, module) -> None:
    missing = tmp_path / "no_such_input.npz"
    args = [a.format(missing=missing, tmp=tmp_path) for a in ENTRY_POINTS[module]]
    proc = _run(module, args)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stderr.startswith("error: ") and "no_such_input.npz" in proc.stderr


@pytest.mark.slow
def test_a_setting_out_of_range_exits_2_naming_it(tmp_path) -> None:
    proc = _run("sim.retarget", [str(tmp_path / "clip.npz"), "--out", str(tmp_path / "out.npz"), "--limit-gain", "5"])
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr == "error: config limit_gain must be in (0, 1], got 5.0\n"


def _write_garbage(path: Path) -> Path:
    path.write_bytes(b"this is not an npz archive")
    return path


@pytest.mark.slow
def test_train_malformed_dataset_is_a_clear_error(tmp_path, capsys) -> None:
    """imitation.train let DatasetError through as a traceback."""
    from imitation import train

    bad = _write_garbage(tmp_path / "broken.npz")
    assert train.main(["--clips", str(bad), "--out", str(tmp_path / "run"), "--timesteps", "64"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "broken.npz" in err
    assert not (tmp_path / "run" / "model.zip").exists()


@pytest.mark.slow
def test_evaluate_malformed_clip_is_a_clear_error(tmp_path, capsys) -> None:
    from imitation import evaluate

    bad = _write_garbage(tmp_path / "broken.npz")
    assert evaluate.main([str(TRACKER), "--clip", str(bad), "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "broken.npz" in err
    assert evaluate.main([str(TRACKER), "--clip", str(tmp_path / "absent.npz"), "--episodes", "1"]) == 2
    assert "absent.npz" in capsys.readouterr().err


@pytest.mark.slow
def test_evaluate_clip_that_fails_retargeting_is_a_clear_error(tmp_path, capsys) -> None:
    """imitation.evaluate let RetargetError through as a traceback: a well-formed clip whose legs
    have no length cannot be scaled onto the humanoid."""
    from cosmo.data.clip import Clip, save_clip
    from imitation import evaluate

    flat = tmp_path / "flat.npz"
    save_clip(flat, Clip(np.zeros((60, 21, 3), np.float32), 30.0, "mocap"))
    assert evaluate.main([str(TRACKER), "--clip", str(flat), "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "legs have no length" in err


def test_cli_main_maps_the_root_error_to_2_and_lets_bugs_through(capsys) -> None:
    @cli_main
    def main(argv=None):
        if argv == ["data"]:
            raise DatasetError("clip 'walk_9' is not in data.npz")
        if argv == ["config"]:
            raise ConfigError("--tolerance-m must be > 0")
        if argv == ["root"]:
            raise CosmoPhysError("something named")
        if argv == ["bug"]:
            raise ZeroDivisionError("a bug")
        if argv == ["value"]:
            raise ValueError("a plain ValueError is a bug too")
        if argv == ["stop"]:
            raise KeyboardInterrupt
        return None if argv == ["none"] else 3

    assert main(["data"]) == 2 and capsys.readouterr().err == "error: clip 'walk_9' is not in data.npz\n"
    assert main(["config"]) == 2 and "--tolerance-m" in capsys.readouterr().err
    assert main(["root"]) == 2
    assert main(["none"]) == 0 and main([]) == 3
    for argv, exc, message in ((["bug"], ZeroDivisionError, "a bug"), (["value"], ValueError, "a plain ValueError"),
                               (["stop"], KeyboardInterrupt, "^$")):
        with pytest.raises(exc, match=message):  # propagated as raised, not turned into exit 2
            main(argv)
    assert main.__name__ == "main" and main.cli_main


def test_every_project_error_derives_from_the_root() -> None:
    from cosmo.data.errors import AsfAmcParseError, BVHParseError, ClipFormatError, MotionDataError, SkeletonMappingError
    from cosmo.dataclass_cli import ConfigError as ReExported
    from cosmo.models.checkpoint import CheckpointError
    from cosmo.search import UnreachableError
    from imitation.errors import ClipTooShortError, ImitationConfigError, ImitationError, RunFolderError
    from imitation.library import ClipSelectionError
    from sim.play import RenderError
    from sim.retarget.errors import RetargetError

    errors = [MotionDataError, BVHParseError, AsfAmcParseError, SkeletonMappingError, ClipFormatError, DatasetError,
              UnreachableError, CheckpointError, ConfigError, RetargetError, RenderError, ImitationError,
              ImitationConfigError, ClipTooShortError, RunFolderError, ClipSelectionError]
    assert all(issubclass(e, CosmoPhysError) for e in errors)
    assert ReExported is ConfigError
    for e in (ConfigError, RetargetError, ImitationError):  # callers catching ValueError still do
        assert issubclass(e, ValueError)
    assert issubclass(RenderError, RuntimeError)
