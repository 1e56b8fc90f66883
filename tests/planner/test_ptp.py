"""ptp: ruckig's time-optimal jerk-limited motion, checked against raw ruckig."""

from __future__ import annotations

import math

import numpy as np
import pytest
import ruckig

from planner import InfeasibleTrajectory, Limits, ptp
from robots import ArmtrackError, models

REL = 1e-9  # ruckig's profiles meet their limits to rounding


def _raw_ruckig(q0, q1, v, a, j, v0=None):
    n = len(q0)
    inp = ruckig.InputParameter(n)
    inp.current_position = list(q0)
    inp.current_velocity = [0.0] * n if v0 is None else list(v0)
    inp.target_position = list(q1)
    inp.max_velocity = list(v)
    inp.max_acceleration = list(a)
    inp.max_jerk = list(j)
    out = ruckig.Trajectory(n)
    res = ruckig.Ruckig(n).calculate(inp, out)
    assert res in (ruckig.Result.Working, ruckig.Result.Finished)
    return out


def _configs(robot, rng, k):
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    lo = np.maximum(lo, -2.5)
    hi = np.minimum(hi, 2.5)
    return rng.uniform(lo, hi, (k, robot.n))


@pytest.mark.parametrize("name", ["ur5", "puma560", "elbow_6dof", "planar_2r"])
def test_duration_equals_raw_ruckig(name) -> None:
    robot = getattr(models, name)()
    rng = np.random.default_rng(1)
    qs = _configs(robot, rng, 10)
    for q0, q1 in zip(qs[:-1], qs[1:], strict=True):
        traj = ptp(robot, q0, q1)
        raw = _raw_ruckig(q0, q1, robot.vlim, robot.alim, robot.jlim)
        assert traj.duration == raw.duration
        # open interval: with infinite jerk (planar_2r) the acceleration jumps at
        # the ends, where we return the requested boundary states instead
        t = np.linspace(0.0, raw.duration, 37)[1:-1]
        q, qd, qdd = traj.sample(t)
        for k, tk in enumerate(t):
            p, v, a = raw.at_time(tk)
            np.testing.assert_allclose(q[k], p, atol=1e-10)
            np.testing.assert_allclose(qd[k], v, atol=1e-9)
            np.testing.assert_allclose(qdd[k], a, atol=1e-8)


def test_dense_sampling_within_limits_and_consistent() -> None:
    robot = models.ur5()
    rng = np.random.default_rng(2)
    lim = Limits(velocity=[2.0, 1.5, 3.0, 2.0, 2.5, 3.0], acceleration=8.0, jerk=60.0)
    v, a, j = np.array([2.0, 1.5, 3.0, 2.0, 2.5, 3.0]), 8.0, 60.0
    for q0, q1 in zip(*(_configs(robot, rng, 5) for _ in range(2)), strict=True):
        traj = ptp(robot, q0, q1, lim)
        dt = 1e-3 / 2
        t = np.arange(0.0, traj.duration + dt, dt)
        q, qd, qdd = traj.sample(t)
        assert (np.abs(qd) <= v * (1 + REL)).all()
        assert (np.abs(qdd) <= a * (1 + REL)).all()
        # finite differences are averages of the derivative: bounded by its max
        jerk_fd = np.diff(qdd, axis=0) / dt
        assert (np.abs(jerk_fd) <= j * (1 + 1e-6)).all()
        # q, qd, qdd are consistent derivatives (trapezoid rule on fine steps)
        np.testing.assert_allclose(
            np.diff(q, axis=0), 0.5 * (qd[1:] + qd[:-1]) * dt, atol=j * dt**3
        )
        np.testing.assert_allclose(
            np.diff(qd, axis=0), 0.5 * (qdd[1:] + qdd[:-1]) * dt, atol=j * dt**2
        )
        np.testing.assert_array_equal(traj.sample(0.0)[0], q0)
        np.testing.assert_array_equal(traj.sample(traj.duration)[0], q1)


