"""Import direction: robots <- planner, robots <- controllers, armtrack on top.

Parsed with ``ast`` (every import statement, including those inside functions),
so a lazy import that breaks the layering is caught too.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
OURS = {"robots", "planner", "controllers", "armtrack", "examples", "tests"}
ALLOWED = {
    "robots": {"robots"},
    "planner": {"robots", "planner"},
    "controllers": {"robots", "controllers"},
    "armtrack": {"robots", "planner", "controllers", "armtrack"},
}


def imported_packages(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module.split(".")[0])
    return found & OURS


@pytest.mark.parametrize("package", list(ALLOWED))
def test_package_imports_follow_the_layers(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files
    bad = {
        str(f.relative_to(ROOT)): sorted(imported_packages(f) - ALLOWED[package])
        for f in files
    }
    bad = {k: v for k, v in bad.items() if v}
    assert not bad, f"{package} imports outside its layer: {bad}"


def test_import_robots_loads_no_optional_heavy_module():
    code = (
        "import sys, robots, planner, controllers; "
        "print(sorted(m for m in ('sympy', 'meshcat', 'matplotlib', 'control')"
        " if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == "[]", out
