"""Tests of planner.ik's fast path: closed-form branch choice, active-set limits."""

import math

import numpy as np
import pytest

from planner import ik
from planner.ik.analytic import analytic_seeds, analytic_solutions
from planner.ik.nearest import nearest_branch
from robots import ArmtrackError, models
from tests.support.arms import ik_starts

FK_ATOL = 1e-9


def _limits(robot):
    return robot.model.lowerPositionLimit.copy(), robot.model.upperPositionLimit.copy()


def _nearest_turns_oracle(x, ref, lo, hi):
    """Each joint of x shifted by whole turns (k in -3..3) to the in-limit
    representative nearest ref; None when a joint has none."""
    out = []
    for xj, rj, a, b in zip(x, ref, lo, hi, strict=True):
        cands = [xj + 2 * math.pi * k for k in range(-3, 4)]
        cands = [c for c in cands if a <= c <= b]
        if not cands:
            return None
        out.append(min(cands, key=lambda c: abs(c - rj)))
    return np.array(out)


@pytest.fixture(params=["ur5", "elbow_6dof"])
def arm(request):
    """A closed-form arm and its joint limits (lo, hi)."""
    robot = models.CATALOG[request.param]()
    return (robot, *_limits(robot))


def test_analytic_seeds_are_the_in_limit_turns_nearest_the_reference(arm):
    robot, lo, hi = arm
    rng = np.random.default_rng(3)
    for _ in range(50):
        T = robot.fk(robot.random_q(rng))
        ref = robot.random_q(rng)
        b = analytic_seeds(robot, T, ref, lo, hi)
        want = [
            w
            for x in analytic_solutions(robot, T)
            if (w := _nearest_turns_oracle(x, ref, lo, hi)) is not None
        ]
        assert len(b) == len(want)
        # same branches (ties may be ordered differently), nearest first
        np.testing.assert_allclose(
            sorted(map(tuple, np.round(want, 9))), sorted(map(tuple, np.round(b, 9)))
        )
        d = [np.abs(s - ref).sum() for s in b]
        assert d == sorted(d)
        for s in b:
            np.testing.assert_allclose(robot.fk(s), T, atol=FK_ATOL)
            assert np.all(s >= lo) and np.all(s <= hi)


def test_nearest_branch_is_exact_in_limits_and_the_nearest_for_a_local_ref(arm):
    robot, lo, hi = arm
    rng = np.random.default_rng(4)
    for _ in range(100):
        q = robot.random_q(rng)
        T = robot.fk(q)
        ref = q + rng.normal(0, 0.05, 6)
        b = nearest_branch(robot, T, ref.tolist(), lo.tolist(), hi.tolist())
        assert b is not None
        b = np.array(b)
        np.testing.assert_allclose(robot.fk(b), T, atol=FK_ATOL)
        assert np.all(b >= lo) and np.all(b <= hi)
        # about as near the reference as the generating configuration: the
        # greedy choice is that branch, or near a singularity (where two
        # branches are close) the other one of the pair
        dist_b = np.abs(np.angle(np.exp(1j * (b - ref)))).sum()
        dist_q = np.abs(np.angle(np.exp(1j * (q - ref)))).sum()
        assert dist_b <= dist_q + 0.1


def test_nearest_branch_is_none_out_of_reach_or_without_structure():
    robot = models.ur5()
    lo, hi = _limits(robot)
    T = np.eye(4)
    T[:3, 3] = (5.0, 0.0, 0.0)
    assert nearest_branch(robot, T, [0.0] * 6, lo.tolist(), hi.tolist()) is None
    panda = models.panda()
    lo, hi = _limits(panda)
    assert nearest_branch(panda, panda.fk(panda.default_q), [0.0] * 7, lo, hi) is None


@pytest.mark.parametrize("name", ["ur5", "elbow_6dof", "panda"])
def test_fast_path_local_starts_converge_and_report_fk_errors(name):
    robot = models.CATALOG[name]()
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    rng = np.random.default_rng(6)
    for i in range(20):
        q = robot.random_q(rng)
        T = robot.fk(q)
        q0 = np.clip(q + rng.normal(0, 0.1, robot.n), lo, hi)
        res = ik(robot, T, q0, seed=i, analytic_seed=bool(i % 2))
        assert res.success, res.message
        F = robot.fk(res.q)
        pe = float(np.linalg.norm(F[:3, 3] - T[:3, 3]))
        np.testing.assert_allclose(res.pos_error, pe, atol=1e-12)
        assert pe <= 1e-6
        assert np.all(res.q >= lo) and np.all(res.q <= hi)
        # (a clipped start may be exactly singular, e.g. the folded elbow)
        assert np.isfinite(res.sigma_min) and res.sigma_min >= 0


