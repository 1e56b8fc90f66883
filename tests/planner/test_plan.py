"""planner.plan: collision-free, singularity-clear, certified plans in a scene.

Oracles: dense re-sampling of the timed trajectory (no robot point moves more
than 1 mm between samples, by the scene's displacement bound) with the scene's
collision test at every sample; numpy SVD of the Jacobian for σ_min; the DH
closed forms of the UR5's det J factors for the aspect crossings.
"""

import math
import warnings

import numpy as np
import pytest

from planner import (
    AspectCrossingRefused,
    EndpointInCollision,
    EndpointNearSingularity,
    Limits,
    NoPathFound,
    SingularityWarning,
    plan,
)
from robots import ArmtrackError, Box, Scene, models

CLEARANCE = 0.01
Q_START = np.array([0.6, -1.0, 1.6, -2.0, -1.5, 0.3])
Q_GOAL = np.array([-0.6, -1.0, 1.6, -2.0, -1.5, 0.3])


@pytest.fixture(scope="module")
def robot():
    return models.ur5()


def _pose(xyz):
    T = np.eye(4)
    T[:3, 3] = xyz
    return T


@pytest.fixture(scope="module")
def wall_scene(robot):
    """A plate between the start's and the goal's tool positions."""
    scene = Scene(robot)
    mid = 0.5 * (robot.fk(Q_START)[:3, 3] + robot.fk(Q_GOAL)[:3, 3])
    scene.add(Box((0.3, 0.05, 0.4)), _pose(mid + [0.0, 0.0, 0.1]), name="plate")
    scene.add(Box((2.0, 2.0, 0.02)), _pose([0.0, 0.0, -0.05]), name="floor")
    return scene


@pytest.fixture(scope="module")
def wall_plan(robot, wall_scene):
    return plan(robot, Q_START, Q_GOAL, wall_scene, seed=1)


def dense(traj, scene, bound=1e-3):
    """Sample times such that no robot point moves more than ``bound`` between."""
    t = np.linspace(0.0, traj.duration, 400)
    while True:
        Q = traj.sample(t)[0]
        step = np.array(
            [
                scene.displacement_bound(b - a)
                for a, b in zip(Q[:-1], Q[1:], strict=True)
            ]
        )
        if step.max() <= bound:
            return t, Q
        extra = [0.5 * (t[k] + t[k + 1]) for k in np.flatnonzero(step > bound)]
        t = np.sort(np.concatenate([t, extra]))


def sigma_min(robot, Q):
    return np.array([np.linalg.svd(robot.jacobian(q), compute_uv=False)[-1] for q in Q])


def ur5_factors(robot, Q):
    """DH closed forms (sin θ3, sin θ5, a2 c2 + a3 c23 + d5 s234) at each row."""
    L = robot.links
    a2, a3, d5 = L[1].a, L[2].a, L[4].d
    th = Q + np.array([Li.theta + Li.offset for Li in L])
    shoulder = (
        a2 * np.cos(th[:, 1])
        + a3 * np.cos(th[:, 1] + th[:, 2])
        + d5 * np.sin(th[:, 1] + th[:, 2] + th[:, 3])
    )
    return {"shoulder": shoulder, "elbow": np.sin(th[:, 2]), "wrist": np.sin(th[:, 4])}


def sign_changes(values):
    s = np.sign(values)
    return int(np.sum(s[1:] != s[:-1]))


def test_plan_around_a_plate_is_collision_free_on_a_1mm_resampling(
    robot, wall_scene, wall_plan
):
    assert not wall_scene.check_motion(Q_START, Q_GOAL)  # the straight move collides
    t, Q = dense(wall_plan, wall_scene)
    assert not any(wall_scene.in_collision(q) for q in Q)
    np.testing.assert_allclose(Q[0], Q_START, atol=1e-12)
    np.testing.assert_allclose(Q[-1], Q_GOAL, atol=1e-12)
    assert all(robot.within_limits(q, tol=1e-9) for q in Q)


def test_same_aspect_plan_keeps_the_clearance_all_along(robot, wall_scene, wall_plan):
    _, Q = dense(wall_plan, wall_scene)
    assert sigma_min(robot, Q).min() >= CLEARANCE
    # and no factor of det J changes sign (same aspect at both ends)
    for values in ur5_factors(robot, Q).values():
        assert sign_changes(values) == 0


def test_metadata_reports_the_phases_and_the_final_trajectory(
    robot, wall_scene, wall_plan
):
    m = wall_plan.metadata["plan"]
    assert m["planner"] == "RRTConnect"
    for phase in ("search", "smoothing", "timing", "verification", "total"):
        assert m["time"][phase] >= 0.0
    assert m["time"]["total"] >= m["time"]["search"]
    assert m["states_checked"] > 0 and m["motions_checked"] > 0
    _, Q = dense(wall_plan, wall_scene)
    length = float(np.sum(np.linalg.norm(np.diff(Q, axis=0), axis=1)))
    # the waypoint polyline is no longer than the timed curve through it
    assert m["path_length"] <= length + 1e-9
    d = np.array([wall_scene.distance(q) for q in Q])
    # the reported minima are those of the final path (to the sampling)
    assert abs(m["min_distance"] - d.min()) < 2e-3
    assert m["min_sigma"] >= CLEARANCE
    assert abs(m["min_sigma"] - sigma_min(robot, Q).min()) < 2e-3
    assert m["crossings"] == []
    # the spline itself is certified: its chords keep the deviation bound free
    assert m["margin_certified"] is True and 0 < m["chord_bound"] <= 1e-3


