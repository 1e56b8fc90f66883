"""TOPP-RA output without discretisation chatter: q̈ (and torque) follow the optimum.

Oracles: the closed-form bang-bang profile of a single joint (one switch of q̈,
duration d/v + v/a) and, on the pick-and-place line segments, the envelope of
q̈ (its moving average over 5 % of the segment): the total variation of the
dense q̈ may exceed that of its envelope only by a bounded amount — a profile
that zig-zags between the limits over a few grid intervals does not.
"""

from __future__ import annotations

import numpy as np
import pytest

from planner import Limits, pick_and_place, ptp, through
from robots import models

ENVELOPE = 0.05  # moving-average window of the envelope, fraction of the segment
TV_EXCESS = 7.0  # allowed TV(q̈) - TV(envelope), in units of the joint's limit
# (the chattering forward pass gave ~14 on these segments, the optimum ~5: the
# in-interval ramps of piecewise-constant s̈ at 400 grid intervals)


def _pose(xyz):
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = xyz
    return T


def _tv_excess(qdd: np.ndarray, lim: np.ndarray) -> np.ndarray:
    m = qdd.shape[0]
    k = max(int(ENVELOPE * m), 1)
    ker = np.ones(k) / k
    env = np.stack(
        [
            np.convolve(np.pad(c, (k // 2, k - 1 - k // 2), mode="edge"), ker, "valid")
            for c in qdd.T
        ],
        axis=1,
    )
    tv = np.abs(np.diff(qdd, axis=0)).sum(axis=0)
    tv_env = np.abs(np.diff(env, axis=0)).sum(axis=0)
    return (tv - tv_env) / lim


@pytest.fixture(scope="module")
def pick_place():
    r = models.ur5()
    tr = pick_and_place(
        r, _pose((-0.50, 0.10, 0.15)), _pose((-0.25, -0.45, 0.15)), q_start=r.default_q
    )
    return r, tr


@pytest.mark.parametrize("label", ["descend", "lift", "lower", "retreat"])
def test_line_segments_of_pick_and_place_do_not_chatter(pick_place, label) -> None:
    robot, tr = pick_place
    seg = tr.segment(label)
    t = np.linspace(seg.start, seg.end, 4001)  # > 10 kHz on these 0.3 s lines
    q, qd, qdd = tr.sample(t)
    excess = _tv_excess(qdd, robot.alim)
    assert excess.max() <= TV_EXCESS, f"{label}: {excess.round(2)}"
    # the torque the controller must follow: same bound relative to its swing
    tau = np.array([robot.inverse_dynamics(*x) for x in zip(q, qd, qdd, strict=True)])
    swing = np.ptp(tau, axis=0) + 1e-9
    tex = _tv_excess(tau, swing)
    assert tex[:3].max() <= TV_EXCESS, f"{label}: torque {tex.round(2)}"
    # and the limits still hold on the dense samples
    assert (np.abs(qdd) <= robot.alim * (1 + 1e-6)).all()
    assert (np.abs(qd) <= robot.vlim * (1 + 1e-6)).all()


def test_single_joint_profile_switches_once_like_the_bang_bang_optimum() -> None:
    # the time-optimal rest-to-rest motion of one joint is +a, (cruise at v), -a:
    # q̈ changes sign once. Riding the velocity limit used to make the greedy
    # forward pass alternate (q̈ switching sign ~20 times during the cruise).
    robot = models.planar_2r()
    W = np.array([[0.0, 0.3], [0.4, 0.3], [1.0, 0.3]])
    v, a = 1.0, 2.0
    t_star = 1.0 / v + v / a
    for grid in ({}, {"n_grid": 400}):  # the default grid and a finer one
        traj = through(robot, W, Limits(velocity=v, acceleration=a), **grid)
        assert t_star * (1 - 1e-9) <= traj.duration
        if grid:
            # O(1/n_grid) conservative (piecewise-constant s̈): 1.5 % at 400
            assert traj.duration <= t_star * 1.015
        t = np.linspace(0.0, traj.duration, 8001)
        _, qd, qdd = traj.sample(t)
        acc = qdd[:, 0]
        sgn = np.sign(acc[np.abs(acc) > 0.01 * a])
        switches = int(np.sum(sgn[1:] != sgn[:-1]))
        assert switches <= 2
        # the cruise at the velocity limit is reached (the case the chatter hit)
        assert (np.abs(qd[:, 0]) > 0.99 * v).mean() > 0.2


def _steps_bounded(traj, robot, dt: float) -> None:
    """Per-sample changes of q̇ and q̈ at rate 1/dt are bounded by limit·dt."""
    t = np.arange(0.0, traj.duration + dt, dt)
    _, qd, qdd = traj.sample(t)
    dqd = np.abs(np.diff(qd, axis=0))
    dqdd = np.abs(np.diff(qdd, axis=0))
    # mean-value theorem: a change over dt is at most (max |derivative|)·dt;
    # a velocity or acceleration step would show as one sample far above it
    assert (dqd <= robot.alim * dt * (1 + 1e-6)).all(), dqd.max(axis=0)
    assert (dqdd <= robot.jlim * dt * (1 + 1e-6)).all(), dqdd.max(axis=0)


def test_jerk_limited_motions_never_step_in_velocity_or_acceleration() -> None:
    robot = models.ur5()  # finite alim and jlim
    rng = np.random.default_rng(21)
    dt = 1e-4  # 10 kHz
    for _ in range(3):
        q0, q1 = rng.uniform(-2.0, 2.0, (2, 6))
        _steps_bounded(ptp(robot, q0, q1), robot, dt)
        _steps_bounded(ptp(robot, q0, q1, v_start=np.full(6, 0.3)), robot, dt)
    W = rng.uniform(-2.0, 2.0, (5, 6))
    traj = through(robot, W, Limits(torque=np.inf), jerk_limited=True)
    _steps_bounded(traj, robot, dt)
