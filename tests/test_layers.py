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


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _runtime_imports(path: Path, modules: set[str]) -> set[str]:
    """Our modules imported by ``path`` at run time (lazy imports included).

    Imports under ``if TYPE_CHECKING:`` are annotations only and never run.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"))
    me = _module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    skip = {
        id(n)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and ast.unparse(node.test).endswith("TYPE_CHECKING")
        for n in ast.walk(node)
    }
    found = set()
    for node in ast.walk(tree):
        if id(node) in skip or not isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        else:
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([node.module] if node.module else []))
            targets = [f"{base}.{a.name}" for a in node.names] + [base]
        for t in targets:
            if t in modules and t != me and not me.startswith(t + "."):
                found.add(t)
                break
    return found


@pytest.mark.parametrize("package", ["robots", "planner", "controllers", "armtrack"])
def test_no_import_circles_inside_a_package(package):
    files = sorted((ROOT / package).rglob("*.py"))
    modules = {_module_name(f) for f in files}
    graph = {_module_name(f): _runtime_imports(f, modules) for f in files}

    def reaches(start: str, goal: str) -> bool:
        seen, todo = set(), [start]
        while todo:
            m = todo.pop()
            for t in graph[m]:
                if t == goal:
                    return True
                if t not in seen:
                    seen.add(t)
                    todo.append(t)
        return False

    circles = sorted(
        (a, b) for a in graph for b in graph[a] if a < b and reaches(b, a)
    ) + sorted((a, b) for a in graph for b in graph[a] if a > b and reaches(b, a))
    assert not circles, f"modules that import each other (through others): {circles}"
