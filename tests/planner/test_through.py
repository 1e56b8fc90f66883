"""through: TOPP-RA along a C² path, checked on dense samples and closed forms."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from planner import InfeasibleTrajectory, Limits, through
from planner.spline import JointPath
from robots import ArmtrackError, models

TOL = 1e-6  # relative overshoot allowed by through(tol=1e-6), the default
DT = 1e-3 / 4  # 4 kHz sampling


def _waypoints(rng, m=6, n=6, spread=1.5):
    return rng.uniform(-spread, spread, (m, n))


def _dense(traj, dt=DT):
    t = np.arange(0.0, traj.duration, dt)
    return t, *traj.sample(np.append(t, traj.duration))


def test_velocity_and_acceleration_limits_hold_on_dense_samples() -> None:
    robot = models.ur5()
    rng = np.random.default_rng(10)
    v = np.array([2.0, 1.5, 3.0, 2.5, 3.0, 3.0])
    a = np.array([10.0, 8.0, 12.0, 15.0, 15.0, 20.0])
    for _ in range(3):
        W = _waypoints(rng)
        traj = through(robot, W, Limits(velocity=v, acceleration=a, torque=np.inf))
        _, q, qd, qdd = _dense(traj)
        assert (np.abs(qd) <= v * (1 + TOL)).all()
        assert (np.abs(qdd) <= a * (1 + TOL)).all()
        # time-optimal: some limit is reached (within 1 %) on most of the motion
        ratio = np.maximum(np.abs(qd) / v, np.abs(qdd) / a).max(axis=1)
        assert np.mean(ratio > 0.99) > 0.8


def test_passes_every_waypoint_and_boundary_states_are_exact() -> None:
    robot = models.ur5()
    W = _waypoints(np.random.default_rng(11), m=8)
    traj = through(robot, W, Limits(torque=np.inf))
    times = traj.waypoint_times
    assert len(times) == len(W)
    q, _, _ = traj.sample(np.array(times))
    np.testing.assert_allclose(q, W, atol=1e-9)
    # independent of the metadata: the dense samples come within one step of each
    _, qs, qd, _ = _dense(traj)
    step = np.abs(qd).max() * DT
    for w in W:
        assert np.abs(qs - w).max(axis=1).min() <= step
    q0, qd0, qdd0 = traj.sample(0.0)
    q1, qd1, qdd1 = traj.sample(traj.duration)
    np.testing.assert_array_equal(q0, W[0])
    np.testing.assert_array_equal(q1, W[-1])
    assert not (qd0.any() or qdd0.any() or qd1.any() or qdd1.any())


def test_single_joint_path_matches_the_bang_bang_closed_form() -> None:
    # a path along one joint axis: whatever the (monotone) spline, the time-optimal
    # motion of that joint from rest to rest is the trapezoid T = d/v + v/a
    robot = models.planar_2r()
    W = np.array([[0.0, 0.3], [0.4, 0.3], [1.0, 0.3]])
    path = JointPath(W)
    _, dq, _ = path.evaluate(np.linspace(0.0, path.length, 2001)[1:-1])
    assert (dq[:, 0] > 0).all()  # monotone: the oracle applies
    v, a = 1.0, 2.0
    t_star = 1.0 / v + v / a
    traj = through(robot, W, Limits(velocity=v, acceleration=a), n_grid=400)
    # piecewise-constant s'' with the limits imposed at both ends of each grid
    # interval is conservative by O(1/n_grid): within 1.5 % at 400 intervals,
    # converging to the optimum as the grid is refined
    assert t_star * (1 - 1e-9) <= traj.duration <= t_star * 1.015
    fine = through(robot, W, Limits(velocity=v, acceleration=a), n_grid=1600)
    assert t_star * (1 - 1e-9) <= fine.duration <= traj.duration
    assert fine.duration - t_star <= 0.3 * (traj.duration - t_star)
    _, q, qd, qdd = _dense(fine)
    np.testing.assert_allclose(q[:, 1], 0.3, atol=1e-12)
    assert (np.abs(qd[:, 0]) <= v * (1 + TOL)).all()
    assert (np.abs(qdd[:, 0]) <= a * (1 + TOL)).all()


def test_single_joint_triangle_profile_when_velocity_is_never_reached() -> None:
    robot = models.planar_2r()
    W = np.array([[0.0, 0.3], [0.25, 0.3], [0.5, 0.3]])
    v, a = 5.0, 2.0  # d = 0.5 < v^2 / a: triangular, T = 2 sqrt(d / a)
    t_star = 2 * np.sqrt(0.5 / a)
    traj = through(robot, W, Limits(velocity=v, acceleration=a), n_grid=1600)
    assert t_star * (1 - 1e-9) <= traj.duration <= t_star * 1.005


def test_tighter_limits_never_shorten_the_motion() -> None:
    robot = models.ur5()
    W = _waypoints(np.random.default_rng(12), m=5)
    base = through(robot, W, Limits(torque=np.inf)).duration
    for scale in (0.95, 0.7, 0.4):
        for lim in (
            Limits(velocity=robot.vlim * scale, torque=np.inf),
            Limits(acceleration=robot.alim * scale, torque=np.inf),
        ):
            assert through(robot, W, lim).duration >= base * (1 - 1e-9)


def test_torque_limits_hold_on_dense_samples() -> None:
    robot = models.ur5()
    W = np.array(
        [
            [0.0, -1.6, 1.4, -1.2, -1.5, 0.0],
            [0.8, -1.0, 0.8, -1.0, -1.2, 0.6],
            [1.5, -0.5, 0.4, -1.4, -1.0, 1.2],
        ]
    )
    tau = np.array([60.0, 60.0, 30.0, 6.0, 6.0, 6.0])
    lim = Limits(velocity=3.0, acceleration=30.0, torque=tau)
    traj = through(robot, W, lim, n_grid=200)
    free = through(
        robot, W, Limits(velocity=3.0, acceleration=30.0, torque=np.inf), n_grid=200
    )
    assert traj.duration > free.duration  # the torque limits bind
    _, q, qd, qdd = _dense(traj, dt=1e-3)
    tq = np.array([robot.inverse_dynamics(*x) for x in zip(q, qd, qdd, strict=True)])
    assert (np.abs(tq) <= tau * (1 + 1e-5)).all()
    assert (np.abs(tq) / tau).max() > 0.99


def test_torque_below_gravity_at_a_waypoint_is_infeasible_and_located() -> None:
    robot = models.ur5()
    # ends with the arm stretched out horizontally: the shoulder must hold ~40 N·m
    W = np.array(
        [
            [0.0, -1.5708, 0.0, -1.5708, 0.0, 0.0],
            [0.0, -0.8, 0.0, -1.5708, 0.0, 0.0],
            [0.0, 0.0, 0.0, -1.5708, 0.0, 0.0],
        ]
    )
    g_end = abs(robot.gravity(W[-1])[1])
    assert g_end > 20.0
    lim = Limits(torque=[150.0, 20.0, 150.0, 28.0, 28.0, 28.0])
    with pytest.raises(InfeasibleTrajectory, match=r"s = 1\.0000.*segment 1") as err:
        through(robot, W, lim, n_grid=60)
    assert err.value.s == pytest.approx(1.0)
    assert err.value.segment == 1
    assert err.value.joint == 1


def test_jerk_limited_variant_passes_waypoints_within_limits() -> None:
    robot = models.ur5()
    W = _waypoints(np.random.default_rng(13), m=6)
    lim = Limits(velocity=2.0, acceleration=10.0, jerk=80.0, torque=np.inf)
    traj = through(robot, W, lim, jerk_limited=True)
    q, _, _ = traj.sample(traj.waypoint_times)
    np.testing.assert_allclose(q, W, atol=1e-9)
    dt = 1e-3 / 2
    t = np.arange(0.0, traj.duration, dt)
    q, qd, qdd = traj.sample(t)
    assert (np.abs(qd) <= 2.0 * (1 + 1e-9)).all()
    assert (np.abs(qdd) <= 10.0 * (1 + 1e-9)).all()
    assert (np.abs(np.diff(qdd, axis=0)) / dt <= 80.0 * (1 + 1e-6)).all()
    # the via velocities are nonzero: it does not stop at the waypoints
    assert np.abs(np.array(traj.metadata["via_velocities"])[1:-1]).max() > 0.1


@pytest.mark.parametrize(
    ("waypoints", "match"),
    [
        (np.zeros((1, 6)), r"waypoints must be an array of shape \(m, 6\) with m >= 2"),
        (np.zeros((3, 5)), r"waypoints must be an array of shape \(m, 6\)"),
        (np.full((3, 6), np.nan), "waypoints must be finite"),
        (np.zeros((3, 6)), "at least two distinct"),
        (np.array([[0.0] * 6, [7.0] + [0.0] * 5]), r"waypoints\[1\] must lie within"),
    ],
)
def test_bad_waypoints(waypoints, match) -> None:
    with pytest.raises(ArmtrackError, match=match):
        through(models.ur5(), waypoints)


def test_bad_options() -> None:
    robot = models.ur5()
    W = _waypoints(np.random.default_rng(14), m=3)
    with pytest.raises(ArmtrackError, match="n_grid must be > 0"):
        through(robot, W, n_grid=0)
    with pytest.raises(
        ArmtrackError, match=r"limits\.acceleration must be finite for every joint"
    ):
        through(robot, W, Limits(acceleration=np.inf, torque=np.inf))


def test_tightening_rounds_keep_the_limits_on_dense_samples(monkeypatch) -> None:
    # a path whose first solve overshoots between grid points (the tightening
    # rounds re-solve only the affected stages, warm-started from the previous
    # one); without the curvature margin the first solve uses the flat margin
    check_mod = sys.modules["planner.topp.check"]
    monkeypatch.setattr(check_mod, "TAU_CURVATURE_GAIN", 0.0)
    monkeypatch.setattr(check_mod, "ACC_CURVATURE_GAIN", 0.0)
    robot = models.ur5()
    v = np.array([3.0, 2.5, 3.0, 3.5, 3.5, 4.0])
    a = np.array([15.0, 12.0, 15.0, 20.0, 20.0, 25.0])
    W = np.random.default_rng(3).uniform(-2.0, 2.0, (10, 6))
    traj = through(robot, W, Limits(velocity=v, acceleration=a, torque=np.inf))
    assert traj.metadata["topp"]["rounds"] >= 2
    _, _, qd, qdd = _dense(traj, dt=1e-4)
    assert (np.abs(qd) <= v * (1 + TOL)).all()
    assert (np.abs(qdd) <= a * (1 + TOL)).all()
    ratio = np.maximum(np.abs(qd) / v, np.abs(qdd) / a).max(axis=1)
    assert np.mean(ratio > 0.99) > 0.8


def test_huge_grid_is_refused_before_any_work(monkeypatch) -> None:
    import sys

    from planner.topp import MAX_GRID

    def no_work(*args, **kwargs):
        raise AssertionError("the path was built before n_grid was checked")

    monkeypatch.setattr(sys.modules["planner.through"], "JointPath", no_work)
    robot = models.ur5()
    W = _waypoints(np.random.default_rng(15), m=3)
    with pytest.raises(ArmtrackError, match=rf"n_grid must be at most {MAX_GRID}"):
        through(robot, W, n_grid=10**6)
    with pytest.raises(ArmtrackError, match=rf"n_grid must be at most {MAX_GRID}"):
        through(robot, W, n_grid=MAX_GRID + 1)


def test_unbounded_acceleration_is_refused_naming_the_joint() -> None:
    robot = models.ur5()
    W = _waypoints(np.random.default_rng(16), m=3)
    acc = np.full(6, 10.0)
    acc[2] = np.inf
    for kw in ({}, {"jerk_limited": True}):
        with pytest.raises(
            ArmtrackError, match=r"joint 3 \(index 2\) has no acceleration limit"
        ) as err:
            through(robot, W, Limits(acceleration=acc, torque=np.inf), **kw)
        assert err.value.index == 2
    # with every torque limited the acceleration is bounded through the dynamics
    traj = through(robot, W, Limits(acceleration=acc, torque=robot.tau_lim))
    assert np.isfinite(traj.sample(np.linspace(0, traj.duration, 2001))[2]).all()


def _raw_torques(robot, q, qd, qdd):
    """τ (m, n) by pinocchio's batched RNEA on the robot's model (the oracle)."""
    import pinocchio as pin

    tau = np.empty((robot.n, q.shape[0]), order="F")
    pin.rneaInParallel(
        1,
        pin.ModelPool(robot.model, 1),
        np.asfortranarray(q.T),
        np.asfortranarray(qd.T),
        np.asfortranarray(qdd.T),
        tau,
    )
    return tau.T


def test_torque_limits_hold_at_400_khz_on_many_seeded_cases() -> None:
    # the continuous check locates each torque maximum between grid points: the
    # limits hold on 400 kHz samples and the reported overshoot bounds them. On
    # coarse grids (40 intervals) a check that only samples each interval missed
    # maxima between its samples in 2 of these 13 cases (by up to 3.5e-5
    # relative, reporting 0.0)
    robot = models.ur5()
    rng = np.random.default_rng(1)
    checked = binding = 0
    for _ in range(34):
        W = np.array([0.0, -1.6, 1.2, -1.2, -1.5, 0.0]) + np.cumsum(
            np.vstack([np.zeros(6), rng.uniform(-0.5, 0.5, (2, 6))]), axis=0
        )
        tau = rng.uniform([50, 60, 30, 4, 4, 4], [90, 100, 50, 9, 9, 9])
        n_grid = int(rng.choice([20, 40, 100]))
        if n_grid != 40:
            continue
        lim = Limits(velocity=3.0, acceleration=40.0, torque=tau)
        traj = through(robot, W, lim, n_grid=n_grid)
        t = np.linspace(0.0, traj.duration, int(traj.duration * 4e5) + 2)
        tq = _raw_torques(robot, *traj.sample(t))
        worst = (np.abs(tq) / tau).max() - 1.0
        assert worst <= max(traj.metadata["topp"]["overshoot"], 0.0) + 1e-9, worst
        assert worst <= TOL
        checked += 1
        binding += worst > -1e-3
    assert checked >= 10
    assert binding >= checked // 2  # the torque limits are reached


def test_waypoint_times_survive_save_and_load(tmp_path) -> None:
    from planner import Trajectory

    robot = models.ur5()
    W = _waypoints(np.random.default_rng(17), m=4)
    for kw in ({}, {"jerk_limited": True}):
        traj = through(robot, W, Limits(torque=np.inf), **kw)
        path = tmp_path / "t.npz"
        traj.save(path)
        back = Trajectory.load(path)
        np.testing.assert_array_equal(back.waypoint_times, traj.waypoint_times)
        np.testing.assert_allclose(back.sample(back.waypoint_times)[0], W, atol=1e-9)
        with pytest.raises(ArmtrackError, match="waypoint_times must be"):
            Trajectory(traj.breaks, traj.coeffs, waypoint_times=[0.0, -1.0])


def test_lazy_composition_equals_the_eager_one_and_pickles() -> None:
    import pickle

    from planner.limits import resolve
    from planner.topp import path_trajectory, topp

    robot = models.ur5()
    path = JointPath(_waypoints(np.random.default_rng(3)))
    res = topp(path, resolve(None, robot))
    lazy = path_trajectory(path, res, label="x")
    eager = path_trajectory(path, res, label="x", lazy=False)
    back = pickle.loads(pickle.dumps(path_trajectory(path, res, label="x")))
    t = np.linspace(-0.1, eager.duration + 0.1, 2001)
    for traj in (lazy, back):
        assert traj.duration == eager.duration
        assert traj.metadata == eager.metadata
        assert traj.segments == eager.segments
        np.testing.assert_array_equal(traj.waypoint_times, eager.waypoint_times)
        for got, want in zip(traj.sample(t), eager.sample(t), strict=True):
            np.testing.assert_array_equal(got, want)
        for got, want in zip(traj.start_state, eager.start_state, strict=True):
            np.testing.assert_array_equal(got, want)
        for got, want in zip(traj.end_state, eager.end_state, strict=True):
            np.testing.assert_array_equal(got, want)


def test_interval_fractions_match_the_spline_inside_each_interval() -> None:
    from planner.topp.check import Checker
    from planner.topp.solve import grid

    path = JointPath(_waypoints(np.random.default_rng(4)))
    s = grid(path, 200)
    n = path.waypoints.shape[1]
    inf = np.full(n, np.inf)
    fr = np.array([0.0, 0.3, 1.0])
    q, dq, ddq = Checker(path, s, inf, inf, inf, None).path_at_fractions(fr)
    delta = np.diff(s)
    # just inside the interval ends: the interval's own spline piece
    f_in = np.clip(fr, 1e-9, 1 - 1e-9)
    want = path.evaluate((s[:-1, None] + delta[:, None] * f_in).ravel())
    for got, w in zip((q, dq, ddq), want, strict=True):
        w = w.reshape(got.shape)
        np.testing.assert_allclose(got, w, rtol=1e-6, atol=1e-6 * np.abs(w).max())


def test_bracket_kernels_equal_the_sorting_reference() -> None:
    from planner.topp.check import (
        _bracket,
        _insert_bracket,
        _parabola_vertex,
        _sorted_bracket,
    )

    rng = np.random.default_rng(5)
    P = 2000
    f5 = np.broadcast_to(np.array([0.0, 0.25, 0.5, 0.75, 1.0]), (P, 5))
    g5 = rng.normal(size=(P, 5))
    g5[::5, 1] = g5[::5, 3]  # ties in g
    ref = _bracket(f5.copy(), g5)
    for got, want in zip(_sorted_bracket(f5, g5), ref, strict=True):
        np.testing.assert_array_equal(got, want)
    fb, gb = _sorted_bracket(f5, g5)
    for _ in range(4):
        v = _parabola_vertex(fb, gb)
        v[::7] = fb[::7, 0]  # the vertex clamped to either end, or on the middle
        v[1::7] = fb[1::7, 2]
        v[2::7] = fb[2::7, 1]
        gv = rng.normal(size=P)
        gv[3::7] = gb[3::7, 1]  # ties in g
        want = _bracket(
            np.concatenate([fb, v[:, None]], axis=1),
            np.concatenate([gb, gv[:, None]], axis=1),
        )
        got = _insert_bracket(fb, gb, v, gv)
        for a, b in zip(got, want, strict=True):
            np.testing.assert_array_equal(a, b)
        fb, gb = want
