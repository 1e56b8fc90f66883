"""The Panda's closed-form IK with q7 free (planner.ik.panda) against pinocchio FK.

Oracles: the robot's FK (pinocchio, independent of the closed form), the
configuration that generated each target, the joint limits, and the numeric
solver of planner.ik on the same targets.
"""

import math

import numpy as np
import pytest

from planner import ik
from planner.ik.nearest import near_constants, nearest_branch
from planner.ik.panda import Q7_SAMPLES, panda_dims, panda_ik, panda_seeds
from robots import models
from robots.dh import DHLink, from_dh

FK_ATOL = 1e-9


def _circ(a, b):
    return np.abs(np.arctan2(np.sin(a - b), np.cos(a - b)))


def _in_limits(robot, q):
    lim = robot.qlim
    return bool(np.all(q >= lim[:, 0]) and np.all(q <= lim[:, 1]))


@pytest.fixture(scope="module")
def robot():
    return models.panda()


def test_every_branch_reaches_the_target_and_one_is_the_generating_q(robot):
    rng = np.random.default_rng(2024)
    counts = []
    for _ in range(600):
        q = robot.random_q(rng)
        T = robot.fk(q)
        sols = panda_ik(robot, T, q[6])
        counts.append(len(sols))
        assert 0 < len(sols) <= 8
        for s in sols:
            assert np.abs(robot.fk(s) - T).max() <= FK_ATOL
            assert s[6] == q[6]
            assert _in_limits(robot, s)
        # distinct branches, and the generating q among them (up to a turn)
        assert min(_circ(s, q).max() for s in sols) <= 1e-6
        for i in range(len(sols)):
            for j in range(i):
                assert _circ(sols[i], sols[j]).max() > 1e-9
    assert max(counts) > 4  # several branches are found, not only the one


def test_branches_for_other_q7_reach_the_target(robot):
    rng = np.random.default_rng(7)
    found = 0
    for _ in range(200):
        T = robot.fk(robot.random_q(rng))
        q7 = rng.uniform(-2.8973, 2.8973)
        for s in panda_ik(robot, T, q7):
            found += 1
            assert np.abs(robot.fk(s) - T).max() <= FK_ATOL
            assert s[6] == q7 and _in_limits(robot, s)
    assert found > 100


def test_out_of_reach_and_other_structures_give_no_branch(robot):
    T = np.eye(4)
    T[:3, 3] = (2.0, 0.0, 0.3)  # the arm spans ≈ 1.2 m
    assert panda_ik(robot, T, 0.0) == []
    other = models.ur5()
    assert panda_dims(other) is None and panda_ik(other, other.fk(np.zeros(6)), 0) == []
    # the Panda's lengths with one twist changed: not the structure
    L = list(robot.links)
    L[3] = DHLink(a=L[3].a, alpha=-L[3].alpha, d=L[3].d, qlim=L[3].qlim)
    bent = from_dh(L, convention="modified", structure="panda")
    assert panda_dims(bent) is None


def test_nearest_branch_is_the_branch_next_to_the_reference(robot):
    rng = np.random.default_rng(11)
    c = near_constants(robot)
    lo, hi = robot.qlim[:, 0].tolist(), robot.qlim[:, 1].tolist()
    for _ in range(200):
        q = robot.random_q(rng)
        T = robot.fk(q)
        ref = q + rng.normal(0.0, 1e-3, 7)
        ref[6] = q[6]
        b = nearest_branch(robot, T, ref.tolist(), lo, hi, c)
        if b is None:  # only outside the limits (q is inside them)
            pytest.fail("no branch next to a reference inside the limits")
        b = np.array(b)
        assert np.abs(robot.fk(b) - T).max() <= FK_ATOL
        np.testing.assert_allclose(b, q, atol=1e-6)