def test_infinite_jerk_gives_the_trapezoid_closed_form() -> None:
    robot = models.planar_2r()  # vlim = pi, alim = 4 pi
    d = 1.5
    traj = ptp(
        robot, np.array([-0.5, 0.2]), np.array([-0.5 + d, 0.2]), Limits(jerk=np.inf)
    )
    v, a = math.pi, 4 * math.pi
    assert d > v * v / a
    assert traj.duration == pytest.approx(d / v + v / a, rel=1e-12)
    # a velocity-only (first order) profile would jump in velocity: refused
    with pytest.raises(ArmtrackError, match=r"pass Limits\(acceleration=\.\.\.\)"):
        ptp(
            robot,
            np.array([0.0, 0.0]),
            np.array([d, 0.0]),
            Limits(acceleration=np.inf, jerk=np.inf),
        )


def test_tighter_limits_never_shorten_the_motion() -> None:
    robot = models.ur5()
    rng = np.random.default_rng(3)
    q0, q1 = _configs(robot, rng, 2)
    base = ptp(robot, q0, q1).duration
    for scale in (0.9, 0.5, 0.2):
        for lim in (
            Limits(velocity=robot.vlim * scale),
            Limits(acceleration=robot.alim * scale),
            Limits(jerk=robot.jlim * scale),
        ):
            assert ptp(robot, q0, q1, lim).duration >= base * (1 - 1e-12)


def test_from_a_moving_state_matches_ruckig_and_starts_there() -> None:
    robot = models.ur5()
    q0 = np.array([0.1, -1.0, 1.2, 0.3, -0.4, 0.5])
    q1 = np.array([-0.5, -0.6, 0.9, 0.8, 0.2, -0.3])
    v0 = np.array([0.5, -0.3, 0.0, 1.0, 0.2, -0.1])
    traj = ptp(robot, q0, q1, v_start=v0)
    raw = _raw_ruckig(q0, q1, robot.vlim, robot.alim, robot.jlim, v0=v0)
    assert traj.duration == raw.duration
    q, qd, _ = traj.sample(0.0)
    np.testing.assert_array_equal(q, q0)
    np.testing.assert_array_equal(qd, v0)
    q, qd, _ = traj.sample(np.array([1e-9]))
    np.testing.assert_allclose(qd[0], v0, atol=1e-6)


def test_bad_input() -> None:
    robot = models.ur5()
    q = np.zeros(6)
    with pytest.raises(ArmtrackError, match="q_goal must lie within robot.qlim"):
        ptp(robot, q, np.array([7.0, 0, 0, 0, 0, 0]))
    with pytest.raises(ArmtrackError, match="q_start must be a vector of length 6"):
        ptp(robot, np.zeros(5), q)
    with pytest.raises(ArmtrackError, match="q_goal must be finite"):
        ptp(robot, q, np.array([np.nan, 0, 0, 0, 0, 0]))
    with pytest.raises(ArmtrackError, match="limits.velocity must be > 0"):
        ptp(robot, q, q + 0.1, Limits(velocity=-1.0))
    with pytest.raises(
        ArmtrackError, match=r"acceleration must be finite .* joint 1 \(index 0\)"
    ):
        ptp(
            robot, q, q + 0.1, Limits(velocity=np.inf, acceleration=np.inf, jerk=np.inf)
        )
    with pytest.raises(InfeasibleTrajectory, match="target velocity"):
        ptp(robot, q, q + 0.1, v_goal=np.full(6, 10.0))
    with pytest.raises(ArmtrackError, match="limits must be a planner.Limits"):
        ptp(robot, q, q + 0.1, limits={"velocity": 1.0})


def test_overshooting_start_velocity_that_leaves_qlim_is_rejected() -> None:
    robot = models.planar_2r()  # qlim = ±pi
    with pytest.raises(
        InfeasibleTrajectory, match=r"leaves robot.qlim on joint 1 \(index 0\)"
    ):
        ptp(
            robot,
            np.array([3.0, 0.0]),
            np.array([3.1, 0.0]),
            v_start=np.array([3.0, 0.0]),
        )


