"""Every example runs headless in a subprocess, exits 0 and prints its key numbers."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("[0-9][0-9]_*.py"))

# Per-example checks on the printed output: (regex, predicate on the captured group).
CHECKS = {
    "01_source_arms.py": [
        (r"T_0\^6 numeric check: \|T_sym - robot.fk\| = (\S+)", lambda v: float(v) < 1e-12),
        (r"det J = det J11 · det J22 .* max difference (\S+)", lambda v: float(v) < 1e-9),
        (r"wrist \(θ5 = 0\)\s+sigma_min = \S+\s+kind = (\S+)", lambda v: v == "wrist"),
        (r"elbow \(θ3 = 0\)\s+sigma_min = \S+\s+kind = (\S+)", lambda v: v == "elbow"),
        (r"shoulder\s+sigma_min = \S+\s+kind = (\S+)", lambda v: v == "shoulder"),
        (r"regular\s+sigma_min = (\S+)", lambda v: float(v) > 1e-2),
    ],
}


def test_there_are_examples():
    assert len(EXAMPLES) >= 6, [p.name for p in EXAMPLES]


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs_headless(path, tmp_path):
    env = dict(os.environ, ARMTRACK_HEADLESS="1", MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, str(path)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert proc.returncode == 0, f"{path.name} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    assert proc.stdout.strip(), f"{path.name} printed nothing"
    for pattern, ok in CHECKS.get(path.name, []):
        m = re.search(pattern, proc.stdout)
        assert m, f"{path.name}: no line matching {pattern!r} in\n{proc.stdout}"
        assert ok(m.group(1)), f"{path.name}: {m.group(0)!r} fails its check"
