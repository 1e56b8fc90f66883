"""Randomised properties of ``planner.ik`` and ``planner.ik_step`` (issue 8).

On the catalog UR5, elbow arm with spherical wrist, Panda and planar 2R:

* random targets — FK of random in-limit configurations (reachable) and random
  poses anywhere in a box of 1.5× the arm's reach (often unreachable): ``ik``
  terminates within its time budget, returns finite numbers, a ``q`` inside
  ``robot.qlim``, and reports success only when an independent FK check of
  ``res.q`` meets the requested tolerances;
* near-singular stress — configurations within 1e-7 of a wrist (θ5 = 0),
  stretched-elbow (θ3 = 0) or stretched 2R (q2 = 0) singularity: one ``ik`` step
  moves no joint by more than the documented ``max_step`` (∞-norm), and
  ``ik_step`` returns finite steps with ``|Δq| ≤ v_max · dt`` and ``q + Δq``
  inside ``qlim``.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pinocchio as pin
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st

from planner import Limits, ik, ik_step
from robots import models

from . import strategies

NEAR = 1e-7  # distance of the stressed joint from its singular value [rad]
BUDGET_S = 0.5  # time_budget given to ik [s]
BUDGET_SLACK_S = 0.25  # ik checks its budget "every few iterations": allowed overrun
# Overrun allowed past a tight budget [s]: one iteration is ~20 µs, but the process
# can be descheduled on a loaded 2-core CI machine. 100 000 restarts without a
# budget take >= 2 s, so budget + 0.1 s still proves the budget is what stops ik.
TIGHT_SLACK_S = 0.1
DEFAULT_CALL_MAX_S = 3.0  # ik without a budget (30 iterations x 11 starts) [s]
FK_CHECK_SLACK = 1e-12  # slack on the independent success check (rounding) [m, rad]
ERROR_REPORT_ATOL = 1e-9  # res.pos_error / rot_error vs the recomputed errors
STEP_ATOL = 1e-12  # |Δq| bound slack (rounding of q + Δq − q) [rad]

ROBOTS = {
    "ur5": models.ur5(),
    "elbow_6dof": models.elbow_6dof(),
    "panda": models.panda(),
    "planar_2r": models.planar_2r(),
}


def _reach(robot) -> float:
    rng = np.random.default_rng(0)
    pts = np.array([robot.fk(robot.random_q(rng))[:3, 3] for _ in range(300)])
    return float(np.linalg.norm(pts - robot.base[:3, 3], axis=1).max())


REACH = {name: _reach(r) for name, r in ROBOTS.items()}
STATS = {"calls": 0, "success": 0, "reachable_calls": 0, "reachable_success": 0}


def bounded(max_examples: int) -> settings:
    # no shrinking: examples print in full
    return strategies.bounded(
        max_examples, shrink=False, suppress=(HealthCheck.too_slow,)
    )


fin = strategies.finite


@st.composite
def rotations(draw: st.DrawFn) -> np.ndarray:
    w = np.array([draw(fin(-1.0, 1.0)) for _ in range(4)])
    if np.linalg.norm(w) < 1e-3:
        return np.eye(3)
    w = w / np.linalg.norm(w)
    return pin.Quaternion(w[0], w[1], w[2], w[3]).toRotationMatrix()


@st.composite
def configurations(draw: st.DrawFn, robot) -> np.ndarray:
    lo, hi = robot.sampling_bounds()
    return np.array(
        [draw(fin(float(a), float(b))) for a, b in zip(lo, hi, strict=True)]
    )


@st.composite
def targets(draw: st.DrawFn, robot, name: str):
    """(target, reachable): FK of a random configuration, or a random pose."""
    if draw(st.booleans()):
        return robot.fk(draw(configurations(robot))), True
    T = np.eye(4)
    T[:3, :3] = draw(rotations())
    r = 1.5 * REACH[name]
    T[:3, 3] = robot.base[:3, 3] + [draw(fin(-r, r)) for _ in range(3)]
    if name == "planar_2r":
        T[2, 3] = 0.0
    return T, False


def pose_errors(robot, q, T):
    """Independent position and rotation errors over the robot's task rows."""
    rows = robot.task_rows if robot.task_rows is not None else tuple(range(6))
    F = robot.fk(q)
    lin = [r for r in rows if r < 3]
    pos = float(np.linalg.norm((T[:3, 3] - F[:3, 3])[lin])) if lin else 0.0
    if any(r >= 3 for r in rows):
        R = T[:3, :3] @ F[:3, :3].T
        cos = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
        rot = float(np.linalg.norm(pin.log3(R))) if cos > -0.99 else math.acos(cos)
    else:
        rot = 0.0
    return pos, rot


