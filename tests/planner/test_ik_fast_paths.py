"""Tests of the default case's shortcuts in planner.ik against the general code.

The default case (six rows, ``"error"`` damping) runs its first start without
the search machinery, checks a closed-form branch by FK on floats and picks the
nearest branch by one greedy pass; each is compared here with the general
search, pinocchio's ``log3`` and the all-branches closed form.
"""

import math

import numpy as np
import pinocchio as pin
import pytest

from planner import ik
from planner.ik.analytic import analytic_seeds
from planner.ik.attempt import AttemptResult
from planner.ik.kernel import check_exact
from planner.ik.nearest import nearest_branch
from planner.ik.problem import FULL_ROWS, Problem, joints_of
from planner.ik.result import PendingSigma
from planner.ik.seeds import first_seed, seeds
from planner.ik.solve import _result, _search, _tuning
from robots import models

ANGLE_ATOL = 1e-12  # check_exact's errors vs pinocchio's log3 / the FK difference


def _general(robot, T, q0, seed, restarts=10, analytic=True):
    """ik's result through the general search only (no first-start shortcut)."""
    policy, S = _tuning(1e-6, 1e-6, 30, 0.01, "error", 0.02, 1e-9, 0.05, 1.0)
    jn, near = joints_of(robot)
    P = Problem(robot, robot.data, T, FULL_ROWS, jn)
    analytic = analytic and robot.structure in ("elbow_spherical_wrist", "ur")
    first = first_seed(robot, P, q0, analytic, near)
    starts = seeds(robot, P, q0, restarts, seed, analytic, first)
    best, exact, counts = _search(P, S, policy, starts)
    ref = None if exact else (jn.default_q if q0 is None else q0)
    return _result(robot, P, S, best, ref, 0.01, counts, 0.0)


def _cases(robot, rng, k):
    q = robot.random_q(rng)
    T = robot.fk(q)
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    kind = k % 4
    if kind == 0:  # warm start
        return T, np.clip(q + rng.normal(0, 0.1, robot.n), lo, hi)
    if kind == 1:  # random start
        return T, robot.random_q(rng)
    if kind == 2:  # no start
        return T, None
    T = T.copy()  # beyond the reach: every start fails
    T[:3, 3] *= 10.0
    return T, robot.random_q(rng)


@pytest.mark.parametrize("name", ["ur5", "elbow_6dof", "panda", "puma560"])
def test_first_start_shortcut_equals_the_general_search(name):
    robot = models.CATALOG[name]()
    rng = np.random.default_rng(17)
    for k in range(24):
        T, q0 = _cases(robot, rng, k)
        for analytic in (True, False):
            a = ik(robot, T, q0, seed=k, restarts=3, analytic_seed=analytic)
            b = _general(robot, T, q0, k, restarts=3, analytic=analytic)
            np.testing.assert_array_equal(a.q, b.q)
            assert (a.success, a.iterations, a.attempts, a.message) == (
                b.success,
                b.iterations,
                b.attempts,
                b.message,
            )
            assert (a.pos_error, a.rot_error) == (b.pos_error, b.rot_error)
            assert a.sigma_min == b.sigma_min


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_seeds_after_a_run_first_start_are_the_rest_of_the_seeds(name):
    rng = np.random.default_rng(3)
    robot = models.CATALOG[name]()
    jn, near = joints_of(robot)
    for k in range(12):
        T, q0 = _cases(robot, rng, k)
        P = Problem(robot, robot.data, T, FULL_ROWS, jn)
        for analytic in (True, False):
            analytic = analytic and near is not None
            first = first_seed(robot, P, q0, analytic, near)
            full = list(seeds(robot, P, q0, 4, k, analytic, first))
            rest = list(seeds(robot, P, q0, 4, k, analytic, first, first is not None))
            assert len(full) == len(rest) + (first is not None)
            if first is not None:
                assert full[0] is first
            for s, r in zip(full[len(full) - len(rest) :], rest, strict=True):
                np.testing.assert_array_equal(s.q, r.q)
                assert (s.probe, s.exact, s.retry) == (r.probe, r.exact, r.retry)


def _log3_errors(robot, T, q):
    F = robot.fk(q)
    pe = float(np.linalg.norm(T[:3, 3] - F[:3, 3]))
    re = float(np.linalg.norm(pin.log3(T[:3, :3] @ F[:3, :3].T)))
    return pe, re


@pytest.mark.parametrize("name", ["ur5", "elbow_6dof"])
def test_branch_check_errors_are_the_fk_distance_and_the_log3_angle(name):
    robot = models.CATALOG[name]()
    jn, _ = joints_of(robot)
    _, S = _tuning(1e-6, 1e-6, 30, 0.01, "error", 0.02, 1e-9, 0.05, 1.0)
    rng = np.random.default_rng(8)
    verdicts = set()
    for k in range(200):
        q = robot.random_q(rng)
        T = robot.fk(q)
        P = Problem(robot, robot.data, T, FULL_ROWS, jn)
        # exact, within, near and beyond the tolerances, and far
        scale = (0.0, 1e-9, 3e-7, 3e-6, 1e-2, 1.0)[k % 6]
        qc = q + scale * rng.normal(size=robot.n)
        a = check_exact(P, qc, S)
        assert isinstance(a, AttemptResult) and a.iterations == 0
        pe, re = _log3_errors(robot, T, qc)
        assert a.pos_error == pytest.approx(pe, rel=1e-9, abs=ANGLE_ATOL)
        assert a.rot_error == pytest.approx(re, rel=1e-9, abs=ANGLE_ATOL)
        assert a.converged == (pe <= 1e-6 and re <= 1e-6)
        verdicts.add(a.converged)
        # σ_min is that of the Jacobian at the checked configuration
        s = PendingSigma(a.jacobians, robot, a.at).value()
        want = np.linalg.svd(robot.jacobian(qc), compute_uv=False)[-1]
        assert s == pytest.approx(want, rel=1e-12)
    assert verdicts == {True, False}


def _away_from_singularities(q):
    """True when q is clear of the wrist (θ5) and elbow (θ3) ties."""
    return abs(math.sin(q[4])) > 0.2 and abs(math.sin(q[2])) > 0.2


@pytest.mark.parametrize("name", ["ur5", "elbow_6dof"])
def test_greedy_branch_is_the_nearest_of_all_branches_for_warm_starts(name):
    # a warm start (ref within ~0.05 rad of a solution clear of singularities):
    # the one greedy pass finds the branch that the all-branches closed form
    # ranks nearest
    robot = models.CATALOG[name]()
    jn, near = joints_of(robot)
    rng = np.random.default_rng(12)
    compared = 0
    while compared < 150:
        q = robot.random_q(rng)
        if not _away_from_singularities(q):
            continue
        T = robot.fk(q)
        ref = q + rng.normal(0, 0.05, robot.n)
        b = nearest_branch(robot, T, ref.tolist(), jn.lo_l, jn.hi_l, near)
        alls = analytic_seeds(robot, T, ref, jn.lo, jn.hi)
        assert b is not None and alls
        np.testing.assert_allclose(b, alls[0], rtol=0, atol=1e-9)
        compared += 1
