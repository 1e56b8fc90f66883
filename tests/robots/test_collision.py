"""Collision geometry: coal distances vs closed forms, DH capsules, URDF geometry."""

from __future__ import annotations

import os

import numpy as np
import pytest
from erd import robot_file, share_dir
from scipy.optimize import minimize_scalar

from robots import (
    ArmtrackError,
    Box,
    Capsule,
    DHLink,
    Scene,
    Sphere,
    from_dh,
    from_urdf,
    models,
)
from robots.collision import TOUCH_TOLERANCE, robot_geometry
from robots.errors import InvalidDHTable

DIST_TOL = 1e-9  # analytic pairs (sphere-sphere, capsule-sphere) in coal
GJK_TOL = 1e-5  # pairs coal solves with GJK/EPA (capsule-box), tolerance 1e-6
SHARE = share_dir()
UR5_URDF = robot_file("ur_description/urdf/ur5_robot.urdf")


def _at(p, R=None) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    if R is not None:
        T[:3, :3] = R
    return T


def _bare_arm():
    """A 2R arm with no collision geometry of its own (radius 0)."""
    links = [
        DHLink(0.5, 0.0, 0.0, 0.0, radius=0.0),
        DHLink(0.4, 0.0, 0.0, 0.0, radius=0.0),
    ]
    return from_dh(links, name="bare")


def _random_rotation(rng) -> np.ndarray:
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q @ np.diag(np.sign(np.diag(R)))
    return Q if np.linalg.det(Q) > 0 else -Q


def test_sphere_sphere_distance_is_the_closed_form() -> None:
    rng = np.random.default_rng(1)
    robot = _bare_arm()
    for _ in range(50):
        q = rng.uniform(-3, 3, 2)
        r1, r2 = rng.uniform(0.01, 0.3, 2)
        c1_tool = rng.uniform(-0.2, 0.2, 3)
        c2 = rng.uniform(-1.0, 1.0, 3)
        scene = Scene(robot)
        scene.attach(Sphere(r1), _at(c1_tool), name="held")
        scene.add(Sphere(r2), _at(c2), name="ball")
        c1 = (robot.fk(q) @ np.append(c1_tool, 1.0))[:3]
        expected = np.linalg.norm(c1 - c2) - r1 - r2  # negative when they overlap
        np.testing.assert_allclose(scene.distance(q), expected, atol=DIST_TOL)
        assert scene.in_collision(q) == (expected < 0)
        rep = scene.distance_report(q)
        assert rep.pair == ("held", "ball")
        # witness points lie on the two spheres
        np.testing.assert_allclose(np.linalg.norm(rep.points[0] - c1), r1, atol=1e-7)
        np.testing.assert_allclose(np.linalg.norm(rep.points[1] - c2), r2, atol=1e-7)


def _point_box(p: np.ndarray, half: np.ndarray) -> float:
    """Distance from a point (box frame) to an axis-aligned box, 0 inside."""
    return float(np.linalg.norm(np.maximum(np.abs(p) - half, 0.0)))


def test_capsule_box_distance_matches_the_segment_box_minimum() -> None:
    rng = np.random.default_rng(2)
    robot = _bare_arm()
    q = np.array([0.3, -0.4])
    T_tool = robot.fk(q)
    checked = 0
    for _ in range(60):
        radius, length = rng.uniform(0.01, 0.1), rng.uniform(0.05, 0.5)
        size = rng.uniform(0.05, 0.6, 3)
        P_cap = _at(rng.uniform(-0.3, 0.3, 3), _random_rotation(rng))
        T_box = _at(T_tool[:3, 3] + rng.uniform(-0.8, 0.8, 3), _random_rotation(rng))
        scene = Scene(robot)
        scene.attach(Capsule(radius, length), P_cap, name="held")
        scene.add(Box(tuple(size)), T_box, name="box")
        W = np.linalg.inv(T_box) @ T_tool @ P_cap  # capsule frame in box frame
        a = W[:3, 3] - 0.5 * length * W[:3, 2]
        b = W[:3, 3] + 0.5 * length * W[:3, 2]
        res = minimize_scalar(
            lambda t, a=a, b=b, size=size: _point_box(a + t * (b - a), size / 2),
            bounds=(0, 1),
            method="bounded",
            options={"xatol": 1e-12},
        )
        seg = min(res.fun, _point_box(a, size / 2), _point_box(b, size / 2))
        if seg <= 1e-6:
            continue  # the axis enters the box: the depth is not this closed form
        checked += 1
        np.testing.assert_allclose(scene.distance(q), seg - radius, atol=GJK_TOL)
    assert checked >= 30


def _point_segment(p, a, b) -> float:
    ab = b - a
    t = np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0) if ab @ ab > 0 else 0.0
    return float(np.linalg.norm(p - (a + t * ab)))