def check_result(robot, res, T, tol_pos, tol_rot):
    assert np.isfinite(res.q).all(), res
    assert res.q.shape == (robot.n,)
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    assert np.all(res.q >= lo) and np.all(res.q <= hi), (res.q, robot.qlim)
    for value in (res.pos_error, res.rot_error, res.sigma_min):
        assert math.isfinite(value), res
    assert isinstance(res.message, str) and res.message
    pos, rot = pose_errors(robot, res.q, T)
    if res.success:
        assert pos <= tol_pos + FK_CHECK_SLACK, (pos, tol_pos, res)
        assert rot <= tol_rot + FK_CHECK_SLACK, (rot, tol_rot, res)
    # the reported errors are those of the returned q
    assert abs(res.pos_error - pos) <= ERROR_REPORT_ATOL, (res.pos_error, pos)
    assert abs(res.rot_error - rot) <= ERROR_REPORT_ATOL, (res.rot_error, rot)


def joint_distance(robot, q1, q0):
    """|q1 − q0| per joint, modulo 2π on revolute joints whose range spans ≥ 2π.

    ik documents that it wraps those joints by multiples of 2π (instead of
    clipping), so a step across ±π lands on the other end of the range.
    """
    d = np.abs(np.asarray(q1) - np.asarray(q0))
    span = robot.qlim[:, 1] - robot.qlim[:, 0]
    wraps = np.array([t == "revolute" for t in robot.joint_types]) & (
        span >= 2 * math.pi
    )
    d[wraps] = np.abs(np.remainder(d[wraps] + math.pi, 2 * math.pi) - math.pi)
    return d


names = st.sampled_from(sorted(ROBOTS))
tolerances = st.sampled_from([1e-9, 1e-6, 1e-4, 1e-2])


# ---------------------------------------------------------- random targets
@bounded(400)
@given(st.data(), names, tolerances, tolerances, st.integers(0, 2**16))
def test_ik_terminates_in_budget_stays_in_limits_and_never_lies(
    data, name, tp, tr, seed
):
    robot = ROBOTS[name]
    T, reachable = data.draw(targets(robot, name))
    q0 = data.draw(st.one_of(st.none(), configurations(robot)))
    start = time.perf_counter()
    res = ik(robot, T, q0, tol_pos=tp, tol_rot=tr, seed=seed, time_budget=BUDGET_S)
    elapsed = time.perf_counter() - start
    assert elapsed < BUDGET_S + BUDGET_SLACK_S, f"ik took {elapsed:.3f} s ({name})"
    check_result(robot, res, T, tp, tr)
    STATS["calls"] += 1
    STATS["success"] += bool(res.success)
    if reachable:
        STATS["reachable_calls"] += 1
        STATS["reachable_success"] += bool(res.success)


@bounded(80)
@given(st.data(), names, st.integers(0, 2**16))
def test_ik_without_budget_finishes_in_seconds_on_unreachable_poses(data, name, seed):
    robot = ROBOTS[name]
    T = np.eye(4)
    T[:3, :3] = data.draw(rotations())
    direction = np.array([data.draw(fin(-1.0, 1.0)) for _ in range(3)]) + [1e-3, 0, 0]
    if name == "planar_2r":
        direction[2] = 0.0
    direction /= np.linalg.norm(direction)
    T[:3, 3] = robot.base[:3, 3] + direction * REACH[name] * data.draw(fin(1.2, 10.0))
    start = time.perf_counter()
    res = ik(robot, T, seed=seed)
    elapsed = time.perf_counter() - start
    assert elapsed < DEFAULT_CALL_MAX_S, f"ik took {elapsed:.3f} s ({name})"
    check_result(robot, res, T, 1e-6, 1e-6)
    assert not res.success  # beyond the sampled reach bound of the arm
    assert "reach" in res.message or "unreachable" in res.message, res.message


