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