def _ur5_segments(robot, q):
    """Moving segments of the UR5 DH capsules from fk_all (standard DH)."""
    F = np.concatenate([robot.base[None], robot.fk_all(q)])
    out = []
    for i, L in enumerate(robot.links, start=1):
        o_prev, z_prev = F[i - 1][:3, 3], F[i - 1][:3, 2]
        bend = o_prev + L.d * z_prev
        if i > 1 and L.d:
            out.append((o_prev, bend, L.radius))  # d segment (joint 1's is fixed)
        if L.a:
            out.append((bend, F[i][:3, 3], L.radius))
        if not L.a and not (i > 1 and L.d):
            out.append((F[i][:3, 3], F[i][:3, 3], L.radius))  # joint housing
    return out


def test_dh_capsules_distance_to_a_sphere_is_the_point_segment_distance() -> None:
    import itertools

    robot = models.ur5().copy()
    # no self-collision pairs, so the smallest distance is the ball's
    names = set(robot_geometry(robot).body_names)
    robot.disabled_collision_pairs = list(itertools.combinations(names, 2))
    assert robot_geometry(robot).self_pairs == ()
    rng = np.random.default_rng(3)
    for _ in range(60):
        q = robot.random_q(rng)
        c, r = rng.uniform(-0.8, 0.8, 3), rng.uniform(0.02, 0.1)
        scene = Scene(robot)
        scene.add(Sphere(r), _at(c), name="ball")
        expected = (
            min(_point_segment(c, a, b) - rad for a, b, rad in _ur5_segments(robot, q))
            - r
        )
        rep = scene.distance_report(q)
        assert rep.pair[1] == "ball"
        np.testing.assert_allclose(rep.distance, expected, atol=DIST_TOL)


@pytest.mark.parametrize(
    "name",
    [
        "ur5",
        "panda",
        "puma560",
        "elbow_6dof",
        "planar_2r",
        "planar_3r",
        "cartesian_ppp",
    ],
)
def test_every_dh_catalog_robot_has_capsules_and_clean_self_pairs(name) -> None:
    robot = models.CATALOG[name]()
    geo = robot_geometry(robot)
    assert geo.source == "dh"
    objs = geo.model.geometryObjects
    moving = {g.parentJoint for g in objs if g.parentJoint}
    assert moving == set(range(1, robot.n + 1))  # every link carries geometry
    parents = robot.model.parents
    scene = Scene(robot)
    for i, j in geo.self_pairs:
        ji, jj = objs[i].parentJoint, objs[j].parentJoint
        assert ji != jj and parents[ji] != jj and parents[jj] != ji
    # no checked pair touches at the home configuration
    assert scene.distance(robot.default_q) > TOUCH_TOLERANCE
    assert not scene.in_collision(robot.default_q)


def test_catalog_radii_come_from_the_real_arms() -> None:
    assert [L.radius for L in models.ur5().links] == [
        0.06,
        0.054,
        0.06,
        0.04,
        0.04,
        0.0375,
    ]
    assert [L.radius for L in models.panda().links][:5] == [0.06] * 5
    assert max(L.radius for L in models.puma560().links) == 0.10


def test_dh_radius_is_validated_and_zero_means_no_geometry() -> None:
    with pytest.raises(InvalidDHTable, match="DHLink.radius must be >= 0"):
        DHLink(0.1, 0, 0, 0, radius=-0.01)
    with pytest.raises(InvalidDHTable, match="DHLink.radius"):
        DHLink(0.1, 0, 0, 0, radius=float("nan"))
    assert DHLink(0.1, 0, 0, 0).radius == 0.05
    assert robot_geometry(_bare_arm()).model.ngeoms == 0


def test_folding_the_arm_onto_itself_is_a_named_self_collision() -> None:
    robot = models.ur5()
    scene = Scene(robot)
    rng = np.random.default_rng(4)
    bodies = set(scene.geometry.body_names)
    found = 0
    for _ in range(400):
        q = robot.random_q(rng)
        pairs = scene.collisions(q)
        if pairs:
            found += 1
            assert all(a in bodies and b in bodies for a, b in pairs)
            assert scene.in_collision(q) and scene.distance(q) <= 0
        else:
            assert not scene.in_collision(q)
    assert found > 0


@pytest.fixture(scope="module")
def ur5_urdf():
    return from_urdf(UR5_URDF, package_dirs=[SHARE])


