"""planner.topp speed paths: each against the full formulation or dense sampling."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from planner import Limits
from planner.limits import resolve
from planner.spline import JointPath
from planner.topp import topp
from robots import models

V = np.array([3.0, 2.5, 3.0, 3.5, 3.5, 4.0])
A = np.array([15.0, 12.0, 15.0, 20.0, 20.0, 25.0])
TAU = np.array([60.0, 60.0, 30.0, 6.0, 6.0, 6.0])


def _paths(seed, count, torque=False):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        W = rng.uniform(-2.0, 2.0, (8, 6))
        if torque:
            W[:, 1] = rng.uniform(-2.5, -0.6, 8)
        out.append(JointPath(W))
    return out


@pytest.mark.parametrize("torque", [False, True])
def test_dropping_implied_velocity_rows_leaves_the_solution_unchanged(
    monkeypatch, torque
) -> None:
    robot = models.ur5()
    lim = resolve(
        Limits(velocity=V, acceleration=A, torque=TAU if torque else np.inf), robot
    )
    solve_mod = sys.modules["planner.topp.solve"]
    for path in _paths(21, 3, torque):
        kw = {"robot": robot if torque else None, "n_grid": 150}
        fast = topp(path, lim, **kw)
        with monkeypatch.context() as m:
            # the full formulation: every interior velocity row imposed
            m.setattr(solve_mod, "implied_rows", lambda xvel, xvel_mid: xvel_mid)
            full = topp(path, lim, **kw)
        np.testing.assert_allclose(fast.x, full.x, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(fast.u, full.u, rtol=1e-12, atol=1e-9)
        assert fast.iterations == full.iterations


def _rnea(robot, q, qd, qdd):
    """τ (m, n) by one ``pin.rnea`` per sample on the robot's model (the oracle)."""
    import pinocchio as pin

    data = robot.model.createData()
    return np.array(
        [pin.rnea(robot.model, data, *x) for x in zip(q, qd, qdd, strict=True)]
    )


@pytest.mark.parametrize("n_grid", [40, 120, 250])
def test_limits_hold_between_grid_points_on_coarse_grids(n_grid) -> None:
    # acceleration is imposed at the interval ends only, torque at three
    # fractions: whatever lies between is the continuous check's to catch
    from planner import through

    robot = models.ur5()
    tol = 1e-6
    for k, path in enumerate(_paths(30 + n_grid, 2, torque=True)):
        torque = TAU if k else np.inf
        lim = Limits(velocity=V, acceleration=A, torque=torque)
        traj = through(robot, path.waypoints, lim, n_grid=n_grid)
        fine = through(robot, path.waypoints, lim, n_grid=2000).duration
        # piecewise-constant s̈ loses O(1/n_grid) of the time (≈ 4.5 / n_grid
        # relative on such paths), and no grid can beat the fine one by more
        # than the fine grid's own loss
        assert fine * (1 - 5 / 2000) <= traj.duration <= fine * (1 + 6 / n_grid)
        t = np.linspace(0.0, traj.duration, int(traj.duration * 20000) + 1)
        q, qd, qdd = traj.sample(t)
        assert (np.abs(qd) <= V * (1 + tol)).all()
        assert (np.abs(qdd) <= A * (1 + tol)).all()
        if k:
            tau = _rnea(robot, q[::4], qd[::4], qdd[::4])
            assert (np.abs(tau) <= TAU * (1 + tol)).all()


def test_lazy_line_sets_give_the_eager_solution(monkeypatch) -> None:
    # the backward pass builds some line sets only when a stage needs them; built
    # eagerly (the reference) the solution must be the same, tightening included
    robot = models.ur5()
    lim = resolve(Limits(velocity=V, acceleration=A, torque=TAU), robot)
    check_mod = sys.modules["planner.topp.check"]
    monkeypatch.setattr(check_mod, "TAU_CURVATURE_GAIN", 0.0)
    monkeypatch.setattr(check_mod, "ACC_CURVATURE_GAIN", 0.0)
    stages_mod = sys.modules["planner.topp.stages"]
    built = []
    lines = stages_mod.Stages.lines
    monkeypatch.setattr(
        stages_mod.Stages, "lines", lambda st, k: built.append(k) or lines(st, k)
    )
    lazy_built = set()
    for path in _paths(41, 3, torque=True):
        built.clear()
        lazy = topp(path, lim, robot=robot, n_grid=120)
        lazy_built |= set(built)
        with monkeypatch.context() as m:
            m.setattr(stages_mod, "_LAZY", ())
            eager = topp(path, lim, robot=robot, n_grid=120)
        np.testing.assert_array_equal(lazy.x, eager.x)
        np.testing.assert_array_equal(lazy.u, eager.u)
        assert lazy.iterations == eager.iterations
    assert {"lw1", "up2", "lw2"} <= lazy_built  # the lazy builds did happen


def test_torque_check_ratio_bounds_dense_sampling_of_each_interval() -> None:
    # the check samples 4 fractions and refines near the limit; an independent
    # oracle: the path from JointPath.evaluate, s̈ and ṡ² of the solution, and one
    # pin.rnea per point at 201 fractions of every interval near its limit
    from planner.topp.check import Checker
    from planner.topp.dynamics import BatchDynamics

    robot = models.ur5()
    lim = resolve(Limits(velocity=3.0, acceleration=30.0, torque=TAU), robot)
    dyn = BatchDynamics(robot)
    near = 0
    for path in _paths(51, 2, torque=True):
        res = topp(path, lim, robot=robot, n_grid=80)
        ch = Checker(path, res.s, lim.velocity, lim.acceleration, lim.torque, dyn)
        ch.terms = dyn.path_terms(*path.evaluate(res.s))
        reported = ch.ratios(res.x, res.u).torque
        f = np.linspace(0.0, 1.0, 201)
        for i in np.flatnonzero(reported > 0.99):
            s = res.s[i] + f * (res.s[i + 1] - res.s[i])
            x = res.x[i] + 2.0 * res.u[i] * (s - res.s[i])
            q, dq, ddq = path.evaluate(s)
            # inside the interval: its own piece (the end point may use the next)
            qd = dq * np.sqrt(np.maximum(x, 0.0))[:, None]
            qdd = dq * res.u[i] + ddq * x[:, None]
            tau = _rnea(robot, q, qd, qdd)
            dense = (np.abs(tau) / TAU).max()
            assert dense <= reported[i] + 1e-9, (i, dense, reported[i])
            near += 1
    assert near >= 10