def test_active_set_solves_targets_with_a_joint_on_its_limit():
    robot = models.panda()
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    rng = np.random.default_rng(11)
    for i in range(12):
        q = robot.random_q(rng)
        j = i % 7
        q[j] = lo[j] if i % 2 else hi[j]  # the solution sits on a bound
        T = robot.fk(q)
        res = ik(robot, T, robot.random_q(rng), seed=i)
        assert res.success, res.message
        assert np.all(res.q >= lo) and np.all(res.q <= hi)


def test_q0_is_not_modified_and_results_do_not_alias_it():
    robot = models.panda()
    q0 = robot.random_q(1)
    keep = q0.copy()
    T = robot.fk(robot.random_q(2))
    res = ik(robot, T, q0, seed=0)
    np.testing.assert_array_equal(q0, keep)
    assert not np.shares_memory(res.q, q0)


def test_error_gain_changes_the_damping_and_is_validated():
    robot = models.ur5()
    q = np.array([0.3, -1.1, 1.2, -0.4, 0.8, 0.2])
    T = robot.fk(q)
    a = ik(robot, T, q + 0.2, analytic_seed=False, error_gain=0.5, restarts=0)
    b = ik(robot, T, q + 0.2, analytic_seed=False, error_gain=0.01, restarts=0)
    assert a.success and b.success
    assert a.iterations != b.iterations or not np.array_equal(a.q, b.q)
    with pytest.raises(ArmtrackError, match="error_gain must be > 0"):
        ik(robot, T, error_gain=0.0)
    with pytest.raises(ArmtrackError, match="error_gain"):
        ik(robot, T, error_gain=math.nan)


def _svd_sigma_min(robot, q):
    return float(np.linalg.svd(robot.jacobian(q), compute_uv=False)[-1])


@pytest.mark.parametrize("name", ["ur5", "elbow_6dof", "panda"])
def test_lazy_sigma_min_equals_the_svd_value(name):
    robot = models.CATALOG[name]()
    rng = np.random.default_rng(21)
    for i in range(10):
        q = robot.random_q(rng)
        T = robot.fk(q)
        q0 = np.clip(q + rng.normal(0, 0.05, robot.n), *robot.qlim.T)
        res = ik(robot, T, q0, seed=i, restarts=10)
        assert res.success
        s = res.sigma_min  # computed on first access, then stored
        assert s == res.sigma_min
        # the smaller of sigma_min at the attempt's start and at res.q: at
        # most the SVD value at res.q (equal when the start was res.q itself)
        s_end = _svd_sigma_min(robot, res.q)
        assert s <= s_end * (1 + 1e-9) + 1e-12
        if res.iterations == 0:
            np.testing.assert_allclose(s, s_end, rtol=1e-9, atol=1e-12)


def test_lazy_sigma_min_is_the_minimum_over_start_and_end():
    robot = models.ur5()
    q = np.array([0.3, -1.1, 1.2, -0.4, 0.8, 0.2])
    T = robot.fk(q)
    q0 = q + 0.1
    res = ik(robot, T, q0, analytic_seed=False, restarts=0)
    assert res.success and res.iterations > 0
    want = min(_svd_sigma_min(robot, q0), _svd_sigma_min(robot, res.q))
    np.testing.assert_allclose(res.sigma_min, want, rtol=1e-9)
    # repr, equality and dataclasses.replace see the value
    import dataclasses

    assert "sigma_min=" in repr(res)
    assert dataclasses.replace(res).sigma_min == res.sigma_min
    assert dataclasses.asdict(res)["sigma_min"] == res.sigma_min


