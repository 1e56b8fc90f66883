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
        (lambda: Sphere(-1.0), "Sphere.radius must be > 0"),
        (lambda: Sphere(float("nan")), "Sphere.radius"),
        (lambda: Box((1.0, 0.0, 1.0)), "Box.size must be 3 positive numbers"),
        (lambda: Box((1.0, 1.0)), "Box.size"),
        (lambda: Capsule(0.1, -1.0), "Capsule.length must be >= 0"),
        (lambda: Sphere("big"), "Sphere.radius must be a real number"),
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


def test_in_collision_agrees_with_every_pair_tested_exactly() -> None:
    # the broad phase may only skip pairs that cannot touch: the answer is the
    # one of coal's exact test of every checked pair (Scene.collisions)
    scene = Scene(models.ur5())
    scene.add(Box((2.0, 2.0, 0.05)), _at(0, 0, -0.025), name="table")
    scene.add(Box((0.01, 0.6, 0.5)), _at(0.45, 0.0, 0.25), name="wall")
    scene.add(Sphere(0.08), _at(-0.35, -0.1, 0.5), name="ball")
    scene.attach(Capsule(0.02, 0.1), _at(0, 0, 0.08), name="part")
    rng = np.random.default_rng(3)
    hits = 0
    for _ in range(300):
        q = scene.base_robot.random_q(rng)
        pairs = scene.collisions(q)  # every pair, exactly (no broad phase)
        assert scene.in_collision(q) == bool(pairs)
        hits += bool(pairs)
    assert 30 < hits < 270  # both answers were exercised


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _com_jacobian(robot, q, T_obj, com):
    """Linear Jacobian of the payload COM and the angular Jacobian (world)."""
    J = robot.jacobian(q)
    T = robot.fk(q) @ T_obj
    p = (T @ np.append(com, 1.0))[:3]
    return J[:3] - _skew(p - robot.fk(q)[:3, 3]) @ J[3:], J[3:], T[:3, :3]


def test_payload_changes_inverse_dynamics_by_exactly_the_point_mass_term() -> None:
    robot = models.ur5()
    reference = models.ur5()
    scene = Scene(robot)
    T_obj, com, m = _at(0.02, -0.01, 0.12), np.array([0.01, 0.02, -0.03]), 2.5
    scene.attach(Box((0.05, 0.05, 0.1)), T_obj, name="part", mass=m, com=com)
    loaded = scene.robot
    assert loaded is not robot
    rng = np.random.default_rng(7)
    g = robot.gravity_vector
    h = 1e-6
    for _ in range(10):
        q, qd, qdd = robot.random_q(rng), rng.normal(size=6), rng.normal(size=6)
        Jc, _, _ = _com_jacobian(robot, q, T_obj, com)
        dJ = (
            _com_jacobian(robot, q + h * qd, T_obj, com)[0]
            - _com_jacobian(robot, q - h * qd, T_obj, com)[0]
        ) / (2 * h)
        a_c = Jc @ qdd + dJ @ qd
        expected = Jc.T @ (m * (a_c - g))
        delta = loaded.inverse_dynamics(q, qd, qdd) - robot.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(delta, expected, atol=1e-6)
        # the robot passed in is untouched
        np.testing.assert_array_equal(
            robot.inverse_dynamics(q, qd, qdd), reference.inverse_dynamics(q, qd, qdd)
        )
    scene.detach("part")
    assert scene.robot is robot


def test_payload_rotational_inertia_enters_through_the_angular_jacobian() -> None:
    robot = models.panda()
    scene = Scene(robot)
    T_obj = _at(0.0, 0.03, 0.05)
    T_obj[:3, :3] = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    com, m = np.array([0.0, 0.0, 0.02]), 1.2
    inertia = np.array([[0.02, 0.001, 0.0], [0.001, 0.03, 0.002], [0.0, 0.002, 0.01]])
    scene.attach(Sphere(0.04), T_obj, name="part", mass=m, com=com, inertia=inertia)
    rng = np.random.default_rng(8)
    zero = np.zeros(7)
    for _ in range(10):
        q, qdd = robot.random_q(rng), rng.normal(size=7)
        Jc, Jw, R = _com_jacobian(robot, q, T_obj, com)
        # at rest (qd = 0): no velocity-product terms
        expected = Jc.T @ (m * (Jc @ qdd - robot.gravity_vector)) + Jw.T @ (
            R @ inertia @ R.T @ (Jw @ qdd)
        )
        delta = scene.robot.inverse_dynamics(q, zero, qdd) - robot.inverse_dynamics(
            q, zero, qdd
        )
        np.testing.assert_allclose(delta, expected, atol=1e-9)


