"""The CLI on real URDFs: --tip, --joints, --srdf, and what info prints."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings

import numpy as np
import pinocchio as pin

from planner import Trajectory
from robots import from_urdf

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "robots"))
from erd import robot_file  # noqa: E402


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "armtrack", *args],
        capture_output=True,
        text=True,
        timeout=180,
    )


def test_info_prints_tip_locked_joints_and_limits_source():
    panda = robot_file("panda_description/urdf/panda.urdf")
    srdf = robot_file("panda_description/srdf/panda.srdf")
    proc = run("info", panda, "--joints", "arm", "--srdf", srdf)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "robot panda: 7 joints" in out
    assert "tip frame panda_hand_tcp" in out
    assert (
        "locked joints (2): panda_finger_joint1=0.001, panda_finger_joint2=0.001" in out
    )
    assert "limits source acceleration: derived" in out
    assert "limits source jerk: derived" in out
    notes = [ln for ln in proc.stderr.splitlines() if ln.startswith("armtrack: note:")]
    assert len(notes) == 1 and "derived" in notes[0]
    assert "Traceback" not in proc.stderr


def test_ambiguous_tip_is_one_line_naming_candidates_and_name_at_type_works():
    z1 = robot_file("z1_description/urdf/z1.urdf")
    proc = run("info", z1, "--tip", "gripperStator")
    assert proc.returncode == 2
    assert "FIXED_JOINT" in proc.stderr and "BODY" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    proc = run("info", z1, "--tip", "link06")
    assert proc.returncode == 0, proc.stderr
    assert "robot z1_description: 6 joints" in proc.stdout  # the gripper is locked
    assert "locked joints (1): jointGripper=0" in proc.stdout
    proc = run("info", z1, "--tip", "gripperStator@BODY")
    assert proc.returncode == 0, proc.stderr
    assert "tip frame gripperStator" in proc.stdout


def test_urdf_options_on_a_catalog_robot_exit_2():
    proc = run("info", "ur5", "--tip", "tool0")
    assert proc.returncode == 2 and ".urdf robots only" in proc.stderr


def test_ik_with_tip_solves_for_that_frame():
    ur5 = robot_file("ur_description/urdf/ur5_robot.urdf")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = from_urdf(ur5, tip_frame="wrist_3_link")
    T = robot.fk(np.array([0.3, -1.2, 1.4, -0.9, 1.1, 0.2]))
    rpy = pin.rpy.matrixToRpy(T[:3, :3])
    proc = run(
        "ik",
        ur5,
        "--tip",
        "wrist_3_link",
        "--xyz",
        *(repr(float(x)) for x in T[:3, 3]),
        "--rpy",
        *(repr(float(x)) for x in rpy),
    )
    assert proc.returncode == 0, proc.stderr
    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("q [rad|m]"))
    q = np.array(line.split("[", 2)[2].strip(" ]").split(), dtype=float)
    np.testing.assert_allclose(robot.fk(q)[:3, 3], T[:3, 3], atol=1e-5)


def test_plan_jerk_limited_on_the_ur10_respects_the_derived_limits(tmp_path):
    ur10 = robot_file("ur_description/urdf/ur10_robot.urdf")
    wp = tmp_path / "wp.csv"
    np.savetxt(
        wp, [[0, -1.5, 1.5, 0, 0, 0], [1.0, -1.0, 1.0, 0.5, 0.5, 0.5]], delimiter=","
    )
    out = tmp_path / "traj.npz"
    proc = run(
        "plan",
        ur10,
        "--waypoints",
        str(wp),
        "--out",
        str(out),
        "--jerk-limited",
        "--tip",
        "tool0",
    )
    assert proc.returncode == 0, proc.stderr
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = from_urdf(ur10)
    traj = Trajectory.load(str(out))
    t = np.linspace(0, traj.duration, int(traj.duration * 1000) + 2)
    _q, qd, qdd = traj.sample(t)
    assert (np.abs(qd) <= robot.vlim * (1 + 1e-6)).all()
    assert (np.abs(qdd) <= robot.alim * (1 + 1e-6)).all()
    jerk = np.diff(qdd, axis=0) / np.diff(t)[:, None]
    assert (np.abs(jerk) <= robot.jlim * (1 + 1e-3)).all()
    assert abs(qd[1]).max() < 1e-2  # no velocity step at the start


def test_info_on_a_reversed_limit_urdf_is_one_line_naming_the_joint(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text(
        '<robot name="r"><link name="a"/><link name="b"/>'
        '<joint name="j1" type="revolute"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/><limit lower="1" upper="-1" effort="1" velocity="1"/>'
        "</joint></robot>"
    )
    proc = run("info", str(bad))
    assert proc.returncode == 2
    assert proc.stderr.strip() == (
        "armtrack: error: path: joint 'j1': limit lower 1.0 is greater than upper -1.0"
    )