def test_failed_result_has_an_eager_sigma_min():
    robot = models.ur5()
    T = np.eye(4)
    T[:3, 3] = (3.0, 0.0, 0.0)  # beyond the reach
    res = ik(robot, T, restarts=1, seed=0)
    assert not res.success and "unreachable" in res.message
    assert np.isfinite(res.sigma_min) and res.sigma_min >= 0
    with pytest.raises(AttributeError):
        res.no_such_field  # noqa: B018


@pytest.mark.parametrize("tol", [1e-6, 1e-4, 1e-2])
def test_log6_error_success_means_fk_within_tolerances(tol):
    # the fast path iterates on log6(M^-1 T_d) = [rho; omega]; rho is not the
    # position error, so success must still mean ||p_d - p(q)|| <= tol_pos
    robot = models.panda()
    rng = np.random.default_rng(11)
    for i in range(40):
        T = robot.fk(robot.random_q(rng))
        r = ik(robot, T, robot.random_q(rng), seed=i, tol_pos=tol, tol_rot=tol)
        F = robot.fk(r.q)
        dp = float(np.linalg.norm(F[:3, 3] - T[:3, 3]))
        c = (np.trace(T[:3, :3] @ F[:3, :3].T) - 1.0) / 2.0
        ang = math.acos(max(-1.0, min(1.0, c)))
        if r.success:
            assert dp <= tol * (1 + 1e-9) and ang <= tol * (1 + 1e-6) + 1e-8
            assert abs(r.pos_error - dp) <= 1e-12 + 1e-9 * dp
        lo, hi = _limits(robot)
        assert np.all(r.q >= lo) and np.all(r.q <= hi)


@pytest.mark.parametrize("name", ["ur5", "elbow_6dof", "panda", "puma560"])
def test_kernel_agrees_with_the_reference_attempt(name):
    # the fast kernel and the plain reference run the same iteration: same
    # iterates, iteration counts, outcome and errors on the same starts,
    # including starts on the limits (active set) and panda gap jumps
    from planner.ik.attempt import Settings, run_attempt
    from planner.ik.damping import ErrorDamping
    from planner.ik.kernel import fast_attempt
    from planner.ik.problem import FULL_ROWS, Problem, joints_of
    from planner.ik.result import PendingSigma

    robot = models.CATALOG[name]()
    jn, _ = joints_of(robot)
    S = Settings(
        max_iter=30,
        tol_pos=1e-6,
        tol_rot=1e-6,
        tp2=1e-12,
        tr2=1e-12,
        max_step=1.0,
        deadline=math.inf,
    )
    rng = np.random.default_rng(5)
    outcomes = set()
    for T, q0 in ik_starts(robot, jn, rng, 40):
        P = Problem(robot, robot.data, T, FULL_ROWS, jn)
        for policy in (ErrorDamping(), ErrorDamping(0.5, 1e-6)):
            a = fast_attempt(P, q0.copy(), policy, S)
            b = run_attempt(P, q0.copy(), policy, S)
            assert a.iterations == b.iterations and a.converged == b.converged
            # (numpy's and scipy's LAPACK builds round differently: the
            # iterates agree to the rounding amplified over ~30 steps)
            np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-9)
            assert a.pos_error == pytest.approx(b.pos_error, abs=1e-9)
            assert a.rot_error == pytest.approx(b.rot_error, abs=1e-9)
            # the same σ_min (the kernel reads the end's Jacobian on demand)
            sa = PendingSigma(a.jacobians, robot, a.at).value()
            sb = PendingSigma(b.jacobians, robot, b.at).value()
            assert sa == pytest.approx(sb, rel=1e-9, abs=1e-12)
            outcomes.add(a.converged)
    assert outcomes == {True, False}  # both kinds of ending were compared


def test_result_pickles_with_its_sigma_min_value():
    import pickle

    robot = models.ur5()
    q = np.array([0.3, -1.1, 1.2, -0.4, 0.8, 0.2])
    T = robot.fk(q)
    res = ik(robot, T, q + 0.05)
    back = pickle.loads(pickle.dumps(res))
    assert back.sigma_min == res.sigma_min == _svd_sigma_min(robot, res.q)
    np.testing.assert_array_equal(back.q, res.q)
    assert (back.success, back.iterations, back.message) == (
        res.success,
        res.iterations,
        res.message,
    )
    # the value, not the Jacobians and the robot behind a lazy sigma_min
    assert len(pickle.dumps(ik(robot, T, q + 0.05))) < 2000