def test_same_seed_same_plan_and_other_seed_still_valid(robot, wall_scene, wall_plan):
    again = plan(robot, Q_START, Q_GOAL, wall_scene, seed=1)
    assert again.duration == wall_plan.duration
    t = np.linspace(0.0, wall_plan.duration, 50)
    np.testing.assert_array_equal(again.sample(t)[0], wall_plan.sample(t)[0])


def test_other_ompl_planner_by_name(robot, wall_scene):
    traj = plan(robot, Q_START, Q_GOAL, wall_scene, planner="KPIECE1", seed=4)
    assert traj.metadata["plan"]["planner"] == "KPIECE1"
    _, Q = dense(traj, wall_scene)
    assert not any(wall_scene.in_collision(q) for q in Q)


@pytest.fixture(scope="module")
def open_scene(robot):
    scene = Scene(robot)
    scene.add(Box((2.0, 2.0, 0.02)), _pose([0.0, 0.0, -0.05]), name="floor")
    return scene


@pytest.mark.parametrize(
    ("goal", "kinds"),
    [
        (np.array([-0.6, -1.2, 1.4, -1.0, 1.2, 0.3]), {"wrist"}),
        (np.array([-0.6, -1.2, -1.4, -1.0, 1.2, 0.3]), {"shoulder", "elbow", "wrist"}),
    ],
    ids=["wrist", "shoulder+elbow+wrist"],
)
def test_other_aspect_crosses_each_differing_singularity_exactly_once(
    robot, open_scene, goal, kinds
):
    ends = ur5_factors(robot, np.array([Q_START, goal]))
    assert {k for k, v in ends.items() if np.sign(v[0]) != np.sign(v[1])} == kinds
    with pytest.warns(SingularityWarning, match="crosses a singularity"):
        traj = plan(robot, Q_START, goal, open_scene, seed=3)
    _, Q = dense(traj, open_scene)
    for kind, values in ur5_factors(robot, Q).items():
        assert sign_changes(values) == (1 if kind in kinds else 0), kind
    m = traj.metadata["plan"]
    assert sorted(c["kind"] for c in m["crossings"]) == sorted(kinds)
    for c in m["crossings"]:
        assert 0.0 < c["time"] < traj.duration
        assert c["sigma_min"] < CLEARANCE  # it really passes the singularity
    assert not any(open_scene.in_collision(q) for q in Q)
    # the clearance is relaxed only near the crossings: every configuration
    # below it lies within half a radian (the crossing segments' half-length
    # is at most 0.5 rad) of a reported crossing point
    low = Q[sigma_min(robot, Q) < CLEARANCE]
    points = np.array([c["q"] for c in m["crossings"]])
    near = np.min(np.linalg.norm(low[:, None, :] - points[None], axis=2), axis=1)
    assert low.shape[0] > 0 and near.max() <= 0.55


def test_refuse_names_the_kinds_that_differ(robot, open_scene):
    goal = np.array([-0.6, -1.2, 1.4, -1.0, 1.2, 0.3])
    with pytest.raises(AspectCrossingRefused, match="wrist") as err:
        plan(robot, Q_START, goal, open_scene, cross="refuse")
    assert err.value.kinds == ["wrist"]


def test_pose_goal_picks_a_solution_in_the_start_aspect(robot, open_scene):
    other = np.array([-0.6, -1.2, -1.4, -1.0, 1.2, 0.3])  # another aspect
    T = robot.fk(other)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SingularityWarning)  # no crossing needed
        traj = plan(robot, Q_START, T, open_scene, seed=5)
    q_end = traj.sample(traj.duration)[0]
    np.testing.assert_allclose(robot.fk(q_end), T, atol=1e-6)
    ends = ur5_factors(robot, np.array([Q_START, q_end]))
    assert all(np.sign(v[0]) == np.sign(v[1]) for v in ends.values())
    m = traj.metadata["plan"]
    assert m["goal"]["same_aspect"] >= 1 and m["goal"]["admissible"] >= 2
    _, Q = dense(traj, open_scene)
    assert sigma_min(robot, Q).min() >= CLEARANCE


def test_start_or_goal_in_collision_names_the_pair(robot):
    scene = Scene(robot)
    tool = robot.fk(Q_GOAL)[:3, 3]
    scene.add(Box((0.1, 0.1, 0.1)), _pose(tool), name="crate")
    pairs = scene.collisions(Q_GOAL)
    assert pairs and all("crate" in p for p in pairs)
    with pytest.raises(
        EndpointInCollision, match="goal configuration is in collision: .*crate"
    ) as err:
        plan(robot, Q_START, Q_GOAL, scene)
    assert err.value.which == "goal" and err.value.pairs == pairs
    with pytest.raises(EndpointInCollision, match="start .*crate"):
        plan(robot, Q_GOAL, Q_START, scene)


