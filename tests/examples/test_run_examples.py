"""Every example runs headless in a subprocess, exits 0 and prints its key numbers."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted(
    (Path(__file__).resolve().parents[2] / "examples").glob("[0-9][0-9]_*.py")
)

# Per-example checks on the printed output: (regex, predicate on the match).
CHECKS = {
    "01_source_arms.py": [
        (
            r"T_0\^6 numeric check: \|T_sym - robot.fk\| = (\S+)",
            lambda m: float(m[1]) < 1e-12,
        ),
        (
            r"det J = det J11 · det J22 .* max difference (\S+)",
            lambda m: float(m[1]) < 1e-9,
        ),
        (
            r"wrist \(θ5 = 0\)\s+sigma_min = \S+\s+kind = (\S+)",
            lambda m: m[1] == "wrist",
        ),
        (
            r"elbow \(θ3 = 0\)\s+sigma_min = \S+\s+kind = (\S+)",
            lambda m: m[1] == "elbow",
        ),
        (r"shoulder\s+sigma_min = \S+\s+kind = (\S+)", lambda m: m[1] == "shoulder"),
        (r"regular\s+sigma_min = (\S+)", lambda m: float(m[1]) > 1e-2),
    ],
    "02_equations_of_motion.py": [
        (r"max \|Δ\| = (\S+)", lambda m: float(m[1]) < 1e-9),
        # Christoffel table rows: c121 c221 c112 c122
        (
            r"direct drive\s+(-?\d+\.\d+)\s+(-?\d+\.\d+)\s+(-?\d+\.\d+)\s+(-?\d+\.\d+)\n",
            lambda m: abs(float(m[1])) > 0.1 and float(m[4]) == 0.0,
        ),
        (
            r"remote \(belt\)\s+(-?\d+\.\d+)\s+(-?\d+\.\d+)\s+(-?\d+\.\d+)\s+(-?\d+\.\d+)\n",
            lambda m: float(m[1]) == 0.0 and abs(float(m[2])) > 0.1,
        ),
        (
            r"five-bar decoupled\s+(-?\d+\.\d+)\s+(-?\d+\.\d+)\s+(-?\d+\.\d+)\s+(-?\d+\.\d+)\n",
            lambda m: all(float(v) == 0.0 for v in m.groups()),
        ),
    ],
    "03_singular_line.py": [
        (
            r"raise: SingularPath at s = (\S+), sigma_min = (\S+), kind = (\S+)",
            lambda m: (
                abs(float(m[1]) - 0.5) < 0.05 and float(m[2]) < 0.01 and m[3] == "wrist"
            ),
        ),
        (
            r"slow: duration (\S+) s, min sigma (\S+), tool deviation reported (\S+) m, "
            r"measured off-line (\S+) m",
            lambda m: float(m[2]) < 0.01 and float(m[3]) == 0.0 and float(m[4]) < 1e-4,
        ),
        (
            r"damp: duration \S+ s, min sigma \S+, tool deviation reported (\S+) m, "
            r"measured off-line (\S+) m",
            lambda m: 0 < float(m[1]) <= 5e-3 and float(m[2]) <= 5e-3 + 1e-4,
        ),
    ],
    "04_pick_and_place.py": [
        (r"events: \[\('grasp', \S+\), \('release', \S+\)\]", lambda m: True),
        (r"rms tracking error (\S+) rad", lambda m: float(m[1]) < 1e-3),
    ],
    "05_controller_tuning.py": [
        (
            r"rise time predicted (\S+) s, simulated (\S+) s",
            lambda m: abs(float(m[2]) / float(m[1]) - 1) < 0.05,
        ),
        (r"sweep \(Dask, \S+ s\), same ranking: (\S+)", lambda m: m[1] == "True"),
    ],
    "06_ci_tracking_test.py": [
        (r"(\d+) passed", lambda m: int(m[1]) >= 1),
    ],
    "07_obstacles.py": [
        (
            r"plan to the opening: \S+ s, .* smallest sigma_min (\S+)",
            lambda m: float(m[1]) >= 0.01,
        ),
        (
            r"lin into the shelf: \S+ s, certified, smallest distance (\S+) mm",
            lambda m: float(m[1]) > 0,
        ),
        (
            r"lin into board2: PathInCollision at s = (\S+), t = \S+ s, (.*)",
            lambda m: 0 < float(m[1]) < 1 and "board2" in m[2],
        ),
        (
            r"smallest clearance to the shelf (\S+) mm .* smallest sigma_min (\S+)",
            lambda m: float(m[1]) > 0 and float(m[2]) >= 0.01,
        ),
    ],
}


def test_there_are_examples():
    assert len(EXAMPLES) >= 7, [p.name for p in EXAMPLES]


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
    assert proc.returncode == 0, (
        f"{path.name} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    )
    assert proc.stdout.strip(), f"{path.name} printed nothing"
    assert "failed" not in proc.stdout.lower() or path.name != "06_ci_tracking_test.py"
    for pattern, ok in CHECKS.get(path.name, []):
        m = re.search(pattern, proc.stdout)
        assert m, f"{path.name}: no line matching {pattern!r} in\n{proc.stdout}"
        assert ok(m), f"{path.name}: {m.group(0)!r} fails its check"