def test_attached_object_collides_with_the_world_not_with_the_tool_link() -> None:
    robot = models.ur5()
    scene = Scene(robot)
    q = robot.default_q
    # a part that overlaps the flange (link6) and reaches toward link5
    scene.attach(Box((0.06, 0.06, 0.06)), _at(0, 0, 0.0), name="part")
    assert all(
        "part" not in pair or "link6" not in pair for pair in scene.collisions(q)
    )
    T_tool = robot.fk(q)
    scene.add(Sphere(0.02), T_tool @ _at(0.0, 0.0, 0.04), name="ball")
    assert ("part", "ball") in scene.collisions(q)
    assert "part" in {n for pair in scene.collisions(q) for n in pair}


def test_touch_links_are_not_checked_against_the_held_object() -> None:
    robot = models.ur5()
    q = robot.default_q
    scene = Scene(robot)
    # a long rod held at the flange, reaching back through link5's capsule
    scene.attach(Capsule(0.02, 0.3), _at(0, 0, 0), name="rod")
    touching = [p for p in scene.collisions(q) if "rod" in p]
    assert touching, "the rod should touch a robot link"
    other = {a if b == "rod" else b for a, b in touching}
    scene.detach("rod")
    scene.attach(Capsule(0.02, 0.3), _at(0, 0, 0), name="rod", touch_links=other)
    assert not [p for p in scene.collisions(q) if "rod" in p]
    with pytest.raises(InvalidArgument, match="touch_links: unknown robot bodies"):
        scene.attach(Sphere(0.01), name="x", touch_links=["hand"])


def test_bad_payload_arguments_are_named() -> None:
    scene = Scene(models.ur5())
    with pytest.raises(InvalidArgument, match="mass must be >= 0"):
        scene.attach(Sphere(0.01), name="x", mass=-1.0)
    with pytest.raises(InvalidArgument, match="com must be a vector of length 3"):
        scene.attach(Sphere(0.01), name="x", com=(0, 0))
    with pytest.raises(InvalidArgument, match="inertia must be a symmetric positive"):
        scene.attach(Sphere(0.01), name="x", inertia=-np.eye(3))
    with pytest.raises(InvalidArgument, match="pose_in_tool must be a rigid"):
        scene.attach(Sphere(0.01), 2 * np.eye(4), name="x")


def test_shapes_for_the_viewer_follow_the_dh_frames() -> None:
    robot = models.ur5()
    scene = Scene(robot)
    scene.add(Sphere(0.1), _at(1, 1, 1), name="ball")
    scene.attach(Box((0.01, 0.02, 0.03)), _at(0, 0, 0.05), name="part")
    rng = np.random.default_rng(9)
    q = robot.random_q(rng)
    placed = {p.name: p for p in scene.shapes(q)}
    F = robot.fk_all(q)
    upper = placed["link2/a2"]
    assert upper.kind == "robot" and upper.body == "link2"
    assert isinstance(upper.shape, Capsule) and upper.shape.radius == 0.054
    np.testing.assert_allclose(upper.shape.length, 0.425, atol=1e-12)
    np.testing.assert_allclose(
        upper.pose[:3, 3], (F[0][:3, 3] + F[1][:3, 3]) / 2, atol=1e-12
    )
    axis = F[1][:3, 3] - F[0][:3, 3]
    np.testing.assert_allclose(abs(upper.pose[:3, 2] @ axis), 0.425, atol=1e-12)
    np.testing.assert_allclose(
        placed["part"].pose, robot.fk(q) @ _at(0, 0, 0.05), atol=1e-12
    )
    assert placed["ball"].kind == "obstacle" and placed["part"].kind == "attached"


def test_scene_files_round_trip(tmp_path) -> None:
    robot = models.ur5()
    scene = Scene(robot)
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    T = _at(0.4, 0.1, 0.2)
    T[:3, :3] = R
    scene.add(Box((0.3, 0.2, 0.1)), T, name="box")
    scene.add(Capsule(0.05, 0.4), _at(-0.3, 0.3, 0.3), name="pole")
    scene.attach(
        Sphere(0.03),
        _at(0, 0, 0.05),
        name="part",
        mass=0.5,
        com=(0, 0, 0.01),
        inertia=np.diag([1e-4, 2e-4, 3e-4]),
    )
    path = scene.to_file(tmp_path / "cell.yaml")
    again = Scene.from_file(path)  # the file names the robot
    assert [o.name for o in again.obstacles] == ["box", "pole"]
    assert again.obstacles[0].shape == Box((0.3, 0.2, 0.1))
    np.testing.assert_array_equal(again.obstacles[0].pose, T)
    assert again.attached[0].mass == 0.5
    rng = np.random.default_rng(10)
    for _ in range(10):
        q = robot.random_q(rng)
        assert again.distance(q) == scene.distance(q)
    same_robot = Scene.from_file(path, robot)
    assert same_robot.base_robot is robot


