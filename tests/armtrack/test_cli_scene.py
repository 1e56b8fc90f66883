"""``armtrack plan ROBOT --scene FILE --goal ...``: planner.plan from the CLI.

Oracles: the saved trajectory re-loaded and sampled at 1 kHz against the scene
file (``Scene.from_file``), its end pose against the goal (rpy by pinocchio).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from armtrack.cli import main
from planner import Trajectory
from robots import Scene, models

SCENE = """\
robot: ur5
obstacles:
  - {name: table, shape: box, size: [1.6, 1.6, 0.04], xyz: [0, 0, -0.02]}
  - {name: wall, shape: box, size: [0.3, 0.06, 0.3], xyz: [-0.45, 0.0, 0.15]}
"""


@pytest.fixture()
def scene_file(tmp_path):
    p = tmp_path / "scene.yaml"
    p.write_text(SCENE)
    return p


def _dense_free(traj: Trajectory, scene: Scene) -> bool:
    t = np.linspace(0.0, traj.duration, int(traj.duration * 1000) + 2)
    return not any(scene.in_collision(q) for q in traj.sample(t)[0])


def test_plan_to_a_pose_around_the_wall(scene_file, tmp_path, capsys):
    out = tmp_path / "traj.npz"
    goal = [-0.45, -0.30, 0.20, 180.0, 0.0, 0.0]
    argv = ["plan", "ur5", "--scene", str(scene_file), "--pose", "--deg"]
    argv += ["--goal", *map(str, goal), "--out", str(out)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "smallest clearance" in printed and "sigma_min" in printed
    traj = Trajectory.load(out)
    robot = models.ur5()
    scene = Scene.from_file(scene_file, robot)
    assert _dense_free(traj, scene)
    T = robot.fk(traj.sample(traj.duration)[0])
    R = pin.rpy.rpyToMatrix(np.pi, 0.0, 0.0)
    assert np.allclose(T[:3, 3], goal[:3], atol=1e-5)
    assert np.allclose(T[:3, :3], R, atol=1e-5)
    assert np.allclose(traj.sample(0.0)[0], robot.default_q, atol=1e-9)


def test_plan_to_a_configuration(scene_file, tmp_path):
    out = tmp_path / "traj.npz"
    q_goal = [1.0, -1.57, 1.57, -1.57, -1.57, 0.0]
    argv = ["plan", "ur5", "--scene", str(scene_file), "--seed", "3"]
    argv += ["--goal", *map(str, q_goal), "--out", str(out)]
    assert main(argv) == 0
    traj = Trajectory.load(out)
    assert np.allclose(traj.sample(traj.duration)[0], q_goal, atol=1e-9)
    assert _dense_free(traj, Scene.from_file(scene_file, models.ur5()))


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--goal", "1", "2"], "--goal must be 6 joint values"),
        (["--goal", "1", "2", "3", "4", "--pose"], "--goal with --pose"),
        (["--goal", "1", "nan", "3", "--pose"], "--goal values must be finite"),
        ([], "--scene needs --goal"),
        (["--goal", "1", "2", "3", "--pose", "--waypoints", "w.csv"], "not both"),
    ],
)
def test_bad_goal_is_one_line_exit_2(scene_file, tmp_path, capsys, extra, needle):
    argv = ["plan", "ur5", "--scene", str(scene_file), "--out", str(tmp_path / "t.npz")]
    assert main(argv + extra) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1


def test_goal_without_scene_is_refused(tmp_path, capsys):
    argv = ["plan", "ur5", "--goal", "1", "2", "3", "--pose"]
    assert main(argv + ["--out", str(tmp_path / "t.npz")]) == 2
    assert "--scene" in capsys.readouterr().err
