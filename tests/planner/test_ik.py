"""Tests of planner.ik: closed forms, round trips, singularities, limits, bad input."""

import math

import numpy as np
import pytest

from planner import ik
from planner.ik import adaptive_damping, dls_step, sdls_step
from planner.ik.analytic import analytic_solutions, elbow_ik, ur_ik
from robots import ArmtrackError, models
from tests.support.arms import SERIAL_MODELS as SERIAL

TOL_POS, TOL_ROT = 1e-6, 1e-6


def _fk_errors(robot, q, T):
    """Independent FK check of a result: task position and rotation errors."""
    F = robot.fk(q)
    rows = robot.task_rows or (0, 1, 2, 3, 4, 5)
    dp = (T[:3, 3] - F[:3, 3])[[r for r in rows if r < 3]]
    Rerr = T[:3, :3] @ F[:3, :3].T
    ang = math.acos(max(-1.0, min(1.0, (np.trace(Rerr) - 1) / 2)))
    return float(np.linalg.norm(dp)), (ang if any(r >= 3 for r in rows) else 0.0)


def _within_limits(robot, q):
    lim = robot.qlim
    return bool(np.all(q >= lim[:, 0]) and np.all(q <= lim[:, 1]))


# ----------------------------------------------------------------- planar 2R
def _two_r_closed_form(l1, l2, x, y):
    # law of cosines: x² + y² = l1² + l2² + 2 l1 l2 cos θ2
    D = (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    out = []
    for sgn in (1.0, -1.0):
        t2 = math.atan2(sgn * math.sqrt(1 - D * D), D)
        t1 = math.atan2(y, x) - math.atan2(l2 * math.sin(t2), l1 + l2 * math.cos(t2))
        out.append(np.array([math.atan2(math.sin(t1), math.cos(t1)), t2]))
    return out


@pytest.mark.parametrize("x, y", [(1.2, 0.5), (-0.3, 1.1), (0.4, -1.5)])
def test_2r_ik_finds_both_elbow_branches_of_the_closed_form(x, y):
    robot = models.planar_2r(l1=1.0, l2=0.8)
    T = np.eye(4)
    T[:2, 3] = (x, y)
    for q_true in _two_r_closed_form(1.0, 0.8, x, y):
        res = ik(robot, T, q_true + 0.15, analytic_seed=False, restarts=0)
        assert res.success
        np.testing.assert_allclose(res.q, q_true, atol=1e-5)
    sols = analytic_solutions(robot, T)
    assert len(sols) == 2
    for q_true in _two_r_closed_form(1.0, 0.8, x, y):
        assert min(np.abs(s - q_true).max() for s in sols) < 1e-9


# --------------------------------------------------------------- round trips
@pytest.mark.parametrize("name", SERIAL)
@pytest.mark.parametrize("analytic", [True, False])
def test_round_trip_fk_ik_fk(name, analytic):
    robot = models.CATALOG[name]()
    rng = np.random.default_rng(7)
    # PUMA's narrow joint ranges trap more random starts: give it more restarts
    restarts = 40 if name == "puma560" else 10
    for i in range(12):
        T = robot.fk(robot.random_q(rng))
        res = ik(
            robot,
            T,
            robot.random_q(rng),
            seed=i,
            analytic_seed=analytic,
            restarts=restarts,
        )
        assert res.success, res.message
        pe, re = _fk_errors(robot, res.q, T)
        assert pe <= TOL_POS * 1.01 and re <= TOL_ROT * 1.01 + 1e-9
        assert _within_limits(robot, res.q)
        assert np.isfinite(res.sigma_min) and res.sigma_min >= 0


@pytest.mark.parametrize("damping", ["error", "adaptive", "fixed", "selective"])
def test_every_damping_policy_solves_local_targets(damping):
    robot = models.ur5()
    rng = np.random.default_rng(5)
    for i in range(6):
        q = robot.random_q(rng)
        T = robot.fk(q)
        res = ik(
            robot,
            T,
            q + rng.normal(0, 0.1, 6),
            damping=damping,
            seed=i,
            analytic_seed=False,
            max_iter=100,
        )
        assert res.success, res.message
        assert _fk_errors(robot, res.q, T)[0] <= TOL_POS * 1.01


# ------------------------------------------------------------ singularities
def _near_singular_targets(robot, rng, k):
    out = []
    for i in range(k):
        q = robot.random_q(rng)
        kind = i % 3
        if kind == 0:
            q[4] = rng.uniform(-0.02, 0.02)  # wrist
        elif kind == 1:
            q[2] = rng.uniform(-0.02, 0.02)  # stretched elbow (elbow_6dof, ur5)
        else:  # wrist centre near the base axis: a2 c2 + a3 c23 ≈ 0
            L = robot.links
            a2, a3 = L[1].a, L[2].a
            q[1] = math.atan2(a2 + a3 * math.cos(q[2]), a3 * math.sin(q[2]))
            q[1] += rng.uniform(-0.02, 0.02)
        out.append(q)
    return out


@pytest.mark.parametrize("name", ["elbow_6dof", "ur5"])
@pytest.mark.parametrize("analytic", [True, False])
def test_near_singular_targets_converge(name, analytic):
    robot = models.CATALOG[name]()
    rng = np.random.default_rng(21)
    for i, q in enumerate(_near_singular_targets(robot, rng, 12)):
        T = robot.fk(q)
        res = ik(robot, T, robot.random_q(rng), seed=i, analytic_seed=analytic)
        assert res.success, res.message
        assert _fk_errors(robot, res.q, T)[0] <= TOL_POS * 1.01
        assert _within_limits(robot, res.q)


def test_dls_step_is_bounded_and_finite_at_an_exact_singularity():
    robot = models.elbow_6dof()
    q = np.array([0.3, 0.5, -1.0, 0.2, 0.0, 0.1])  # θ5 = 0: wrist singular
    J = robot.jacobian(q)
    assert np.linalg.svd(J, compute_uv=False)[-1] < 1e-12
    rng = np.random.default_rng(0)
    for lam in (1e-3, 1e-2, 0.1):
        for _ in range(10):
            e = rng.normal(size=6)
            dq = dls_step(J, e, lam)
            assert np.isfinite(dq).all()
            # ‖Jᵀ(JJᵀ + λ²I)⁻¹ e‖ ≤ max σ/(σ² + λ²) ‖e‖ ≤ ‖e‖ / (2λ)
            assert np.linalg.norm(dq) <= np.linalg.norm(e) / (2 * lam) * (1 + 1e-9)
            # it minimizes ‖J x − e‖² + λ²‖x‖²: the gradient vanishes
            grad = J.T @ (J @ dq - e) + lam**2 * dq
            assert np.abs(grad).max() < 1e-9


def test_ik_from_an_exactly_singular_guess_is_finite_and_converges():
    robot = models.elbow_6dof()
    q_sing = np.array([0.3, 0.5, -1.0, 0.2, 0.0, 0.1])
    q_true = np.array([0.5, 0.7, -1.2, 0.4, 0.3, 0.2])
    T = robot.fk(q_true)
    for damping in ("error", "adaptive", "fixed", "selective"):
        res = ik(robot, T, q_sing, damping=damping, analytic_seed=False, max_iter=200)
        assert np.isfinite(res.q).all()
        assert res.success, (damping, res.message)
        assert res.sigma_min < 1e-9  # met the singular start on the way


def test_dls_with_zero_damping_is_the_pseudo_inverse():
    rng = np.random.default_rng(1)
    J = rng.normal(size=(6, 7))
    e = rng.normal(size=6)
    np.testing.assert_allclose(dls_step(J, e, 0.0), np.linalg.pinv(J) @ e, atol=1e-12)


def test_adaptive_damping_is_zero_far_and_grows_smoothly_near_singularity():
    assert adaptive_damping(0.2, threshold=0.05, lam_max=0.1) == 0.0
    assert adaptive_damping(0.05, threshold=0.05, lam_max=0.1) == 0.0
    assert adaptive_damping(0.0, threshold=0.05, lam_max=0.1) == pytest.approx(0.1)
    s = np.linspace(0, 0.05, 200)
    lam = np.array([adaptive_damping(x, 0.05, 0.1) for x in s])
    assert np.all(np.diff(lam) <= 0)  # monotone in σ
    np.testing.assert_allclose(lam**2, 0.01 * (1 - (s / 0.05) ** 2), atol=1e-15)


def test_sdls_step_respects_gamma_max():
    robot = models.ur5()
    q = np.array([0.1, -1.0, 0.0, 0.5, 0.0, 0.2])  # elbow and wrist singular
    J = robot.jacobian(q)
    rng = np.random.default_rng(2)
    for _ in range(10):
        dq = sdls_step(J, rng.normal(size=6) * 10, gamma_max=0.3)
        assert np.isfinite(dq).all() and np.abs(dq).max() <= 0.3 + 1e-12


# --------------------------------------------------------- limits / failures
def test_limits_hold_on_every_result_including_failures():
    robot = models.panda()
    rng = np.random.default_rng(4)
    lim = robot.qlim
    for i in range(10):
        T = robot.fk(robot.random_q(rng))
        if i % 2:
            T[:3, 3] *= 3.0  # unreachable
        res = ik(robot, T, rng.uniform(-4, 4, 7), seed=i, restarts=2)
        assert np.all(res.q >= lim[:, 0]) and np.all(res.q <= lim[:, 1])


def test_success_is_never_true_for_an_unreached_pose():
    robot = models.ur5()
    rng = np.random.default_rng(9)
    for i in range(20):
        T = robot.fk(robot.random_q(rng))
        if i % 2:
            T[:3, 3] += rng.normal(0, 0.6, 3)  # some reachable, some not
        res = ik(robot, T, robot.random_q(rng), seed=i, restarts=3)
        pe, re = _fk_errors(robot, res.q, T)
        assert res.success == (pe <= TOL_POS and re <= TOL_ROT + 1e-9)
        np.testing.assert_allclose(res.pos_error, pe, atol=1e-12)


def test_unreachable_target_says_how_far_beyond_the_reach():
    robot = models.elbow_6dof()
    T = np.eye(4)
    T[:3, 3] = (3.0, 0.0, 0.0)  # reach is a2 + a3 + d6 = 1.1 m
    res = ik(robot, T, restarts=2, seed=0)
    assert not res.success
    assert "beyond" in res.message and "reach" in res.message
    assert res.pos_error > 1.8


def test_joint_limit_bound_target_fails_with_a_message():
    robot = models.panda()
    q = robot.default_q.copy()
    T = robot.fk(q)
    # reachable only with joint 4 above its upper limit -0.0698 (panda elbow)
    q_bad = q.copy()
    q_bad[3] = 0.5
    T = robot.fk(q_bad)
    res = ik(robot, T, q, restarts=3, seed=1, position_only=False)
    if not res.success:
        assert "attempt" in res.message
    assert _within_limits(robot, res.q)


def test_position_only_and_mask():
    robot = models.ur5()
    q = np.array([0.2, -1.2, 1.0, -0.5, 0.7, 0.3])
    T = robot.fk(q)
    T2 = T.copy()
    T2[:3, :3] = np.eye(3)  # orientation ignored
    res = ik(robot, T2, q, position_only=True)
    assert res.success
    np.testing.assert_allclose(robot.fk(res.q)[:3, 3], T[:3, 3], atol=1e-6)
    res = ik(robot, T, q + 0.1, mask=[1, 1, 1, 0, 0, 1], analytic_seed=False)
    assert res.success
    np.testing.assert_allclose(robot.fk(res.q)[:3, 3], T[:3, 3], atol=1e-6)


def test_time_budget_stops_the_search():
    robot = models.panda()
    T = np.eye(4)
    T[:3, 3] = (5.0, 0, 0)
    res = ik(robot, T, restarts=1000, time_budget=0.02, seed=0)
    assert not res.success and res.elapsed < 0.5


def test_restarts_are_reproducible_with_a_seed():
    robot = models.panda()
    T = robot.fk(robot.random_q(3))
    a = ik(robot, T, np.zeros(7), seed=42)
    b = ik(robot, T, np.zeros(7), seed=42)
    np.testing.assert_array_equal(a.q, b.q)


@pytest.mark.parametrize("s", [0, 4, 5, 6, 13])
def test_pinned_flange_joint_jumps_across_its_limit_gap(s):
    # the target needs q7 near +2.8 and q0 has q7 = -2.7: the rotation error
    # pulls q7 the short way round, into its -2.8973 bound (a stall); the
    # stalled attempt jumps q7 to its other bound and converges there, with
    # no restart (without the jump these attempts fail); numeric only (the
    # closed-form branches of a far q0 would answer first)
    robot = models.panda()
    q = robot.random_q(np.random.default_rng(s))
    q[6] = 2.8
    q0 = q.copy()
    q0[6] = -2.7
    T = robot.fk(q)
    res = ik(robot, T, q0, restarts=0, analytic_seed=False)
    assert res.success and res.attempts == 1
    pe, re = _fk_errors(robot, res.q, T)
    assert pe <= TOL_POS and re <= TOL_ROT
    assert _within_limits(robot, res.q)
    assert res.q[6] > 2.0  # on the far side of the gap


# ------------------------------------------------------------------ analytic
@pytest.mark.parametrize("solver, name", [(elbow_ik, "elbow_6dof"), (ur_ik, "ur5")])
def test_analytic_branches_all_reach_the_target(solver, name):
    robot = models.CATALOG[name]()
    rng = np.random.default_rng(8)
    for _ in range(20):
        q = robot.random_q(rng)
        T = robot.fk(q)
        sols = solver(robot, T)
        assert len(sols) >= 2
        for s in sols:
            np.testing.assert_allclose(robot.fk(s), T, atol=1e-9)
        # the generating configuration is one of the branches (mod 2π)
        d = [np.abs(np.angle(np.exp(1j * (s - q)))).max() for s in sols]
        assert min(d) < 1e-7


def test_elbow_has_eight_distinct_branches_at_a_regular_pose():
    robot = models.elbow_6dof()
    T = robot.fk(np.array([0.3, 0.4, -0.9, 0.5, 0.7, -0.2]))
    sols = elbow_ik(robot, T)
    assert len(sols) == 8
    assert len({tuple(np.round(s, 6)) for s in sols}) == 8


# ---------------------------------------------------------------- bad input
def test_bad_input_raises_armtrack_errors():
    robot = models.ur5()
    T = robot.fk(robot.default_q)
    bad = T.copy()
    bad[:3, :3] *= 2.0
    with pytest.raises(ArmtrackError, match="target must be a rigid transform"):
        ik(robot, bad)
    with pytest.raises(ArmtrackError, match="target must be an array of shape"):
        ik(robot, np.eye(3))
    nan = T.copy()
    nan[0, 3] = np.nan
    with pytest.raises(ArmtrackError, match="target must be finite"):
        ik(robot, nan)
    with pytest.raises(ArmtrackError, match="q0 must be a vector of length 6"):
        ik(robot, T, np.zeros(5))
    with pytest.raises(ArmtrackError, match="q0 must be finite"):
        ik(robot, T, np.array([0, 0, np.nan, 0, 0, 0.0]))
    with pytest.raises(ArmtrackError, match="damping must be one of"):
        ik(robot, T, damping="magic")
    with pytest.raises(ArmtrackError, match="tol_pos must be > 0"):
        ik(robot, T, tol_pos=0.0)
    with pytest.raises(ArmtrackError, match="restarts must be an integer"):
        ik(robot, T, restarts=-1)
    with pytest.raises(ArmtrackError, match="mask must be 6 booleans"):
        ik(robot, T, mask=[1, 1])
    with pytest.raises(ArmtrackError, match="lam must be >= 0"):
        dls_step(np.eye(6), np.ones(6), -1.0)
    with pytest.raises(ArmtrackError, match="e must be a vector of length 6"):
        dls_step(np.eye(6), np.ones(5), 0.1)
    with pytest.raises(ValueError):  # ArmtrackError is a ValueError
        ik(robot, "pose")


@pytest.mark.parametrize("bad", [-1, "abc", 1.5, True, [1, 2]])
def test_bad_seed_is_a_named_error(bad):
    robot = models.ur5()
    T = robot.fk(robot.default_q + 0.3)
    with pytest.raises(ArmtrackError, match="seed must be None, an integer >= 0") as e:
        ik(robot, T, seed=bad)
    assert e.value.argument == "seed"


def test_counts_accept_numpy_integers_and_reject_bool_float_negative():
    robot = models.panda()
    T = robot.fk(robot.random_q(3))
    q0 = robot.random_q(4)
    a = ik(robot, T, q0, max_iter=30, restarts=5, seed=np.int64(2))
    b = ik(robot, T, q0, max_iter=np.int64(30), restarts=np.int32(5), seed=2)
    np.testing.assert_array_equal(a.q, b.q)
    assert (a.success, a.iterations) == (b.success, b.iterations)
    for name, bad in [
        ("max_iter", True),
        ("max_iter", 3.0),
        ("max_iter", 0),
        ("max_iter", np.int64(-2)),
        ("restarts", False),
        ("restarts", 2.5),
        ("restarts", -1),
    ]:
        with pytest.raises(ArmtrackError, match=f"{name} must be an integer") as e:
            ik(robot, T, q0, **{name: bad})
        assert e.value.argument == name


# ------------------------------------------------------------ one-joint arm
def _one_joint_arm():
    from robots import DHLink, from_dh

    return from_dh(
        [DHLink(a=0.5, alpha=0.0, d=0.1, theta=0.0, qlim=(-2.5, 2.5))], name="1r"
    )


@pytest.mark.parametrize("damping", ["error", "adaptive", "fixed", "selective"])
def test_one_joint_arm_solves_to_the_closed_form(damping):
    robot = _one_joint_arm()
    for theta in (-2.0, -0.4, 0.0, 1.1, 2.4):
        # the tool at (0.5 cos θ, 0.5 sin θ, 0.1), rotated by θ about z
        T = np.eye(4)
        c, s = math.cos(theta), math.sin(theta)
        T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
        T[:3, 3] = (0.5 * c, 0.5 * s, 0.1)
        for q0 in (None, np.array([0.3])):
            res = ik(robot, T, q0, damping=damping, seed=0)
            assert res.success, (theta, res.message)
            # the solution is θ itself (range of 5 rad < 2π: unique)
            assert abs(res.q[0] - theta) < 1e-5
            # σ_min of the 6x1 Jacobian [v; ω] = ‖(−0.5 s, 0.5 c, 0, 0, 0, 1)‖
            assert res.sigma_min == pytest.approx(math.sqrt(1.25), rel=1e-9)


def test_one_joint_arm_unreachable_target_fails_cleanly():
    robot = _one_joint_arm()
    T = np.eye(4)
    T[:3, 3] = (0.0, 0.0, 0.5)  # on the axis, off the circle
    res = ik(robot, T, seed=0, restarts=2)
    assert not res.success and np.isfinite(res.q).all()
    assert -2.5 <= res.q[0] <= 2.5


# ------------------------------------------------------------------ threads
def test_ik_from_four_threads_equals_serial():
    import sys
    from concurrent.futures import ThreadPoolExecutor

    robot = models.panda()
    rng = np.random.default_rng(8)
    cases = [(robot.fk(robot.random_q(rng)), robot.random_q(rng)) for _ in range(600)]

    def solve(i):
        T, q0 = cases[i]
        r = ik(robot, T, q0, seed=i)
        return r.q, r.success, r.iterations, r.pos_error

    serial = [solve(i) for i in range(len(cases))]
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        with ThreadPoolExecutor(4) as pool:
            threaded = list(pool.map(solve, range(len(cases))))
    finally:
        sys.setswitchinterval(old)
    assert sum(s[1] for s in serial) >= 0.99 * len(cases)
    for (qa, *ra), (qb, *rb) in zip(serial, threaded, strict=True):
        np.testing.assert_array_equal(qa, qb)
        assert ra == rb


# ------------------------------------------------- full-turn joints (issue 12)
@pytest.mark.parametrize("analytic", [True, False])
def test_full_turn_joints_return_the_turn_nearest_q0(analytic):
    robot = models.ur5()
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    wrap = hi - lo >= 2 * math.pi
    assert wrap.all()  # the UR5's joints span ±2π
    rng = np.random.default_rng(12)
    for i in range(60):
        q_true = robot.random_q(rng)
        T = robot.fk(q_true)
        if i % 2:
            q0 = robot.random_q(rng)  # any start
        else:
            # a warm start one turn away from q_true in some joints
            q0 = q_true + rng.normal(0, 0.2, 6)
            q0 += 2 * math.pi * np.where(q0 < 0, 1, -1) * (rng.random(6) < 0.5)
            q0 = np.clip(q0, lo, hi)
        res = ik(robot, T, q0, seed=i, analytic_seed=analytic)
        assert res.success, res.message
        assert np.all(res.q >= lo) and np.all(res.q <= hi)
        for j in np.flatnonzero(wrap):
            # the in-limit representative q_j + 2πk nearest q0_j (dense oracle)
            reps = [res.q[j] + 2 * math.pi * k for k in range(-3, 4)]
            reps = [x for x in reps if lo[j] <= x <= hi[j]]
            best = min(abs(x - q0[j]) for x in reps)
            assert abs(res.q[j] - q0[j]) <= best + 1e-9
            if abs(q0[j]) <= math.pi:  # a representative within π exists
                assert abs(res.q[j] - q0[j]) <= math.pi + 1e-9
        pe, re = _fk_errors(robot, res.q, T)
        assert pe <= TOL_POS and re <= TOL_ROT
        assert res.pos_error == pytest.approx(pe, abs=1e-12)


def test_ik_step_prints_nothing(capfd):
    from planner import ik_step

    robot = models.ur5()
    q = np.array([0.3, -1.1, 1.2, -0.4, 0.8, 0.2])
    for twist, dt in ((np.array([0.1, 0, 0, 0, 0, 0]), 0.01), (np.full(6, 10.0), 0.5)):
        for solver in ("osqp", "daqp"):
            res = ik_step(robot, q, twist, dt, solver=solver)
            assert np.isfinite(res.dq).all()
    out, err = capfd.readouterr()
    assert out == "" and err == ""
