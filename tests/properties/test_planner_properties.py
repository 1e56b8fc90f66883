"""Randomised stress of the time parameterisations ``ptp`` and ``through`` (issue 8).

Random per-joint limits (velocity, acceleration, jerk; torque on the 2R arm) and
random start/goal configurations or 2–6 waypoints inside ``robot.qlim`` on the
catalog UR5 and planar 2R. Each trajectory is sampled densely (``SAMPLE_DT`` =
1 ms or finer) and checked against its limits with ``LIMIT_RTOL`` relative slack:

* velocity and acceleration from :meth:`Trajectory.sample` (exact derivatives);
* jerk by finite differences of the sampled acceleration — by the mean-value
  theorem a difference quotient of a continuous, piecewise-C¹ acceleration never
  exceeds the largest |jerk| on its interval, so this is a valid (not a smoothed)
  check — wherever jerk is limited (``ptp``, ``through(..., jerk_limited=True)``);
* torque from ``robot.inverse_dynamics`` on the samples where torque is limited
  (``through`` without ``jerk_limited``).

The worst relative overshoot ``max(|x| / limit) − 1`` of every checked motion is
recorded in :data:`OVERSHOOTS`; the last test asserts on it and prints it (``-s``).
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

from planner import InfeasibleTrajectory, Limits, ptp, through
from robots import models

from . import strategies

LIMIT_RTOL = 1e-6  # allowed relative overshoot of any limit (issue 8)
SAMPLE_DT = 1e-3  # dense sampling step [s] (>= 1 kHz)
MIN_SAMPLES = 2000  # at least this many samples per motion, whatever its length
BOUNDARY_ATOL = 0.0  # boundary states are stored and returned exactly
WAYPOINT_ATOL = 1e-9  # |q(t_k) - W_k| at the reported waypoint time [rad]
DURATION_RTOL_PTP = 1e-9  # tighter limits: ruckig durations are exact optima
DURATION_RTOL_TOPP = 1e-6  # tighter limits: TOPP on the same grid, solver tol 1e-6
MIN_WAYPOINT_GAP = 0.05
QLIM_ATOL = 1e-9  # the motion may leave robot.qlim by at most this [rad]  # consecutive waypoints at least this far apart [rad]

ROBOTS = {"ur5": models.ur5(), "planar_2r": models.planar_2r()}

#: (test, robot, quantity, worst relative overshoot, example) of every check
OVERSHOOTS: list[tuple[str, str, str, float, str]] = []


def bounded(max_examples: int) -> settings:
    # no shrinking: one TOPP example costs up to ~1 s and the failure message
    # already carries the full example (limits and waypoints, 17 digits)
    return strategies.bounded(
        max_examples,
        shrink=False,
        suppress=(HealthCheck.too_slow, HealthCheck.filter_too_much),
    )


fin = strategies.finite


# ------------------------------------------------------------- strategies
@st.composite
def limit_sets(draw: st.DrawFn, n: int, *, torque: bool = False) -> Limits:
    """Per-joint velocity [0.3, 4] rad/s, acceleration [0.5, 30], jerk [5, 500]."""
    vel = [draw(fin(0.3, 4.0)) for _ in range(n)]
    acc = [draw(fin(0.5, 30.0)) for _ in range(n)]
    jerk = [draw(fin(5.0, 500.0)) for _ in range(n)]
    tau = [draw(fin(25.0, 80.0)) for _ in range(n)] if torque else None
    return Limits(velocity=vel, acceleration=acc, jerk=jerk, torque=tau)


@st.composite
def configurations(draw: st.DrawFn, robot) -> np.ndarray:
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    return np.array(
        [draw(fin(float(a), float(b))) for a, b in zip(lo, hi, strict=True)]
    )


@st.composite
def cases(draw: st.DrawFn, *, waypoints: bool, torque_2r: bool = False):
    name = draw(st.sampled_from(sorted(ROBOTS)))
    robot = ROBOTS[name]
    lim = draw(limit_sets(robot.n, torque=torque_2r and name == "planar_2r"))
    m = draw(st.integers(2, 6)) if waypoints else 2
    W = np.array([draw(configurations(robot)) for _ in range(m)])
    gaps = np.linalg.norm(np.diff(W, axis=0), axis=1)
    assume(gaps.min() > MIN_WAYPOINT_GAP)
    return name, robot, lim, W


# ------------------------------------------------------------------ checks
def dense_times(duration: float) -> np.ndarray:
    k = max(MIN_SAMPLES, int(math.ceil(duration / SAMPLE_DT)))
    return np.linspace(0.0, duration, k + 1)


def worst_ratio(x: np.ndarray, limit: np.ndarray) -> float:
    """max over samples and joints of |x| / limit − 1 (limited joints only)."""
    finite = np.isfinite(limit)
    if not finite.any():
        return -math.inf
    return float((np.abs(x[:, finite]) / limit[finite]).max() - 1.0)


def check_limits(traj, case, *, jerk: bool, torque: bool, test: str):
    """Assert every limited quantity stays within LIMIT_RTOL; record the worst.

    ``case`` is ``(name, robot, lim, W)`` as drawn by :func:`cases`.
    """
    name, robot, lim, W = case
    example = describe(name, lim, W)
    r = lim.resolve(robot)
    t = dense_times(traj.duration)
    q, qd, qdd = traj.sample(t)
    assert np.isfinite(q).all() and np.isfinite(qd).all() and np.isfinite(qdd).all()
    found = {
        "velocity": worst_ratio(qd, r.velocity),
        "acceleration": worst_ratio(qdd, r.acceleration),
    }
    if jerk:
        fd_jerk = np.diff(qdd, axis=0) / np.diff(t)[:, None]
        found["jerk"] = worst_ratio(fd_jerk, r.jerk)
    if torque and np.isfinite(r.torque).any():
        tau = np.array(
            [
                robot.inverse_dynamics(a, b, c)
                for a, b, c in zip(q, qd, qdd, strict=True)
            ]
        )
        found["torque"] = worst_ratio(tau, r.torque)
    for quantity, value in found.items():
        OVERSHOOTS.append((test, name, quantity, value, example))
        print(f"{test} {name} {quantity}: worst relative overshoot {value:+.3e}")
    bad = {k: v for k, v in found.items() if v > LIMIT_RTOL}
    assert not bad, f"limits exceeded beyond {LIMIT_RTOL:g} relative: {bad}; {example}"
    return q


def position_excess(q, robot) -> float:
    """Largest distance [rad] by which the samples leave ``robot.qlim`` (<= 0: inside)."""
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    return float(max((lo - q).max(), (q - hi).max()))


def check_clamping_and_boundaries(traj, q_first, q_last):
    T = traj.duration
    assert math.isfinite(T) and T > 0.0
    q0, qd0, qdd0 = traj.sample(0.0)
    q1, qd1, qdd1 = traj.sample(T)
    np.testing.assert_allclose(q0, q_first, rtol=0, atol=BOUNDARY_ATOL)
    np.testing.assert_allclose(q1, q_last, rtol=0, atol=BOUNDARY_ATOL)
    for v in (qd0, qdd0, qd1, qdd1):  # motions start and end at rest
        np.testing.assert_array_equal(v, 0.0)
    for t_out, ref in (
        (-1.0, (q0, qd0, qdd0)),
        (-1e-12, (q0, qd0, qdd0)),
        (T + 1e-9, (q1, qd1, qdd1)),
        (T + 100.0, (q1, qd1, qdd1)),
    ):
        for got, want in zip(traj.sample(t_out), ref, strict=True):
            np.testing.assert_array_equal(got, want)
    Q, QD, QDD = traj.sample(np.array([-5.0, 0.0, 0.5 * T, T, 2 * T + 3]))
    for arr, a, b in ((Q, q0, q1), (QD, qd0, qd1), (QDD, qdd0, qdd1)):
        np.testing.assert_array_equal(arr[0], a)
        np.testing.assert_array_equal(arr[1], a)
        np.testing.assert_array_equal(arr[3], b)
        np.testing.assert_array_equal(arr[4], b)


def describe(name, lim, W) -> str:
    def fmt(x):
        if x is None:
            return "robot's"
        return np.array2string(np.asarray(x, float), precision=17, separator=",")

    return (
        f"robot={name} velocity={fmt(lim.velocity)} acceleration={fmt(lim.acceleration)} "
        f"jerk={fmt(lim.jerk)} torque={lim.torque} waypoints={fmt(W)}"
    )


def check_waypoints(traj, W):
    times = traj.waypoint_times
    assert times is not None and len(times) == W.shape[0], traj.metadata
    times = np.asarray(times)
    assert times[0] == 0.0 and abs(times[-1] - traj.duration) <= 1e-12 * traj.duration
    assert np.all(np.diff(times) > 0)
    Q, _, _ = traj.sample(times)
    np.testing.assert_allclose(Q, W, rtol=0, atol=WAYPOINT_ATOL)
    # independently of the metadata: the dense trajectory comes within the sampling
    # resolution of every waypoint (|q̇| ≤ v, so the grid misses it by ≤ v·dt/2)
    t = dense_times(traj.duration)
    Qd, _, _ = traj.sample(t)
    step = float(np.max(np.diff(t)))
    vmax = float(np.max(np.abs(traj.sample(t)[1])))
    for k, w in enumerate(W):
        gap = np.abs(Qd - w).max(axis=1).min()
        assert gap <= 0.5 * step * vmax + WAYPOINT_ATOL, (k, gap)


def tightened(lim: Limits, k: float, which: str) -> Limits:
    def sc(x, field):
        return (
            None
            if x is None
            else (list(np.asarray(x) * k) if which in ("all", field) else x)
        )

    return Limits(
        velocity=sc(lim.velocity, "velocity"),
        acceleration=sc(lim.acceleration, "acceleration"),
        jerk=sc(lim.jerk, "jerk"),
        torque=lim.torque,
    )


# ------------------------------------------------------------------- ptp
@bounded(300)
@given(cases(waypoints=False))
def test_ptp_never_exceeds_velocity_acceleration_or_jerk_limits(case):
    name, robot, lim, W = case
    traj = ptp(robot, W[0], W[1], lim)
    check_clamping_and_boundaries(traj, W[0], W[1])
    q = check_limits(traj, case, jerk=True, torque=False, test="ptp")
    # rest to rest, ruckig's profile is monotone per joint: it stays between the ends
    assert position_excess(q, robot) <= QLIM_ATOL


@bounded(150)
@given(
    cases(waypoints=False),
    fin(0.2, 1.0),
    st.sampled_from(["all", "velocity", "acceleration", "jerk"]),
)
def test_ptp_tighter_limits_never_give_a_shorter_duration(case, k, which):
    name, robot, lim, W = case
    base = ptp(robot, W[0], W[1], lim).duration
    tight = ptp(robot, W[0], W[1], tightened(lim, k, which)).duration
    assert math.isfinite(tight) and tight > 0
    assert tight >= base * (1 - DURATION_RTOL_PTP), (base, tight, k, which)


# --------------------------------------------------------------- through
def spline_excess(robot, W) -> float:
    """How far an independent clamped chord-length cubic spline leaves qlim [rad]."""
    step = np.linalg.norm(np.diff(W, axis=0), axis=1)
    knots = np.concatenate([[0.0], np.cumsum(step)])
    q = CubicSpline(knots, W, bc_type="clamped")(np.linspace(0, knots[-1], 20001))
    return position_excess(q, robot)


def through_or_certified_qlim_infeasible(robot, W, lim, **kw):
    """Return ``through(...)``, or None after checking a qlim refusal is justified.

    Waypoints inside qlim can still give a smooth path that overshoots a joint
    stop between them; ``through`` must then refuse with InfeasibleTrajectory
    naming the joint. The refusal is checked against an independent spline (the
    TOPP path) or, for the jerk-limited chain, against the values it reports.
    """
    try:
        return through(robot, W, lim, **kw)
    except InfeasibleTrajectory as err:
        msg = str(err)
        assert "leaves robot.qlim on joint" in msg, msg
        j = err.joint
        if "smooth path" in msg:
            assert spline_excess(robot, W) > 0.0, msg
        else:
            lo, hi = (
                float(v) for v in msg.split("reaches [")[1].split("]")[0].split(",")
            )
            assert lo < robot.qlim[j, 0] or hi > robot.qlim[j, 1], msg
        return None


def check_through(case, *, jerk_limited: bool, test: str) -> None:
    """Check ``through`` on a drawn case: ends, waypoints and limits.

    Jerk is checked on the jerk-limited chain, torque on the TOPP motion; a
    justified qlim refusal discards the example.
    """
    name, robot, lim, W = case
    traj = through_or_certified_qlim_infeasible(
        robot, W, lim, jerk_limited=jerk_limited
    )
    assume(traj is not None)
    check_clamping_and_boundaries(traj, W[0], W[-1])
    check_waypoints(traj, W)
    check_limits(traj, case, jerk=jerk_limited, torque=not jerk_limited, test=test)


@bounded(100)
@given(cases(waypoints=True, torque_2r=True))
def test_through_never_exceeds_velocity_acceleration_or_torque_limits(case):
    check_through(case, jerk_limited=False, test="through")


@bounded(60)
@given(cases(waypoints=True))
def test_through_jerk_limited_never_exceeds_velocity_acceleration_or_jerk(case):
    check_through(case, jerk_limited=True, test="through_jerk")


@bounded(50)
@given(
    cases(waypoints=True, torque_2r=True),
    fin(0.3, 1.0),
    st.sampled_from(["all", "velocity", "acceleration"]),
)
def test_through_tighter_limits_never_give_a_shorter_duration(case, k, which):
    name, robot, lim, W = case
    first = through_or_certified_qlim_infeasible(robot, W, lim)
    assume(first is not None)
    base = first.duration
    tight = through(robot, W, tightened(lim, k, which)).duration
    assert math.isfinite(tight) and tight > 0
    assert tight >= base * (1 - DURATION_RTOL_TOPP), (
        base,
        tight,
        k,
        which,
        describe(name, lim, W),
    )


#: A joint at its limit in the middle waypoint: the cubic spline overshoots qlim.
PLANAR_AT_LIMIT = (
    "planar_2r",
    ROBOTS["planar_2r"],
    Limits(),
    np.array([[0.0, 0.0], [3.0, 0.5], [3.14159, 1.0], [0.0, 1.5]]),
)


@bounded(30)
@example(PLANAR_AT_LIMIT, False)
@example(PLANAR_AT_LIMIT, True)
@given(cases(waypoints=True), st.booleans())
def test_through_stays_inside_joint_position_limits(case, jerk_limited):
    # waypoints inside qlim must give a motion inside qlim (a robot cannot follow a
    # path through its joint stops), whatever the interpolant does between them
    name, robot, lim, W = case
    traj = through_or_certified_qlim_infeasible(
        robot, W, lim, jerk_limited=jerk_limited
    )
    if traj is None:
        return
    q, _, _ = traj.sample(dense_times(traj.duration))
    excess = position_excess(q, robot)
    assert excess <= QLIM_ATOL, (
        f"through(jerk_limited={jerk_limited}) leaves robot.qlim by {excess:.3e} rad; "
        f"{describe(name, lim, W)}"
    )


# --------------------------------------------------------------- summary
def _fallback_stress() -> None:
    """Run a few seeded cases when this test runs alone (OVERSHOOTS empty)."""
    rng = np.random.default_rng(8)
    for name, robot in ROBOTS.items():
        n = robot.n
        lim = Limits(
            velocity=rng.uniform(0.3, 4.0, n),
            acceleration=rng.uniform(0.5, 30.0, n),
            jerk=rng.uniform(5.0, 500.0, n),
        )
        W = rng.uniform(robot.qlim[:, 0], robot.qlim[:, 1], (4, n))
        case = (name, robot, lim, W)
        traj = ptp(robot, W[0], W[1], lim)
        check_limits(traj, case, jerk=True, torque=False, test="ptp")
        traj = through(robot, W, lim)
        check_limits(traj, case, jerk=False, torque=True, test="through")


def test_worst_limit_overshoot_is_within_tolerance():
    if not OVERSHOOTS:
        _fallback_stress()
    assert OVERSHOOTS
    worst = max(OVERSHOOTS, key=lambda r: r[3])
    by_quantity = {}
    for test, _name, quantity, value, _ in OVERSHOOTS:
        key = (test, quantity)
        by_quantity[key] = max(by_quantity.get(key, -math.inf), value)
    print(
        f"\n{len(OVERSHOOTS)} limit checks; worst relative overshoot per (test, quantity):"
    )
    for (test, quantity), value in sorted(by_quantity.items()):
        print(f"  {test:13s} {quantity:12s} {value:+.3e}")
    print(f"worst: {worst[3]:+.3e} ({worst[0]}, {worst[1]}, {worst[2]}); {worst[4]}")
    assert worst[3] <= LIMIT_RTOL, worst