@bounded(20)
@given(st.data(), names, fin(0.005, 0.05))
def test_ik_honours_a_tight_time_budget_with_many_restarts(data, name, budget):
    # an unreachable pose and thousands of restarts: only the budget stops it
    robot = ROBOTS[name]
    T = np.eye(4)
    T[:3, :3] = data.draw(rotations())
    T[:3, 3] = robot.base[:3, 3] + [3.0 * REACH[name], 0.0, 0.0]
    start = time.perf_counter()
    res = ik(robot, T, restarts=100_000, max_iter=100, seed=0, time_budget=budget)
    elapsed = time.perf_counter() - start
    assert elapsed < budget + TIGHT_SLACK_S, (elapsed, budget, name)
    check_result(robot, res, T, 1e-6, 1e-6)
    assert not res.success


def test_ik_solves_most_reachable_targets():
    # a summary of the random-target test above (runs after it, in file order)
    if STATS["reachable_calls"] == 0:
        rng = np.random.default_rng(8)
        for robot in ROBOTS.values():
            for _ in range(5):
                T = robot.fk(robot.random_q(rng))
                res = ik(robot, T, seed=0, time_budget=BUDGET_S)
                check_result(robot, res, T, 1e-6, 1e-6)
                STATS["reachable_calls"] += 1
                STATS["reachable_success"] += bool(res.success)
    rate = STATS["reachable_success"] / STATS["reachable_calls"]
    print(f"\nik: {STATS} reachable success rate {rate:.2%}")
    assert rate >= 0.8, STATS


# ------------------------------------------------------ near-singular stress
#: (robot, joint index set to NEAR, kind)
SINGULAR = [
    ("ur5", 4, "wrist"),
    ("elbow_6dof", 4, "wrist"),
    ("ur5", 2, "elbow"),
    ("elbow_6dof", 2, "elbow"),
    ("planar_2r", 1, "elbow"),
]


@st.composite
def near_singular(draw: st.DrawFn):
    name, j, kind = draw(st.sampled_from(SINGULAR))
    robot = ROBOTS[name]
    q = draw(configurations(robot))
    q[j] = draw(st.sampled_from([NEAR, -NEAR, 0.0, 1e-6]))
    return name, robot, q, kind


@bounded(200)
@given(near_singular(), fin(1e-3, 1.0), st.integers(0, 2**16), st.data())
def test_one_ik_step_near_a_singularity_is_finite_and_within_max_step(
    case, max_step, seed, data
):
    name, robot, q, kind = case
    assert robot.singularity(q).sigma_min < 1e-5  # the stress is real
    # a target a small random twist away (which a singular J cannot follow exactly)
    T = robot.fk(q).copy()
    T[:3, 3] += [data.draw(fin(-0.05, 0.05)) for _ in range(3)]
    axis = np.array([data.draw(fin(-1.0, 1.0)) for _ in range(3)])
    T[:3, :3] = pin.exp3(0.2 * axis) @ T[:3, :3]
    if name == "planar_2r":
        T[2, 3] = 0.0
    res = ik(
        robot,
        T,
        q,
        max_iter=1,
        restarts=0,
        max_step=max_step,
        analytic_seed=False,
        seed=seed,
    )
    check_result(robot, res, T, 1e-6, 1e-6)
    step = joint_distance(robot, res.q, q).max()
    assert step <= max_step + STEP_ATOL, (step, max_step, kind, name)
    # and the full solve from there stays finite, in limits and honest
    full = ik(robot, T, q, seed=seed, time_budget=BUDGET_S)
    check_result(robot, full, T, 1e-6, 1e-6)


@bounded(200)
@given(
    near_singular(),
    fin(1e-3, 0.05),
    st.lists(fin(-2.0, 2.0), min_size=6, max_size=6),
    st.one_of(st.none(), fin(0.05, 3.0)),
    st.sampled_from([0.0, 1e-6, 1e-3, 0.1]),
)
def test_ik_step_near_a_singularity_respects_position_and_velocity_limits(
    case, dt, twist, vel, damping
):
    name, robot, q, kind = case
    limits = None if vel is None else Limits(velocity=vel)
    vmax = robot.vlim if vel is None else np.full(robot.n, vel)
    note(f"exact: robot={name} q={q.tolist()!r} twist={twist!r} dt={dt!r}")
    step = ik_step(robot, q, np.array(twist), dt, limits, damping=damping)
    for v in (step.dq, step.q_next, step.twist):
        assert np.isfinite(v).all(), step
    assert math.isfinite(step.sigma_min) and step.sigma_min < 1e-5
    assert np.all(np.abs(step.dq) <= vmax * dt + STEP_ATOL), (
        np.abs(step.dq),
        vmax * dt,
    )
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    assert np.all(step.q_next >= lo) and np.all(step.q_next <= hi)
    np.testing.assert_allclose(step.q_next, q + step.dq, rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        step.twist, robot.jacobian(q) @ step.dq / dt, rtol=1e-9, atol=1e-12
    )