def test_limits_are_read_on_every_call() -> None:
    # no cache keyed by the Limits object: whatever the Limits holds at the call
    # is what ruckig gets (mutating the array behind it after a call must not
    # replay the old limits)
    robot = models.ur5()
    q0, q1 = np.zeros(6), np.full(6, 0.5)
    v = np.full(6, 1.0)
    lim = Limits(velocity=v)
    first = ptp(robot, q0, q1, lim).duration
    v[:] = 0.1
    r = lim.resolve(robot)
    raw = _raw_ruckig(q0, q1, r.velocity, r.acceleration, r.jerk)
    assert ptp(robot, q0, q1, lim).duration == raw.duration
    assert (
        first == _raw_ruckig(q0, q1, np.full(6, 1.0), robot.alim, robot.jlim).duration
    )


@pytest.mark.parametrize(
    ("limits", "name"),
    [
        (Limits(velocity=1e-12), "velocity"),
        (Limits(acceleration=1e-12), "acceleration"),
        (Limits(jerk=1e-12), "jerk"),
        (Limits(velocity=1e-5), "velocity"),
    ],
)
def test_motion_beyond_ruckigs_duration_range_names_the_limit(limits, name) -> None:
    robot = models.ur5()
    with pytest.raises(
        InfeasibleTrajectory, match=rf"would last at least .* limits\.{name} = "
    ) as err:
        ptp(robot, np.zeros(6), np.full(6, 0.5), limits)
    assert err.value.limit == name
    assert err.value.index == 0


@pytest.mark.parametrize("v_start", [None, np.full(6, 0.3)])
def test_huge_jerk_limit_is_the_same_as_infinite_jerk(v_start) -> None:
    robot = models.ur5()
    q0 = np.array([0.27, -0.46, -0.92, -0.97, 0.63, 0.83])
    q1 = np.array([0.21, 0.46, 0.09, 0.87, 0.63, -0.99])
    inf = ptp(robot, q0, q1, Limits(jerk=np.inf), v_start=v_start)
    for j in (1e13, 1e100, 1e300):
        huge = ptp(robot, q0, q1, Limits(jerk=j), v_start=v_start)
        assert huge.duration == inf.duration
        t = np.linspace(0.0, inf.duration, 101)
        np.testing.assert_array_equal(huge.sample(t)[0], inf.sample(t)[0])
    # below the threshold a large jerk is a real (and feasible) jerk limit
    big = ptp(robot, q0, q1, Limits(jerk=1e9), v_start=v_start)
    assert inf.duration <= big.duration <= inf.duration + 1e-6


def _same_samples(a, b) -> None:
    t = np.linspace(-0.1, a.duration + 0.1, 997)
    for x, y in zip(a.sample(t), b.sample(t), strict=True):
        np.testing.assert_array_equal(x, y)
    assert a.duration == b.duration
    assert a.segments == b.segments
    if a.waypoint_times is None:
        assert b.waypoint_times is None
    else:
        np.testing.assert_array_equal(a.waypoint_times, b.waypoint_times)


@pytest.mark.parametrize("sampled_first", [False, True])
def test_trajectories_pickle_round_trip(sampled_first) -> None:
    import pickle

    from planner import through

    robot = models.ur5()
    W = np.array(
        [
            [0.0, -1.6, 1.4, -1.2, -1.5, 0.0],
            [0.8, -1.0, 0.8, -1.0, -1.2, 0.6],
            [1.5, -0.5, 0.4, -1.4, -1.0, 1.2],
        ]
    )
    trajs = [
        ptp(robot, W[0], W[1]),
        ptp(robot, W[0], W[1], v_start=np.full(6, 0.2)),
        through(robot, W),
        through(robot, W, jerk_limited=True),
    ]
    for tr in trajs:
        if sampled_first:
            tr.sample(0.3)
        back = pickle.loads(pickle.dumps(tr))
        _same_samples(tr, back)
