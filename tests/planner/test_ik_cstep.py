"""The compiled damped step (planner/ik/_cstep.c) against its Python reference.

Oracle: ``planner.ik.damping.solve_damped`` (BLAS dsyrk + LAPACK dposv) for the
step, LAPACK's ``info`` for a Gram matrix that is not positive definite, and the
kernel run without the compiled step for whole attempts and ``ik`` calls.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import blas, lapack

from planner import ik
from planner.ik import kernel
from planner.ik.attempt import Settings
from planner.ik.damping import ErrorDamping, solve_damped
from planner.ik.problem import FULL_ROWS, Problem, joints_of
from robots import models
from tests.support.arms import ik_starts

_step = kernel._c_step
# (without the build, tests/test_compiled_modules.py fails and says why; the
# tests here would only repeat it)
pytestmark = pytest.mark.skipif(
    _step is None, reason="planner.ik._cstep not built (see the build test)"
)


def _case(rng, m, n, layout):
    J = rng.normal(size=(m, n))
    if layout == "fortran":
        J = np.asfortranarray(J)
    elif layout == "strided":
        J = np.repeat(J, 2, axis=1)[:, ::2]  # (non-contiguous columns)
    e = rng.normal(size=m) * 10.0 ** rng.uniform(-8, 0)
    q = rng.uniform(-2, 2, n)
    return J, e, q


@pytest.mark.parametrize("layout", ["c", "fortran", "strided"])
@pytest.mark.parametrize(
    "m, n", [(6, 1), (6, 5), (6, 6), (6, 7), (6, 9), (3, 7), (2, 2)]
)
def test_step_equals_solve_damped(m, n, layout):
    rng = np.random.default_rng(100 * m + n)
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    for _ in range(50):
        J, e, q = _case(rng, m, n, layout)
        lam2 = 10.0 ** rng.uniform(-9, 0)
        out = np.empty(n)
        assert _step(J, e, lam2, q, lo, hi, math.inf, out) == 0
        ref = q + solve_damped(np.ascontiguousarray(J), e, lam2)
        scale = np.abs(ref - q).max() + 1e-300
        # (both are backward-stable Cholesky solves; the damped Gram matrix
        # has condition number at most (σ_max² + λ²)/λ²)
        G = J @ J.T if n > m else J.T @ J
        cond = (np.linalg.eigvalsh(G).max() + lam2) / lam2
        assert np.abs(out - ref).max() <= 1e-13 * scale * max(1.0, cond)


def test_statuses_follow_the_step_and_the_bounds():
    rng = np.random.default_rng(7)
    J, e, q = _case(rng, 6, 7, "c")
    dq = solve_damped(J, e, 1e-3)
    s2 = float(dq @ dq)
    out = np.empty(7)
    inf = np.full(7, np.inf)
    # the step cap: status 2 just below ‖Δq‖², 0 at it
    assert _step(J, e, 1e-3, q, -inf, inf, s2 * (1 - 1e-9), out) == 2
    assert _step(J, e, 1e-3, q, -inf, inf, s2 * (1 + 1e-9), out) == 0
    # a bound just inside q + Δq on one joint: status 3, out still q + Δq
    for j in range(7):
        lo, hi = -inf.copy(), inf.copy()
        if dq[j] > 0:
            hi[j] = q[j] + dq[j] - 1e-9
        else:
            lo[j] = q[j] + dq[j] + 1e-9
        assert _step(J, e, 1e-3, q, lo, hi, math.inf, out) == 3
        np.testing.assert_allclose(out, q + dq, rtol=0, atol=1e-12)
    # a non-finite error gives a non-finite step: status 2, never a NaN iterate
    e_bad = e.copy()
    e_bad[2] = np.nan
    assert _step(J, e_bad, 1e-3, q, -inf, inf, math.inf, out) == 2


@pytest.mark.parametrize("m, n", [(6, 4), (6, 8)])
def test_singular_gram_matrix_is_reported_as_lapack_does(m, n):
    rng = np.random.default_rng(3)
    J = rng.normal(size=(m, n))
    if n <= m:
        J[:, 1] = 0.0  # JᵀJ singular
    else:
        J[4] = 0.0  # J Jᵀ singular
    e, q = rng.normal(size=m), np.zeros(n)
    inf = np.full(n, np.inf)
    k = min(m, n)
    A = J.T if n <= m else J
    _, _, info = lapack.dposv(blas.dsyrk(1.0, A, 0.0, np.zeros((k, k))), np.ones(k))
    assert info != 0
    assert _step(J, e, 0.0, q, -inf, inf, math.inf, np.empty(n)) == 1
    # damped, the same J is fine
    assert _step(J, e, 1e-6, q, -inf, inf, math.inf, np.empty(n)) == 0


def test_sizes_beyond_the_buffers_are_left_to_python():
    J, e = np.ones((6, 17)), np.ones(6)
    z = np.zeros(17)
    assert _step(J, e, 1e-3, z, z - 1, z + 1, 1.0, np.empty(17)) == 4


def test_bad_arguments_raise():
    J, e, q = np.ones((6, 7)), np.ones(6), np.zeros(7)
    lo, hi = q - 1, q + 1
    with pytest.raises(TypeError):
        _step(J.astype(np.float32), e, 1e-3, q, lo, hi, 1.0, np.empty(7))
    with pytest.raises(ValueError, match="m entries"):
        _step(J, np.ones(5), 1e-3, q, lo, hi, 1.0, np.empty(7))
    with pytest.raises(ValueError, match="2-D"):
        _step(np.ones(6), e, 1e-3, q, lo, hi, 1.0, np.empty(7))
    with pytest.raises(TypeError):
        _step(J, e, 1e-3, q, lo, hi, 1.0)
    out = np.empty(7)
    out.setflags(write=False)
    with pytest.raises(ValueError, match="read-only"):  # (numpy's buffer error)
        _step(J, e, 1e-3, q, lo, hi, 1.0, out)


# (max_iter, tol_pos, tol_rot, tp2, tr2, max_step, deadline): ik's defaults
_S = Settings(30, 1e-6, 1e-6, 1e-12, 1e-12, 1.0, math.inf)


@pytest.mark.parametrize("name", ["ur5", "elbow_6dof", "panda", "planar_3r"])
def test_kernel_with_and_without_the_compiled_step(name, monkeypatch):
    # same iterates and outcome, starts on the limits included (active set)
    robot = models.CATALOG[name]()
    jn, _ = joints_of(robot)
    runs = list(ik_starts(robot, jn, np.random.default_rng(11), 30))

    def attempts():
        out = []
        for T, q0 in runs:
            P = Problem(robot, robot.data, T, FULL_ROWS, jn)
            out.append(kernel.fast_attempt(P, q0.copy(), ErrorDamping(), _S))
        return out

    compiled = attempts()
    monkeypatch.setattr(kernel, "_c_step", None)
    python = attempts()
    for a, b in zip(compiled, python, strict=True):
        assert a.iterations == b.iterations and a.converged == b.converged
        np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-9)
        assert a.pos_error == pytest.approx(b.pos_error, abs=1e-9)


def test_ik_results_with_and_without_the_compiled_step(monkeypatch):
    robot = models.panda()
    rng = np.random.default_rng(12)
    cases = []
    for _ in range(40):
        q = robot.random_q(rng)
        q0 = np.clip(q + rng.normal(0, 0.1, 7), robot.qlim[:, 0], robot.qlim[:, 1])
        cases.append((robot.fk(q), q0))
    a = [ik(robot, T, q0) for T, q0 in cases]
    monkeypatch.setattr(kernel, "_c_step", None)
    b = [ik(robot, T, q0) for T, q0 in cases]
    for ra, rb, (T, _) in zip(a, b, cases, strict=True):
        assert ra.success and rb.success
        assert ra.iterations == rb.iterations
        np.testing.assert_allclose(ra.q, rb.q, rtol=0, atol=1e-9)
        H = robot.fk(ra.q)
        assert np.linalg.norm(H[:3, 3] - T[:3, 3]) <= 1e-6


def _rigid_cases(rng):
    from scipy.spatial.transform import Rotation

    for k in range(600):
        T = np.eye(4)
        T[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
        T[:3, 3] = rng.normal(size=3)
        kind = k % 6
        if kind == 1:  # noise around the 1e-6 tolerance
            T[:3, :3] += rng.normal(size=(3, 3)) * 10.0 ** rng.uniform(-7.5, -5.5)
        elif kind == 2:  # the last row off by about the tolerance
            T[3, int(rng.integers(4))] += rng.choice([-1, 1]) * 10.0 ** rng.uniform(
                -7, -5
            )
        elif kind == 3:  # a reflection
            T[:3, int(rng.integers(3))] *= -1.0
        elif kind == 4:  # non-finite entries
            T[int(rng.integers(4)), int(rng.integers(4))] = rng.choice(
                [np.nan, np.inf, -np.inf]
            )
        elif kind == 5:  # scaled
            T[:3, :3] *= 1.0 + rng.choice([-1, 1]) * 10.0 ** rng.uniform(-7.5, -5.5)
        yield T


def test_rigid_equals_the_python_rule():
    rigid = kernel._c_rigid
    rng = np.random.default_rng(21)
    seen = set()
    for T in _rigid_cases(rng):
        expected = kernel.is_rigid(T)
        seen.add(expected)
        assert rigid(T) is expected
        # any strides: the same matrix as a Fortran copy and a strided view
        assert rigid(np.asfortranarray(T)) is expected
        big = np.zeros((8, 8))
        big[::2, ::2] = T
        assert rigid(big[::2, ::2]) is expected
    assert seen == {True, False}
    T = np.eye(4)
    for other in (T.astype(np.float32), T[:3], T.reshape(4, 4, 1), T.tolist(), "T"):
        assert rigid(other) is False


def test_check_transform_without_the_compiled_check(monkeypatch):
    from robots.errors import InvalidArgument

    rng = np.random.default_rng(22)
    cases = list(_rigid_cases(rng))

    def outcome(T):
        try:
            return kernel.check_transform(T, "target") is T
        except InvalidArgument:
            return None

    a = [outcome(T) for T in cases]
    monkeypatch.setattr(kernel, "_c_rigid", None)
    assert a == [outcome(T) for T in cases]


def test_gaps_equal_the_python_form():
    gaps = kernel._c_gaps
    rng = np.random.default_rng(23)
    poses = list(_rigid_cases(rng))
    for H, T in zip(poses[:-1], poses[1:], strict=True):
        expected = kernel.pose_gaps(H, T)
        got = gaps(H, T)
        # (the same sums in the same order: bit-identical, NaN included)
        np.testing.assert_array_equal(got, expected)
        np.testing.assert_array_equal(gaps(np.asfortranarray(H), T[::1]), expected)
    T = np.eye(4)
    for bad in (T.astype(np.float32), T[:3], T.tolist()):
        with pytest.raises((ValueError, TypeError)):
            gaps(bad, T)
    with pytest.raises(TypeError):
        gaps(T)


def test_closed_form_check_without_the_compiled_gaps(monkeypatch):
    from planner.ik.kernel import check_exact

    robot = models.ur5()
    jn, _ = joints_of(robot)
    rng = np.random.default_rng(24)
    runs = []
    for _ in range(40):
        q = robot.random_q(rng)
        T = robot.fk(robot.random_q(rng) if rng.random() < 0.5 else q)
        runs.append((Problem(robot, robot.data, T, FULL_ROWS, jn), q))

    def outcomes():
        return [
            (a.converged, a.pos_error, a.rot_error)
            for a in (check_exact(P, q, _S) for P, q in runs)
        ]

    compiled = outcomes()
    monkeypatch.setattr(kernel, "_c_gaps", None)
    assert outcomes() == compiled
    assert {c for c, _, _ in compiled} == {True, False}
