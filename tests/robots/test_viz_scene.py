"""robots.viz with a Scene: obstacles, held objects, collision geometry, red in collision."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import robots
from robots import ArmtrackError, Box, Capsule, Cylinder, Scene, Sphere
from robots.viz import ROOT, Viewer
from tests.support.viz import transforms

POSE_TOL = 1e-9


def props(v: Viewer) -> dict[tuple[str, str], Any]:
    return {
        (c["path"], c["property"]): c["value"]
        for c in v.commands()
        if c["type"] == "set_property"
    }


def at(xyz: tuple[float, float, float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = xyz
    return T


@pytest.fixture()
def scene() -> Scene:
    robot = robots.models.ur5()
    s = Scene(robot)
    s.add(Box((1.0, 1.0, 0.02)), at((0.0, 0.0, -0.05)), name="table")
    s.add(Cylinder(0.05, 0.3), at((0.5, 0.5, 0.15)), name="post")
    return s


def _paths(v: Viewer, name: str) -> list[str]:
    return [
        p for p in v.part_paths if "/scene/" in p and p.split("/")[-2].endswith(name)
    ]


def test_obstacles_are_drawn_at_their_poses(scene: Scene) -> None:
    v = Viewer(scene.robot, scene=scene)
    M = transforms(v)
    (table,) = _paths(v, "table")
    np.testing.assert_allclose(M[table], at((0.0, 0.0, -0.05)), atol=POSE_TOL)
    (post,) = _paths(v, "post")
    # meshcat cylinders run along y: the drawn y axis is the obstacle's z axis
    np.testing.assert_allclose(M[post][:3, 1], [0, 0, 1], atol=POSE_TOL)
    np.testing.assert_allclose(M[post][:3, 3], [0.5, 0.5, 0.15], atol=POSE_TOL)
    objs = {c["path"]: c["object"] for c in v.commands() if c["type"] == "set_object"}
    geom = objs[table]["geometries"][0]
    assert geom["type"] == "BoxGeometry"
    assert [geom["width"], geom["height"], geom["depth"]] == pytest.approx([1, 1, 0.02])


def test_attached_objects_move_with_the_tool(scene: Scene) -> None:
    grip = at((0.0, 0.0, 0.05))
    scene.attach(Sphere(0.03), grip, name="part", mass=0.2)
    robot = scene.robot
    v = Viewer(robot, scene=scene)
    q = np.array([0.3, -1.2, 1.1, -1.4, -1.5, 0.4])
    v.show(q)
    (part,) = _paths(v, "part")
    np.testing.assert_allclose(transforms(v)[part], robot.fk(q) @ grip, atol=1e-9)


def test_collision_geometry_follows_the_scene_shapes(scene: Scene) -> None:
    v = Viewer(scene.robot, scene=scene, collision=True)
    q = np.array([0.1, -1.0, 0.9, -1.2, -1.4, 0.2])
    v.show(q)
    M = transforms(v)
    shapes = [s for s in scene.shapes(q) if s.kind == "robot"]
    robot_parts = [p for p in v.part_paths if "/scene/robot/" in p]
    assert robot_parts
    # every drawn robot shape sits on one of the scene's placed robot shapes
    for p in robot_parts:
        origin = M[p][:3, 3]
        dist = min(
            np.linalg.norm(origin - s.pose[:3, 3])
            - (0.5 * s.shape.length if isinstance(s.shape, Capsule) else 0.0)
            for s in shapes
        )
        assert dist <= 1e-9
    hidden = [k for k, val in props(v).items() if k[1] == "visible" and val is False]
    assert hidden == []


def test_bodies_in_collision_turn_red_and_back(scene: Scene) -> None:
    robot = scene.robot
    q_free = np.array([0.0, -1.57, 1.2, -1.2, -1.57, 0.0])
    assert not scene.in_collision(q_free)
    tool = robot.fk(q_free)[:3, 3]
    scene.add(Sphere(0.05), at(tuple(tool)), name="ball")
    v = Viewer(robot, scene=scene)
    q_hit = q_free
    pairs = scene.collisions(q_hit)
    assert pairs
    v.show(q_hit)
    bodies = {b for pair in pairs for b in pair}
    assert set(v.in_collision) == bodies
    P = props(v)
    (ball,) = _paths(v, "ball")
    assert P[(ball, "color")] == pytest.approx([1.0, 0.0, 0.0, 1.0])
    red_robot = [
        k[0]
        for k, val in P.items()
        if k[1] == "color" and "/scene/robot/" in k[0] and val[:3] == [1.0, 0.0, 0.0]
    ]
    assert red_robot
    assert all(P[(p, "visible")] is True for p in red_robot)
    # move away: the colours come back and the robot shapes hide again
    q_away = q_free + np.array([1.2, 0, 0, 0, 0, 0])
    assert not scene.in_collision(q_away)
    v.show(q_away)
    P = props(v)
    assert v.in_collision == []
    assert P[(ball, "color")][:3] != pytest.approx([1.0, 0.0, 0.0])
    assert all(P[(p, "visible")] is False for p in red_robot)


def test_scene_argument_is_checked(scene: Scene) -> None:
    with pytest.raises(ArmtrackError, match="scene must be a robots.Scene"):
        Viewer(scene.robot, scene="table")
    with pytest.raises(ArmtrackError, match="scene must be a Scene of a robot with 2"):
        Viewer(robots.models.planar_2r(), scene=scene)


def test_saved_page_embeds_the_scene(scene: Scene, tmp_path) -> None:
    v = Viewer(scene.robot, scene=scene)
    html = tmp_path / "s.html"
    v.save_html(html)
    assert html.stat().st_size > 100_000
    assert ROOT.encode() in b"".join(
        c["path"].encode() for c in v.commands() if c["type"] == "set_object"
    )


def test_held_object_rests_outside_grasp_and_release(scene: Scene) -> None:
    import planner
    from planner.trajectory import Event

    grip = at((0.0, 0.0, 0.05))
    scene.attach(Sphere(0.03), grip, name="part", mass=0.2)
    robot = scene.robot
    q0 = np.array([0.3, -1.2, 1.1, -1.4, -1.5, 0.4])
    q1 = np.array([-0.5, -1.0, 1.3, -1.6, -1.4, 0.1])
    base = planner.ptp(robot, q0, q1)
    t_g, t_r = 0.3 * base.duration, 0.7 * base.duration
    traj = base.with_labels(events=[Event("grasp", t_g), Event("release", t_r)])
    v = Viewer(robot, scene=scene)
    fps = 25.0
    v.play(traj, fps=fps)
    (part,) = _paths(v, "part")
    anim = next(c for c in v.commands() if c["type"] == "set_animation")
    clip = {a["path"]: a["clip"] for a in anim["animations"]}[part]
    keys = {t["name"]: t["keys"] for t in clip["tracks"]}[".position"]
    inside = 0
    for key in keys:
        t = key["time"] / fps
        held_t = min(max(t, t_g), t_r)  # where the tool held it
        expected = robot.fk(traj.sample(held_t)[0]) @ grip
        np.testing.assert_allclose(key["value"], expected[:3, 3], atol=1e-6)
        inside += t_g <= t <= t_r
    assert 0 < inside < len(keys)
    # before the animation runs the object rests where it is grasped, not at the tool
    at_grasp = robot.fk(traj.sample(t_g)[0]) @ grip
    np.testing.assert_allclose(transforms(v)[part], at_grasp, atol=1e-9)
    assert not np.allclose(at_grasp, robot.fk(q0) @ grip, atol=1e-3)


def test_held_object_follows_the_tool_without_grasp_events(scene: Scene) -> None:
    import planner

    grip = at((0.0, 0.0, 0.05))
    scene.attach(Sphere(0.03), grip, name="part", mass=0.2)
    robot = scene.robot
    q0 = np.array([0.3, -1.2, 1.1, -1.4, -1.5, 0.4])
    traj = planner.ptp(robot, q0, q0 + 0.3)
    v = Viewer(robot, scene=scene)
    v.play(traj, fps=20.0)
    (part,) = _paths(v, "part")
    anim = next(c for c in v.commands() if c["type"] == "set_animation")
    clip = {a["path"]: a["clip"] for a in anim["animations"]}[part]
    keys = {t["name"]: t["keys"] for t in clip["tracks"]}[".position"]
    for key in keys:
        q = traj.sample(key["time"] / 20.0)[0]
        np.testing.assert_allclose(key["value"], (robot.fk(q) @ grip)[:3, 3], atol=1e-6)