@bounded(100)
@given(
    st.sampled_from(["ur5", "elbow_6dof", "planar_2r"]),
    fin(1e-3, 0.05),
    st.lists(fin(-5.0, 5.0), min_size=6, max_size=6),
    st.data(),
)
def test_ik_step_at_the_joint_limits_never_leaves_them(name, dt, twist, data):
    # start exactly on a joint stop: the step must not push further out
    robot = ROBOTS[name]
    q = data.draw(configurations(robot))
    j = data.draw(st.integers(0, robot.n - 1))
    side = data.draw(st.sampled_from([0, 1]))
    q[j] = robot.qlim[j, side]
    step = ik_step(robot, q, np.array(twist), dt)
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    assert np.isfinite(step.dq).all()
    assert np.all(step.q_next >= lo) and np.all(step.q_next <= hi)
    assert np.all(np.abs(step.dq) <= robot.vlim * dt + STEP_ATOL)


# ---------------------------------------------------- warm-started Cartesian lines
LINE_STEPS = 40  # samples of one line
LINE_FACTOR = 10.0  # allowed multiple of the first-order joint step
LINE_SLACK = 0.1  # [rad] added to it (the Newton iterate is not first order)
NEAR_BOUND = 1e-2  # joints this near a bound may be frozen by the limits [rad]


def _first_order_step(robot, q, T):
    """|Δq|∞ of the least-norm first-order step from q toward T, the larger of
    all joints free and the joints within ``NEAR_BOUND`` of a bound frozen."""
    F, J = robot.fk_and_jacobian(q)  # world-aligned Jacobian at the tool
    e = np.r_[T[:3, 3] - F[:3, 3], pin.log3(T[:3, :3] @ F[:3, :3].T)]
    step = float(np.abs(np.linalg.pinv(J) @ e).max())
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    at = (q <= lo + NEAR_BOUND) | (q >= hi - NEAR_BOUND)
    if at.any():
        J = J.copy()
        J[:, at] = 0.0
        step = max(step, float(np.abs(np.linalg.pinv(J) @ e).max()))
    return step


@bounded(60)
@given(st.sampled_from(["panda", "ur5"]), st.integers(0, 2**32 - 1))
def test_warm_started_ik_along_a_line_moves_with_the_step(name, seed):
    """Consecutive warm-started solutions along a straight tool line (up to
    0.1 m and 0.3 rad in 40 samples, starting near a joint bound) differ by at
    most a small multiple of the first-order joint step (mod 2π on wrapped
    joints) — never a jump across a joint's range."""
    robot = ROBOTS[name]
    rng = np.random.default_rng(seed)
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    s_lo, s_hi = robot.sampling_bounds()
    for _ in range(100):
        q = rng.uniform(s_lo, s_hi)
        j = int(rng.integers(robot.n))
        if hi[j] - lo[j] < 2 * math.pi:  # a limited joint starts near a bound
            margin = 0.05 * rng.random()
            q[j] = lo[j] + margin if rng.random() < 0.5 else hi[j] - margin
        if robot.singularity(q).sigma_min >= 0.05:
            break
    T0 = robot.fk(q)
    dp, w = rng.normal(size=3), rng.normal(size=3)
    dp *= 0.1 * rng.random() / np.linalg.norm(dp)
    w *= 0.3 * rng.random() / np.linalg.norm(w)
    for k in range(1, LINE_STEPS + 1):
        s = k / LINE_STEPS
        T = np.eye(4)
        T[:3, 3] = T0[:3, 3] + s * dp
        T[:3, :3] = pin.exp3(s * w) @ T0[:3, :3]
        allowed = LINE_FACTOR * _first_order_step(robot, q, T) + LINE_SLACK
        res = ik(robot, T, q, restarts=0, analytic_seed=False)
        if not res.success:
            break  # the line leaves the workspace or the limits here
        moved = float(joint_distance(robot, res.q, q).max())
        note(f"sample {k}: q {q.tolist()} -> {res.q.tolist()}")
        assert moved <= allowed, (k, moved, allowed, res.message)
        q = res.q
