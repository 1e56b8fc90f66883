"""Scene: obstacles, attached objects, queries, payload, files, threads, pickle."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from robots import ArmtrackError, Box, Capsule, Scene, Sphere, models
from robots.errors import InvalidArgument, InvalidScene

DIST_TOL = 1e-9  # closed-form distances of primitive pairs (analytic in coal)


def _at(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def test_empty_scene_checks_self_collision_only() -> None:
    robot = models.ur5()
    scene = Scene(robot)
    assert scene.obstacles == ()
    assert not scene.in_collision(robot.default_q)
    assert scene.collisions(robot.default_q) == []
    assert scene.distance(robot.default_q) > 0


def test_obstacle_on_the_tool_collides_and_names_the_pair() -> None:
    robot = models.ur5()
    scene = Scene(robot)
    q = robot.default_q
    scene.add(Sphere(0.05), robot.fk(q), name="ball")
    assert scene.in_collision(q)
    assert ("link6", "ball") in scene.collisions(q)
    rep = scene.distance_report(q)
    assert rep.distance < 0
    assert "ball" in rep.pair
    scene.remove("ball")
    assert not scene.in_collision(q)


def test_obstacle_touching_the_base_is_allowed() -> None:
    robot = models.ur5()
    scene = Scene(robot)
    scene.add(Box((2.0, 2.0, 0.1)), _at(0, 0, -0.04), name="table")  # cuts the base
    assert not scene.in_collision(robot.default_q)
    assert scene.distance(robot.default_q) > 0


def test_names_are_unique_and_removal_needs_a_known_name() -> None:
    scene = Scene(models.ur5())
    scene.add(Sphere(0.1), _at(1, 1, 1), name="a")
    with pytest.raises(InvalidScene, match="already used"):
        scene.add(Sphere(0.1), _at(2, 1, 1), name="a")
    with pytest.raises(InvalidScene, match="already used"):
        scene.add(Sphere(0.1), _at(2, 1, 1), name="link3")
    with pytest.raises(InvalidScene, match="no obstacle named 'b'"):
        scene.remove("b")
    with pytest.raises(InvalidScene, match="no attached object named 'b'"):
        scene.detach("b")
    with pytest.raises(InvalidArgument, match="name must be a non-empty string"):
        scene.add(Sphere(0.1), _at(2, 1, 1), name="")


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Sphere(-1.0), "Sphere.radius must be a finite number > 0"),
        (lambda: Sphere(float("nan")), "Sphere.radius"),
        (lambda: Box((1.0, 0.0, 1.0)), "Box.size must be 3 positive numbers"),
        (lambda: Box((1.0, 1.0)), "Box.size"),
        (lambda: Capsule(0.1, -1.0), "Capsule.length must be a finite number >= 0"),
        (lambda: Sphere("big"), "Sphere.radius must be a positive number"),
    ],
)
def test_bad_shapes_raise_named_errors(make, match) -> None:
    with pytest.raises(ArmtrackError, match=match):
        make()


def test_bad_pose_and_shape_arguments() -> None:
    scene = Scene(models.ur5())
    with pytest.raises(InvalidArgument, match="pose must be a rigid transform"):
        scene.add(Sphere(0.1), np.ones((4, 4)), name="x")
    with pytest.raises(InvalidArgument, match="shape must be a Box, Sphere"):
        scene.add("sphere", np.eye(4), name="x")
    with pytest.raises(InvalidArgument, match="q must be a vector of length 6"):
        scene.in_collision(np.zeros(5))


def test_pickle_and_threads_give_the_same_answers() -> None:
    from concurrent.futures import ThreadPoolExecutor

    robot = models.ur5()
    scene = Scene(robot)
    scene.add(Box((0.3, 0.3, 0.3)), _at(0.4, 0.2, 0.3), name="box")
    rng = np.random.default_rng(3)
    Q = [robot.random_q(rng) for _ in range(64)]
    serial = [scene.distance(q) for q in Q]
    with ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(scene.distance, Q))
    assert threaded == serial
    copy = pickle.loads(pickle.dumps(scene))
    assert [copy.distance(q) for q in Q] == serial
    assert [o.name for o in copy.obstacles] == ["box"]
