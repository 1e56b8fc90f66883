"""The armtrack command line: each command runs and its output is checked."""

from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest

from robots import models


def run(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "armtrack", *args],
        capture_output=True,
        text=True,
        timeout=180,
        cwd=cwd,
    )


@pytest.mark.parametrize("cmd", [[], ["demo"], ["info"], ["derive"], ["ik"], ["plan"]])
def test_help_everywhere(cmd):
    proc = run(*cmd, "--help")
    assert proc.returncode == 0
    assert "usage: armtrack" in proc.stdout


def test_info_prints_table_and_reach():
    proc = run("info", "ur5")
    assert proc.returncode == 0, proc.stderr
    assert "robot ur5: 6 joints" in proc.stdout
    rows = [
        line for line in proc.stdout.splitlines() if re.match(r"\s+\d\s+revo", line)
    ]
    assert len(rows) == 6
    reach = float(re.search(r"reach .*: ([0-9.]+) m", proc.stdout).group(1))
    # the farthest tool point cannot exceed the sum of the DH link extents
    bound = sum(np.hypot(L.a, L.d) for L in models.ur5().links)
    assert 0.8 < reach <= bound


def test_info_reads_description_files(tmp_path):
    from robots.description import to_file

    path = to_file(models.planar_2r(), tmp_path / "two.yaml")
    proc = run("info", str(path))
    assert proc.returncode == 0, proc.stderr
    assert "2 joints" in proc.stdout


def test_ik_solves_a_reachable_pose():
    import pinocchio as pin

    robot = models.ur5()
    q_true = np.array([0.4, -1.2, 1.4, -1.8, -1.6, 0.3])
    T = robot.fk(q_true)
    rpy = pin.rpy.matrixToRpy(T[:3, :3])
    proc = run("ik", "ur5", "--xyz", *map(str, T[:3, 3]), "--rpy", *map(str, rpy))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "success      True" in proc.stdout
    q_txt = re.search(r"q \[rad\|m\]\s+\[([^\]]+)\]", proc.stdout, re.S).group(1)
    q = np.array([float(v) for v in q_txt.split()])
    np.testing.assert_allclose(robot.fk(q)[:3, 3], T[:3, 3], atol=1e-5)


def test_plan_writes_a_trajectory(tmp_path):
    from planner import Trajectory

    robot = models.ur5()
    wp = np.array([robot.default_q, robot.default_q + 0.3, robot.default_q - 0.2])
    csv = tmp_path / "wp.csv"
    np.savetxt(csv, wp, delimiter=",")
    out = tmp_path / "traj.npz"
    proc = run("plan", "ur5", "--waypoints", str(csv), "--out", str(out))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    traj = Trajectory.load(out)
    printed = float(re.search(r"duration ([0-9.]+) s", proc.stdout).group(1))
    assert abs(printed - traj.duration) < 1e-3
    q0, _, _ = traj.sample(0.0)
    q1, _, _ = traj.sample(traj.duration)
    np.testing.assert_allclose(q0, wp[0], atol=1e-9)
    np.testing.assert_allclose(q1, wp[-1], atol=1e-9)


def test_derive_prints_latex():
    proc = run("derive", "planar_2r", "--latex")
    assert proc.returncode == 0, proc.stderr
    assert "\\cos" in proc.stdout and "\\sin" in proc.stdout


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["info", "no_such_robot"], "neither a catalog name"),
        (
            ["ik", "ur5", "--xyz", "0.3", "0.1", "0.2", "--q0", "1", "2"],
            "q0 must be a vector of length 6",
        ),
        (
            ["plan", "ur5", "--waypoints", "missing.csv", "--out", "t.npz"],
            "no such file",
        ),
        (["derive", "ur5"], "pass --force"),
    ],
)
def test_errors_are_one_line_with_exit_code_2(args, fragment, tmp_path):
    proc = run(*args, cwd=tmp_path)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("armtrack: error:"), proc.stderr
    assert fragment in lines[0]
    assert "Traceback" not in proc.stderr


def test_unreachable_ik_exits_1_with_a_message():
    proc = run("ik", "ur5", "--xyz", "5", "0", "0")
    assert proc.returncode == 1
    assert "success      False" in proc.stdout