def test_seeds_start_with_the_reference_q7_nearest_first(robot):
    rng = np.random.default_rng(5)
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    for _ in range(50):
        T = robot.fk(robot.random_q(rng))
        ref = robot.random_q(rng)
        got = list(panda_seeds(robot, T, ref, lo, hi))
        q7s = []
        for s in got:
            assert np.abs(robot.fk(s) - T).max() <= FK_ATOL and _in_limits(robot, s)
            if not q7s or s[6] != q7s[-1]:
                q7s.append(s[6])
        assert set(q7s) <= {ref[6], *Q7_SAMPLES}
        first = [s for s in got if s[6] == ref[6]]
        assert got[: len(first)] == first  # the reference's q7 first
        d = [np.abs(s - ref).sum() for s in first]
        assert d == sorted(d)


def _local_pairs(robot, n, rng):
    """The bench's local set: q random, q0 = q + N(0, 0.1) clipped to the limits."""
    out = []
    for _ in range(n):
        q = robot.random_q(rng)
        q0 = np.clip(
            q + rng.normal(0, 0.1, robot.n), robot.qlim[:, 0], robot.qlim[:, 1]
        )
        out.append((robot.fk(q), q0))
    return out


def test_warm_starts_are_as_good_as_the_numeric_solve(robot):
    # a warm start goes to Newton first (q7 free: nearer q0 than the branch
    # with q7 = q0[6]); the result equals the numeric-only solve
    for T, q0 in _local_pairs(robot, 100, np.random.default_rng(99)):
        a = ik(robot, T, q0, seed=0)
        b = ik(robot, T, q0, seed=0, analytic_seed=False)
        assert a.success and b.success
        np.testing.assert_array_equal(a.q, b.q)
        assert np.linalg.norm(a.q - q0) <= np.linalg.norm(b.q - q0)


def test_random_starts_are_answered_by_a_branch_within_tolerance(robot):
    rng = np.random.default_rng(123)
    exact = 0
    for i in range(100):
        T = robot.fk(robot.random_q(rng))
        q0 = robot.random_q(rng)
        a = ik(robot, T, q0, seed=i)
        b = ik(robot, T, q0, seed=i, analytic_seed=False)
        assert a.success >= b.success
        assert a.success and _in_limits(robot, a.q)
        H = robot.fk(a.q)
        assert np.linalg.norm(H[:3, 3] - T[:3, 3]) <= 1e-6
        cos = (np.trace(H[:3, :3].T @ T[:3, :3]) - 1.0) / 2.0
        assert math.acos(min(1.0, cos)) <= 1e-6 + 1e-8
        if a.iterations == 0:
            exact += 1
            assert a.q[6] == q0[6] or a.q[6] in Q7_SAMPLES
    assert exact >= 70  # most far starts are answered by a closed-form branch


def test_without_q0_the_branch_nearest_default_q_answers(robot):
    rng = np.random.default_rng(31)
    c = near_constants(robot)
    lo, hi = robot.qlim[:, 0].tolist(), robot.qlim[:, 1].tolist()
    for _ in range(50):
        T = robot.fk(robot.random_q(rng))
        res = ik(robot, T)
        assert res.success and _in_limits(robot, res.q)
        b = nearest_branch(robot, T, robot.default_q.tolist(), lo, hi, c)
        if b is not None:  # the branch with q7 = default_q[6], checked by FK
            np.testing.assert_array_equal(res.q, b)
            assert res.iterations == 0 and res.q[6] == robot.default_q[6]


def test_base_and_tool_transforms_are_taken_into_account(robot):
    rng = np.random.default_rng(41)
    base = np.eye(4)
    c, s = math.cos(0.7), math.sin(0.7)
    base[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    base[:3, 3] = (0.3, -0.2, 0.5)
    tool = robot.tool.copy()
    tool[:3, 3] += (0.01, 0.02, 0.05)
    moved = from_dh(
        robot.links, convention="modified", base=base, tool=tool, structure="panda"
    )
    for _ in range(100):
        q = moved.random_q(rng)
        T = moved.fk(q)
        sols = panda_ik(moved, T, q[6])
        assert min(_circ(s, q).max() for s in sols) <= 1e-6
        for s in sols:
            assert np.abs(moved.fk(s) - T).max() <= FK_ATOL