def test_scene_file_with_xyz_rpy_poses(tmp_path) -> None:
    import pinocchio as pin

    (tmp_path / "s.yaml").write_text(
        "robot: ur5\nobstacles:\n"
        "  - {name: b, shape: box, size: [0.1, 0.2, 0.3], xyz: [0.5, 0, 0.1],"
        " rpy: [0.1, 0.2, 0.3]}\n"
    )
    scene = Scene.from_file(tmp_path / "s.yaml")
    T = scene.obstacles[0].pose
    np.testing.assert_allclose(T[:3, 3], [0.5, 0, 0.1])
    np.testing.assert_allclose(T[:3, :3], pin.rpy.rpyToMatrix(0.1, 0.2, 0.3))


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("robot: ur5\nobstacle: []\n", r"unknown key\(s\) \['obstacle'\]"),
        (
            "robot: ur5\nobstacles:\n  - {name: a, shape: cone, radius: 1}\n",
            r"obstacles\[0\].shape: must be one of",
        ),
        (
            "robot: ur5\nobstacles:\n  - {name: a, shape: sphere, radius: -1}\n",
            r"obstacles\[0\].radius: Sphere.radius must be > 0",
        ),
        (
            "robot: ur5\nobstacles:\n  - {name: a, shape: sphere, size: [1, 1, 1]}\n",
            r"obstacles\[0\]: unknown field\(s\) \['size'\] for a sphere",
        ),
        (
            "robot: ur5\nobstacles:\n  - {name: a, shape: box}\n",
            r"obstacles\[0\]: missing field\(s\) \['size'\]",
        ),
        (
            "robot: ur5\nobstacles:\n  - {name: a, shape: sphere, radius: 1,"
            " xyz: [1, 2]}\n",
            r"obstacles\[0\].xyz: must be 3 finite numbers",
        ),
        (
            "robot: ur5\nobstacles:\n  - {name: a, shape: sphere, radius: 1,"
            " pose: [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}\n",
            r"obstacles\[0\].pose: pose must be a rigid transform",
        ),
        (
            "robot: ur5\nobstacles:\n  - {shape: sphere, radius: 1}\n",
            r"obstacles\[0\].name: must be a non-empty string",
        ),
        (
            "robot: ur5\nobstacles:\n  - {name: a, shape: sphere, radius: 1}\n"
            "  - {name: a, shape: sphere, radius: 2}\n",
            r"obstacles\[1\].name: name 'a' is already used",
        ),
        (
            "robot: ur5\nattached:\n  - {name: p, shape: sphere, radius: 0.1,"
            " mass: -2}\n",
            r"attached\[0\].mass: mass must be >= 0",
        ),
        ("obstacles: []\n", "no robot given and the file has no 'robot' entry"),
        ("robot: nosuch\n", r"\.robot: robot 'nosuch' is neither a catalog name"),
        ("robot: [ur5\n", "not valid YAML"),
        ("- 1\n- 2\n", "top level must be a mapping"),
        (
            "robot: ur5\nobstacles:\n  - {name: m, shape: mesh, path: none.stl}\n",
            r"obstacles\[0\].path: Mesh.path: no mesh file",
        ),
    ],
)
def test_bad_scene_files_name_the_entry_and_field(tmp_path, text, match) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(InvalidScene, match=match):
        Scene.from_file(path)


def test_scene_files_are_bounded_in_size(tmp_path) -> None:
    from robots.scene_io import MAX_FILE_BYTES

    path = tmp_path / "huge.yaml"
    path.write_text("# " + "x" * MAX_FILE_BYTES + "\nrobot: ur5\n")
    with pytest.raises(InvalidScene, match="scene files are limited to"):
        Scene.from_file(path)
    with pytest.raises(InvalidScene, match="no such scene file"):
        Scene.from_file(tmp_path / "missing.yaml")


def test_a_scene_needs_a_serial_robot() -> None:
    with pytest.raises(InvalidArgument, match="robot must be a robots.Robot"):
        Scene(models.five_bar())
    with pytest.raises(InvalidArgument, match="robot must be a robots.Robot"):
        Scene("ur5")