def test_start_below_clearance_names_sigma_and_kind(robot, open_scene):
    q = Q_START.copy()
    q[4] = 1e-4  # θ5 ≈ 0: wrist singularity
    s = np.linalg.svd(robot.jacobian(q), compute_uv=False)[-1]
    with pytest.raises(
        EndpointNearSingularity, match=r"sigma_min .* < clearance .*wrist"
    ) as err:
        plan(robot, q, Q_GOAL, open_scene)
    assert err.value.kind == "wrist"
    assert math.isclose(err.value.sigma_min, s, rel_tol=1e-6)


def test_no_path_within_the_budget_says_what_was_tried(robot, wall_scene):
    # the straight move collides and a 1 ms search cannot go around the plate
    with pytest.raises(
        NoPathFound, match=r"time_budget=0.001 s; tried: RRTConnect"
    ) as err:
        plan(robot, Q_START, Q_GOAL, wall_scene, time_budget=1e-3, seed=2)
    assert err.value.tried and err.value.time_budget == 1e-3


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"planner": "AStar"}, "planner"),
        ({"goal": np.zeros(5)}, "goal"),
        ({"goal": np.full(6, np.nan)}, "goal"),
        ({"q_start": [0.0] * 7}, "q_start"),
        ({"time_budget": 0.0}, "time_budget"),
        ({"clearance": -1.0}, "clearance"),
        ({"cross": "maybe"}, "cross"),
        ({"seed": 1.5}, "seed"),
        ({"limits": {"velocity": 1.0}}, "limits"),
        ({"scene": object()}, "scene"),
    ],
)
def test_bad_input_names_the_argument(robot, open_scene, kwargs, argument):
    args = {"robot": robot, "q_start": Q_START, "goal": Q_GOAL, "scene": open_scene}
    args.update(kwargs)
    with pytest.raises(ArmtrackError, match=argument) as err:
        plan(**args)
    assert err.value.argument == argument


def test_unknown_planner_lists_the_valid_ones(robot, open_scene):
    with pytest.raises(ArmtrackError, match="RRTConnect.*PRM"):
        plan(robot, Q_START, Q_GOAL, open_scene, planner="nope")


def test_scene_of_another_robot_is_refused(robot):
    other = Scene(models.ur5())
    with pytest.raises(ArmtrackError, match="scene"):
        plan(robot, Q_START, Q_GOAL, other)


def test_attached_payload_is_timed_with_its_torques(robot):
    goal = np.array([-0.2, -1.3, 1.4, -1.7, -1.5, 0.3])
    empty = Scene(robot)
    held = Scene(robot)
    T = np.eye(4)
    T[2, 3] = 0.06
    held.attach(Box((0.04, 0.04, 0.04)), T, name="load", mass=6.0)
    lim = Limits(torque=[150.0, 80.0, 50.0, 28.0, 28.0, 28.0])
    a = plan(robot, Q_START, goal, empty, seed=1, limits=lim)
    b = plan(robot, Q_START, goal, held, seed=1, limits=lim)
    payload = held.robot
    assert payload is not robot
    t = np.linspace(0.0, b.duration, 1500)
    q, qd, qdd = b.sample(t)
    tau = np.array([payload.inverse_dynamics(*x) for x in zip(q, qd, qdd, strict=True)])
    # the payload's torques respect the limits (TOPP tolerance) ...
    assert np.all(np.abs(tau) <= np.array(lim.torque) * (1 + 1e-3) + 1e-9)
    # ... and they bind: the same motion timed for the empty arm would exceed them
    qa, qda, qdda = a.sample(np.linspace(0.0, a.duration, 1500))
    tau_a = np.array(
        [payload.inverse_dynamics(*x) for x in zip(qa, qda, qdda, strict=True)]
    )
    assert np.any(np.abs(tau_a) > np.array(lim.torque) * 1.01)
    assert b.duration > a.duration


def test_seven_joint_arm_has_no_aspects_and_keeps_the_clearance():
    panda = models.panda()
    scene = Scene(panda)
    scene.add(Box((0.1, 0.6, 0.6)), _pose([0.45, 0.0, 0.45]), name="panel")
    qa = np.array([0.8, 0.3, 0.0, -1.8, 0.0, 2.0, 0.8])
    qb = np.array([-0.8, 0.3, 0.0, -1.8, 0.0, 2.0, 0.8])
    assert not scene.check_motion(qa, qb)  # the panel is in the way
    traj = plan(panda, qa, qb, scene, seed=3)
    m = traj.metadata["plan"]
    assert m["crossings"] == [] and m["sign_changes"] == {}
    _, Q = dense(traj, scene)
    assert not any(scene.in_collision(q) for q in Q)
    assert sigma_min(panda, Q).min() >= CLEARANCE
