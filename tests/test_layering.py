"""docs/DESIGN.md (Layering): cosmo imports neither sim nor imitation, sim does not import imitation,
and none of the three imports benchmarks or experiments. Checked on every import statement of every
module, inside functions and TYPE_CHECKING blocks too."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: package -> the project packages it must not import
FORBIDDEN = {
    "cosmo": {"sim", "imitation", "benchmarks", "experiments"},
    "sim": {"imitation", "benchmarks", "experiments"},
    "imitation": {"benchmarks", "experiments"},
}


def imported_packages(source: str) -> set[tuple[int, str]]:
    """(line, top-level package) of every absolute import in `source`."""
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found |= {(node.lineno, alias.name.split(".")[0]) for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add((node.lineno, node.module.split(".")[0]))
    return found


def violations(package: str) -> list[str]:
    bad = []
    for path in sorted((ROOT / package).rglob("*.py")):
        for line, top in imported_packages(path.read_text()):
            if top in FORBIDDEN[package]:
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {top}")
    return bad


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_a_package_imports_only_the_layers_below_it(package: str) -> None:
    assert violations(package) == []


def test_the_check_finds_an_import_inside_a_function() -> None:
    source = "import numpy\n\ndef f():\n    from sim.retarget import retarget\n    import imitation.judge as j\n"
    assert imported_packages(source) == {(1, "numpy"), (4, "sim"), (5, "imitation")}
