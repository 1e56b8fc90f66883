"""Tests of planner.ik_step: the QP differential-IK step."""

import math

import numpy as np
import pytest

from planner import Limits, ik_step
from robots import ArmtrackError, models

SOLVERS = ["osqp", "daqp"]


@pytest.mark.parametrize("solver", SOLVERS)
def test_unconstrained_step_is_the_pseudo_inverse_step(solver):
    robot = models.ur5()
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(-2, 2, 6)
        xi = rng.normal(0, 0.1, 6)
        dt = 0.01
        res = ik_step(robot, q, xi, dt, damping=0.0, solver=solver)
        J = robot.jacobian(q)
        np.testing.assert_allclose(res.dq, np.linalg.pinv(J) @ xi * dt, atol=1e-7)
        np.testing.assert_allclose(res.twist, xi, atol=1e-5)
        np.testing.assert_allclose(res.q_next, q + res.dq, atol=0)
        assert not res.clipped


@pytest.mark.parametrize("solver", SOLVERS)
def test_position_and_velocity_limits_hold(solver):
    robot = models.panda()
    lim = robot.qlim
    rng = np.random.default_rng(1)
    vmax = np.full(7, 0.5)
    dt = 0.05
    for _ in range(15):
        q = rng.uniform(lim[:, 0], lim[:, 1])
        q[rng.integers(7)] = lim[rng.integers(7), 1]  # some joint at a limit
        q = np.clip(q, lim[:, 0], lim[:, 1])
        xi = rng.normal(0, 2.0, 6)  # too fast: limits must bind
        res = ik_step(robot, q, xi, dt, Limits(velocity=vmax), solver=solver)
        assert np.all(res.q_next >= lim[:, 0]) and np.all(res.q_next <= lim[:, 1])
        assert np.all(np.abs(res.dq) <= vmax * dt + 1e-15)
        assert np.isfinite(res.sigma_min)


def test_redundant_arm_tracks_the_twist_and_raises_manipulability():
    robot = models.panda()
    q = robot.default_q + np.array([0.3, 0.2, -0.4, 0.1, 0.5, -0.2, 0.1])
    xi = np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0])
    dt = 0.01
    with_ns = ik_step(robot, q, xi, dt, damping=1e-4, secondary_gain=5.0)
    without = ik_step(robot, q, xi, dt, damping=1e-4, secondary_gain=0.0)
    np.testing.assert_allclose(with_ns.twist, xi, atol=1e-4)
    np.testing.assert_allclose(without.twist, xi, atol=1e-4)

    def w(qq):
        J = robot.jacobian(qq)
        return math.sqrt(np.linalg.det(J @ J.T))

    assert w(with_ns.q_next) > w(without.q_next)


def test_step_at_a_singularity_is_finite():
    robot = models.elbow_6dof()
    q = np.array([0.3, 0.5, -1.0, 0.2, 0.0, 0.1])
    res = ik_step(robot, q, np.array([0, 0, 0, 1.0, 0, 0]), 0.01)
    assert np.isfinite(res.dq).all()
    assert res.sigma_min < 1e-9
    assert np.all(np.abs(res.dq) <= robot.vlim * 0.01 + 1e-15)


def test_bad_input_raises():
    robot = models.ur5()
    q = robot.default_q
    with pytest.raises(ArmtrackError, match="twist must be a vector of length 6"):
        ik_step(robot, q, np.zeros(3), 0.01)
    with pytest.raises(ArmtrackError, match="dt must be > 0"):
        ik_step(robot, q, np.zeros(6), 0.0)
    with pytest.raises(ArmtrackError, match="q must be finite"):
        ik_step(robot, np.full(6, np.nan), np.zeros(6), 0.01)
    with pytest.raises(ArmtrackError, match="solver must be one of"):
        ik_step(robot, q, np.zeros(6), 0.01, solver="nope")
    with pytest.raises(ArmtrackError, match="limits must be a planner.Limits"):
        ik_step(robot, q, np.zeros(6), 0.01, limits=3)


def test_osqp_stall_near_a_singularity_falls_back_to_bounded_least_squares():
    # elbow- and wrist-singular at once: osqp stops at its iteration limit on this
    # box-constrained least squares; the step must still solve it, within bounds,
    # and agree with an independent bounded least-squares solve (scipy BVLS).
    from scipy.optimize import lsq_linear

    robot = models.elbow_6dof()
    q = np.array(
        [
            -2.101642107359294,
            1.7757303941790328,
            1e-06,
            -5e-324,
            6.135101783969414e-175,
            -0.46495051008809485,
        ]
    )
    twist = np.array(
        [
            -1.8385108319427994,
            -0.99999,
            -1.5612473375964608,
            -1.8385108319427994,
            0.0,
            -0.46495051008809485,
        ]
    )
    dt = 0.029474
    res = ik_step(robot, q, twist, dt, damping=0.0)
    vmax = robot.vlim
    assert np.all(np.abs(res.dq) <= vmax * dt * (1 + 1e-9))
    assert np.all(res.q_next >= robot.qlim[:, 0]) and np.all(
        res.q_next <= robot.qlim[:, 1]
    )
    J = robot.jacobian(q)
    lb = np.maximum(robot.qlim[:, 0] - q, -vmax * dt)
    ub = np.minimum(robot.qlim[:, 1] - q, vmax * dt)
    lam = 1e-6
    ref = lsq_linear(
        np.vstack([J, lam * np.eye(6)]),
        np.concatenate([twist * dt, np.zeros(6)]),
        bounds=(lb, ub),
        method="bvls",
        tol=1e-12,
    ).x
    cost = lambda x: np.sum((J @ x - twist * dt) ** 2)  # noqa: E731
    assert cost(res.dq) <= cost(ref) + 1e-9