def test_urdf_robot_uses_its_collision_meshes_as_convex_hulls(ur5_urdf) -> None:
    import coal
    import pinocchio as pin

    geo = robot_geometry(ur5_urdf)
    assert geo.source == "urdf"
    assert "upper_arm_link" in geo.body_names and "base_link" in geo.body_names
    hulls = geo.model
    assert (
        sum(isinstance(g.geometry, coal.ConvexBase) for g in hulls.geometryObjects) == 7
    )
    meshes = pin.buildGeomFromUrdf(
        ur5_urdf.model, UR5_URDF, pin.GeometryType.COLLISION, package_dirs=[SHARE]
    )
    assert isinstance(meshes.geometryObjects[2].geometry, coal.BVHModelBase)
    # the hull contains the mesh: its distance never exceeds the mesh's
    rng = np.random.default_rng(5)
    ball, M_ball = coal.Sphere(0.05), pin.SE3(np.eye(3), np.array([0.4, 0.1, 0.3]))
    data = ur5_urdf.model.createData()
    gd_h, gd_m = pin.GeometryData(hulls), pin.GeometryData(meshes)
    below = 0
    for _ in range(20):
        q = ur5_urdf.random_q(rng)
        pin.updateGeometryPlacements(ur5_urdf.model, data, hulls, gd_h, q)
        pin.updateGeometryPlacements(ur5_urdf.model, data, meshes, gd_m, q)
        for k in range(7):
            req, res = coal.DistanceRequest(), coal.DistanceResult()
            d_h = coal.distance(
                hulls.geometryObjects[k].geometry, gd_h.oMg[k], ball, M_ball, req, res
            )
            res = coal.DistanceResult()
            d_m = coal.distance(
                meshes.geometryObjects[k].geometry, gd_m.oMg[k], ball, M_ball, req, res
            )
            assert d_h <= d_m + 1e-6
            below += d_h < d_m - 1e-4
    assert below > 0  # the hull is not the mesh itself


def test_srdf_disabled_pairs_and_adjacent_pairs_are_not_checked(ur5_urdf) -> None:
    geo = robot_geometry(ur5_urdf)
    names = geo.body_names
    pairs = {frozenset((names[i], names[j])) for i, j in geo.self_pairs}
    assert frozenset(("base_link", "upper_arm_link")) in pairs
    assert frozenset(("upper_arm_link", "forearm_link")) not in pairs  # adjacent
    srdf = robot_file("ur_description/srdf/ur5.srdf")
    with_srdf = from_urdf(UR5_URDF, package_dirs=[SHARE], srdf=srdf)
    disabled = {frozenset(p) for p in with_srdf.disabled_collision_pairs}
    assert frozenset(("wrist_1_link", "wrist_3_link")) in disabled
    geo2 = robot_geometry(with_srdf)
    pairs2 = {
        frozenset((geo2.body_names[i], geo2.body_names[j])) for i, j in geo2.self_pairs
    }
    assert pairs2 == pairs - disabled
    assert pairs2 < pairs


def test_pairs_touching_at_the_home_configuration_are_not_checked() -> None:
    # a 3R arm folded so that links 1 and 3 overlap at default_q
    links = [DHLink(0.5, 0.0, 0.0, 0.0, radius=0.05) for _ in range(3)]
    folded = from_dh(links, default_q=np.array([0.0, np.pi - 0.1, np.pi - 0.1]))
    straight = from_dh(links, default_q=np.zeros(3))
    assert len(robot_geometry(straight).self_pairs) == 1  # links 1 and 3
    assert robot_geometry(folded).self_pairs == ()
    assert Scene(straight).in_collision(folded.default_q)


def test_cylinder_and_mesh_obstacles() -> None:
    from robots import Cylinder, Mesh

    robot = _bare_arm()
    q = np.array([0.2, 0.5])
    T_tool = robot.fk(q)
    scene = Scene(robot)
    scene.attach(Sphere(0.05), name="held")
    # sphere on the cylinder's axis, beyond its flat end: |z| - length/2 - r
    scene.add(Cylinder(0.1, 0.4), T_tool @ _at((0.0, 0.0, 0.5)), name="post")
    np.testing.assert_allclose(scene.distance(q), 0.5 - 0.2 - 0.05, atol=GJK_TOL)
    stl = os.path.join(
        SHARE,
        "example-robot-data",
        "robots",
        "ur_description",
        "meshes",
        "ur5",
        "collision",
        "forearm.stl",
    )
    mesh = Mesh(stl, scale=1.0)
    assert mesh.scale == (1.0, 1.0, 1.0)
    scene.remove("post")
    scene.add(mesh, T_tool @ _at((0.0, 0.0, 1.0)), name="mesh")
    d = scene.distance(q)
    assert 0.3 < d < 1.0  # the forearm mesh is about 0.5 m long
    with pytest.raises(ArmtrackError, match="Mesh.scale"):
        Mesh(stl, scale=(1.0, -1.0, 1.0))
    with pytest.raises(ArmtrackError, match="Mesh.path: no mesh file"):
        Mesh("/nonexistent.stl")
