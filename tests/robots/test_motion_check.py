"""The certified motion check against dense sampling and the geometry's motion."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from erd import robot_file, share_dir
from hypothesis import given, settings
from hypothesis import strategies as st

from robots import ArmtrackError, DHLink, Scene, from_dh, from_urdf, models
from robots.distance import REPORT_TOL
from robots.motion_check import DISTANCE_FLOOR, geometry_radii, pair_radii
from robots.shapes import Box, Capsule, Sphere, support_points

RESOLUTION = 1e-4  # dense re-check: no point moves more than 0.1 mm per sample
BOUND_RTOL = 1e-9
SHARE = share_dir()
UR5_URDF = robot_file("ur_description/urdf/ur5_robot.urdf")


def _at(x, y, z, R=None) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    if R is not None:
        T[:3, :3] = R
    return T


def _workcell(robot) -> Scene:
    """Table, a 1 cm thin wall and a box around the robot."""
    scene = Scene(robot)
    scene.add(Box((2.0, 2.0, 0.05)), _at(0, 0, -0.025), name="table")
    scene.add(Box((0.01, 0.6, 0.5)), _at(0.45, 0.0, 0.25), name="wall")
    scene.add(Box((0.15, 0.15, 0.3)), _at(-0.2, 0.45, 0.15), name="box")
    scene.add(Box((0.6, 0.01, 0.4)), _at(0.0, -0.4, 0.2), name="panel")
    scene.add(Sphere(0.08), _at(-0.35, -0.1, 0.5), name="ball")
    return scene


def _free_q(scene, rng, near=0.05, n_max=20000):
    """A free configuration within ``near`` of an obstacle (when it has any)."""
    robot = scene.base_robot
    obstacles = {o.name for o in scene.obstacles}
    for _ in range(n_max):
        q = robot.random_q(rng)
        if scene.in_collision(q):
            continue
        if not obstacles:
            return q
        near_obstacle = min(
            r.distance for r in scene.distances(q) if r.pair[1] in obstacles
        )
        if near_obstacle < near:
            return q
    raise AssertionError("no free configuration near an obstacle found")


def _densely_free(scene, q_a, q_b) -> bool:
    """In-collision test every RESOLUTION of point motion (the oracle)."""
    n = max(2, math.ceil(scene.displacement_bound(q_b - q_a, q_a) / RESOLUTION) + 1)
    for s in np.linspace(0.0, 1.0, n):
        if scene.in_collision(q_a + s * (q_b - q_a)):
            return False
    return True


def _segments(scene, rng, count, scale):
    for _ in range(count):
        q_a = _free_q(scene, rng)
        step = rng.normal(size=q_a.shape)
        q_b = q_a + step / np.linalg.norm(step) * rng.uniform(0.1, scale)
        yield q_a, q_b


@pytest.mark.parametrize(("name", "seed"), [("ur5", 11), ("panda", 12)])
def test_check_motion_never_says_free_where_dense_sampling_collides(name, seed):
    scene = _workcell(models.CATALOG[name]())
    rng = np.random.default_rng(seed)
    free = blocked = 0
    for q_a, q_b in _segments(scene, rng, 30, 1.2):
        if scene.check_motion(q_a, q_b):
            free += 1
            assert _densely_free(scene, q_a, q_b), (q_a, q_b)
        else:
            blocked += 1
    assert free >= 5 and blocked >= 5  # both outcomes were exercised


def test_check_motion_catches_the_thin_wall_that_coarse_sampling_misses():
    # a 1 m arm holding a 5 mm finger sweeps past a 1 cm wall that sits between
    # two 0.05 rad samples (the finger moves 5 cm per sample)
    arm = from_dh([DHLink(1.0, 0.0, 0.0, 0.0, radius=0.0)], name="arm1")
    scene = Scene(arm)
    scene.attach(Box((0.1, 0.005, 0.02)), name="finger")
    theta = 0.025
    R = np.array(
        [
            [math.cos(theta), -math.sin(theta), 0.0],
            [math.sin(theta), math.cos(theta), 0.0],
            [0.0, 0.0, 1.0],
        ]
    )
    scene.add(Box((0.2, 0.01, 0.1)), _at(*(R @ [1.0, 0.0, 0.0]), R), name="wall")
    q_a, q_b = np.array([-0.5]), np.array([0.5])
    coarse = np.linspace(q_a, q_b, 21)  # every 0.05 rad
    assert not any(scene.in_collision(q) for q in coarse)
    assert not _densely_free(scene, q_a, q_b)
    assert not scene.check_motion(q_a, q_b)
    rep = scene.certify_path(np.stack([q_a, q_b]))
    assert abs(q_a[0] + rep.s * (q_b - q_a)[0] - theta) < 0.02  # stopped at the wall
    assert scene.check_motion(q_a, np.array([0.0]))  # the part before the wall


@pytest.fixture(scope="module")
def urdf_scene():
    robot = from_urdf(UR5_URDF, package_dirs=[SHARE])
    scene = _workcell(robot)
    scene.attach(Capsule(0.02, 0.1), _at(0, 0, 0.08), name="part", mass=0.3)
    return scene


def test_certified_check_is_sound_on_urdf_meshes_with_a_held_part(urdf_scene):
    rng = np.random.default_rng(13)
    free = 0
    for q_a, q_b in _segments(urdf_scene, rng, 25, 0.6):
        if urdf_scene.check_motion(q_a, q_b):
            free += 1
            assert _densely_free(urdf_scene, q_a, q_b)
    assert free >= 3


def _local_points(geom, rng) -> np.ndarray:
    """Points of a coal geometry: its support points and its rounded surface."""
    pts, rho = support_points(geom)
    if rho > 0:
        u = rng.normal(size=(16, 3))
        u *= rho / np.linalg.norm(u, axis=1, keepdims=True)
        pts = (pts[:, None, :] + u[None]).reshape(-1, 3)
    return pts


def _check_bound(scene, rng, n_trials=10, n_steps=300):
    robot = scene.base_robot
    gm = scene.geometry.model.copy()
    for a in scene.attached:  # the held objects move with the tool too
        from robots.shapes import coal_geometry

        frame = robot.model.frames[robot.tool_frame_id]
        placement = frame.placement * pin.SE3(a.pose_in_tool)
        gm.addGeometryObject(
            pin.GeometryObject(
                a.name, frame.parentJoint, placement, coal_geometry(a.shape)
            )
        )
    gd, data = pin.GeometryData(gm), robot.model.createData()
    objs = [g for g in gm.geometryObjects if g.parentJoint]
    local = [_local_points(g.geometry, rng) for g in objs]
    for _ in range(n_trials):
        q_a = robot.random_q(rng)
        dq = rng.normal(size=robot.n) * rng.uniform(0.05, 1.0)
        bound = scene.displacement_bound(dq, q_a)
        length = None
        for s in np.linspace(0.0, 1.0, n_steps):
            pin.updateGeometryPlacements(robot.model, data, gm, gd, q_a + s * dq)
            world = [
                (gd.oMg[gm.getGeometryId(g.name)].rotation @ P.T).T
                + gd.oMg[gm.getGeometryId(g.name)].translation
                for g, P in zip(objs, local, strict=True)
            ]
            now = np.concatenate(world)
            if length is None:
                length, prev = np.zeros(len(now)), now
            length += np.linalg.norm(now - prev, axis=1)
            prev = now
        assert length.max() <= bound * (1 + BOUND_RTOL)
        assert length.max() >= 0.05 * bound  # the bound is not vacuous


@pytest.mark.parametrize(
    "name", ["ur5", "panda", "puma560", "cartesian_ppp", "planar_3r"]
)
def test_displacement_bound_holds_for_every_point_of_the_geometry(name):
    robot = models.CATALOG[name]()
    scene = Scene(robot)
    scene.attach(Box((0.05, 0.08, 0.12)), _at(0.03, 0, 0.1), name="part")
    _check_bound(scene, np.random.default_rng(14))


def test_displacement_bound_holds_on_urdf_hulls(urdf_scene):
    _check_bound(urdf_scene, np.random.default_rng(15), n_trials=5)


def test_pair_distances_change_no_faster_than_their_pair_bound():
    robot = models.ur5()
    geo = Scene(robot).geometry
    gm = geo.model.copy()
    for i, j in geo.self_pairs:
        gm.addCollisionPair(pin.CollisionPair(i, j))
    gd, data = pin.GeometryData(gm), robot.model.createData()
    pieces = [(g.parentJoint, g.placement, g.geometry) for g in gm.geometryObjects]
    joints = [g.parentJoint for g in gm.geometryObjects]
    R = geometry_radii(robot.model, pieces, np.zeros(robot.n))
    M = pair_radii(robot.model, joints, R, geo.self_pairs)
    rng = np.random.default_rng(16)
    for _ in range(10):
        q_a, dq = robot.random_q(rng), rng.normal(size=robot.n) * 0.5
        B = M @ np.abs(dq)
        s = np.linspace(0.0, 1.0, 200)
        D = []
        for si in s:
            pin.computeDistances(robot.model, data, gm, gd, q_a + si * dq)
            D.append([r.min_distance for r in gd.distanceResults])
        rate = np.abs(np.diff(np.array(D), axis=0)) / np.diff(s)[:, None]
        assert (rate <= B * (1 + 1e-6) + 1e-6).all()
    # the wrist pairs do not depend on the shoulder joints
    names = geo.body_names
    for p, (i, j) in enumerate(geo.self_pairs):
        if {names[i], names[j]} == {"link4", "link6"}:
            assert M[p, :4].tolist() == [0.0] * 4 and M[p, 4:].min() > 0


def test_broad_phase_agrees_with_the_all_pairs_reference():
    scene = _workcell(models.ur5())
    rng = np.random.default_rng(17)
    for q_a, q_b in _segments(scene, rng, 30, 1.0):
        fast = scene.certify_path(np.stack([q_a, q_b]))
        ref = scene.certify_path(np.stack([q_a, q_b]), all_pairs=True)
        assert fast.free == ref.free
        assert abs(fast.checks - ref.checks) <= 0.05 * ref.checks + 1


def test_bounding_volume_bounds_never_exceed_the_pair_distances(urdf_scene):
    for scene, seed in ((_workcell(models.ur5()), 20), (urdf_scene, 21)):
        built, data, gdata = scene._state()
        rng = np.random.default_rng(seed)
        for _ in range(20):
            q = scene.base_robot.random_q(rng)
            pin.computeDistances(built.model, data, built.gm, gdata, q)
            exact = np.array([r.min_distance for r in gdata.distanceResults])
            low = built.pairs.lower_bounds(data)
            assert (low <= exact + 1e-9).all()
            # and they are not vacuous: far pairs get a positive bound
            assert (low > 0).sum() >= 0.2 * low.size


def test_a_dense_polyline_is_certified_soundly_with_its_smallest_distance():
    # curved polylines (a sampled spline's chords): the lower bounds carried from
    # vertex to vertex must never certify a clearance that dense sampling refutes
    scene = _workcell(models.ur5())
    rng = np.random.default_rng(19)
    margin, outcomes = 2e-3, set()
    for q_a, q_b in _segments(scene, rng, 12, 1.2):
        bend = 0.5 * (q_a + q_b) + rng.normal(size=q_a.shape) * 0.15
        s = np.linspace(0.0, 1.0, 40)[:, None]
        Q = (1 - s) ** 2 * q_a + 2 * s * (1 - s) * bend + s**2 * q_b
        rep = scene.certify_path(Q, margin=margin)
        ref = scene.certify_path(Q, margin=margin, all_pairs=True)
        outcomes.add(rep.free)
        d_vertex = np.array([scene.distance(q) for q in Q])
        if not rep.free:
            assert not ref.free or d_vertex.min() < 0.01, "refused a clear path"
            continue
        dense = []
        for a, b in zip(Q[:-1], Q[1:], strict=True):
            n = math.ceil(scene.displacement_bound(b - a, a) / 1e-3) + 2
            dense += [scene.distance(a + t * (b - a)) for t in np.linspace(0, 1, n)]
        # every point is within 0.5 mm of point motion of a sample
        assert min(dense) >= margin - 5e-4
        # the smallest distance: that of the vertices to REPORT_TOL (or less, at
        # a point between them), never below the path's (+ the solver tolerance)
        assert min(dense) - REPORT_TOL - 1e-6 <= rep.distance
        assert rep.distance <= d_vertex.min() + REPORT_TOL
    assert outcomes == {True, False}


def _grazing_scene(gap: float):
    """A 1R arm whose tool ball passes `gap` from a fixed ball at q = 0."""
    arm = from_dh([DHLink(0.5, 0.0, 0.0, 0.0, radius=0.0)], name="arm1")
    scene = Scene(arm)
    scene.attach(Sphere(0.05), name="held")
    scene.add(Sphere(0.05), _at(0.5, 0.0, 0.1 + gap), name="ball")
    return scene


def test_refuses_to_certify_below_the_floor_and_terminates():
    tight = _grazing_scene(0.5 * DISTANCE_FLOOR)  # free, but too close to prove
    assert not tight.check_motion(np.array([-0.5]), np.array([0.5]))
    rep = tight.certify_path(np.array([[-0.5], [0.5]]))
    assert not rep.free and rep.distance < DISTANCE_FLOOR and rep.checks < 10**6
    loose = _grazing_scene(1e-3)
    assert loose.check_motion(np.array([-0.5]), np.array([0.5]))
    hit = _grazing_scene(-1e-3)
    rep = hit.certify_path(np.array([[-0.5], [0.5]]))
    assert not rep.free and 0.0 < rep.s < 1.0  # the middle sample found contact


def test_check_path_names_the_first_unsafe_segment():
    scene = _grazing_scene(-1e-3)
    Q = np.array([[-1.0], [-0.5], [0.5], [1.0]])
    rep = scene.certify_path(Q)
    assert not rep.free and rep.segment == 1
    assert not scene.check_path(Q)
    assert scene.check_path(np.array([[-1.0], [-0.5]]))


def test_check_motion_is_the_same_from_many_threads():
    from concurrent.futures import ThreadPoolExecutor

    scene = _workcell(models.ur5())
    rng = np.random.default_rng(18)
    segs = list(_segments(scene, rng, 24, 0.8))
    serial = [scene.check_motion(a, b) for a, b in segs]
    with ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(lambda ab: scene.check_motion(*ab), segs))
    assert threaded == serial


def test_a_margin_certifies_that_clearance_all_along():
    scene = _grazing_scene(0.02)  # the balls pass 2 cm apart at q = 0
    q_a, q_b = np.array([-0.5]), np.array([0.5])
    assert scene.check_motion(q_a, q_b, margin=0.019)
    assert not scene.check_motion(q_a, q_b, margin=0.021)
    rep = scene.certify_path(np.stack([q_a, q_b]), margin=0.021)
    assert abs(rep.s - 0.5) < 0.05  # it stops where the clearance is smallest
    assert scene.check_path(np.stack([q_a, q_b]), margin=0.0)
    with pytest.raises(ArmtrackError, match="margin must be >= 0"):
        scene.check_motion(q_a, q_b, margin=-1.0)


_planar = from_dh(
    [DHLink(0.6, 0.0, 0.0, 0.0, radius=0.02), DHLink(0.5, 0.0, 0.0, 0.0, radius=0.0)],
    name="planar_thin",
)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    q_a=st.lists(st.floats(-3.0, 3.0), min_size=2, max_size=2),
    dq=st.lists(st.floats(-1.5, 1.5), min_size=2, max_size=2),
    wall_angle=st.floats(0.0, 2 * math.pi),
    wall_radius=st.floats(0.3, 1.2),
)
def test_property_no_free_segment_hits_a_thin_wall(q_a, dq, wall_angle, wall_radius):
    # a planar arm with a 5 mm finger and a 1 cm wall placed anywhere in reach
    scene = Scene(_planar)
    scene.attach(Box((0.08, 0.005, 0.02)), name="finger")
    R = np.array(
        [
            [math.cos(wall_angle), -math.sin(wall_angle), 0.0],
            [math.sin(wall_angle), math.cos(wall_angle), 0.0],
            [0.0, 0.0, 1.0],
        ]
    )
    centre = R @ [wall_radius, 0.0, 0.0]
    scene.add(Box((0.3, 0.01, 0.1)), _at(*centre, R), name="wall")
    q_a = np.array(q_a)
    q_b = q_a + np.array(dq)
    if scene.check_motion(q_a, q_b):
        assert _densely_free(scene, q_a, q_b)
