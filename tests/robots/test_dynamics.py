"""Dynamics D, C, g of DH robots against closed forms and physical identities."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robots import ArmtrackError, DHLink, from_dh, models, perturb
from robots.errors import SingularMassMatrix
from tests.support.arms import SERIAL_MODELS

RNG_SEED = 7
ID_TOL = 1e-9  # identities that hold to rounding
FD_TOL = 1e-6  # finite-difference oracles


def _states(robot, count=8, seed=RNG_SEED):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield robot.random_q(rng), rng.normal(size=robot.n), rng.normal(size=robot.n)


def _dD_dq(robot, q, h=1e-6):
    """dD/dq_i by central differences, shape (n, n, n) with [i] = dD/dq_i."""
    out = np.empty((robot.n, robot.n, robot.n))
    for i in range(robot.n):
        e = np.zeros(robot.n)
        e[i] = h
        out[i] = (robot.mass_matrix(q + e) - robot.mass_matrix(q - e)) / (2 * h)
    return out


@pytest.mark.parametrize("name", SERIAL_MODELS)
def test_mass_matrix_is_symmetric_positive_definite(name):
    robot = models.CATALOG[name]()
    for q, _, _ in _states(robot):
        D = robot.mass_matrix(q)
        np.testing.assert_allclose(D, D.T, atol=ID_TOL)
        assert np.linalg.eigvalsh(D).min() > 0


@pytest.mark.parametrize("name", SERIAL_MODELS)
def test_christoffel_symbols_match_the_definition(name):
    # c_ijk = 1/2 (d d_kj/d q_i + d d_ki/d q_j - d d_ij/d q_k), D from finite differences
    robot = models.CATALOG[name]()
    for q, _, _ in _states(robot, count=3):
        dD = _dD_dq(robot, q)
        c_def = 0.5 * (
            np.einsum("ikj->ijk", dD)
            + np.einsum("jki->ijk", dD)
            - np.einsum("kij->ijk", dD)
        )
        np.testing.assert_allclose(robot.christoffel(q), c_def, atol=FD_TOL)


@pytest.mark.parametrize("name", SERIAL_MODELS)
def test_christoffel_contracted_with_qd_is_coriolis(name):
    robot = models.CATALOG[name]()
    for q, qd, _ in _states(robot):
        c = robot.christoffel(q)
        np.testing.assert_allclose(
            np.einsum("ijk,i->kj", c, qd), robot.coriolis(q, qd), atol=ID_TOL
        )


@pytest.mark.parametrize("name", SERIAL_MODELS)
def test_ddot_minus_two_c_is_skew_symmetric(name):
    robot = models.CATALOG[name]()
    h = 1e-6
    for q, qd, _ in _states(robot):
        D_dot = (robot.mass_matrix(q + h * qd) - robot.mass_matrix(q - h * qd)) / (
            2 * h
        )
        N = D_dot - 2 * robot.coriolis(q, qd)
        np.testing.assert_allclose(N + N.T, 0, atol=FD_TOL)


@pytest.mark.parametrize("name", SERIAL_MODELS)
def test_inverse_dynamics_equals_d_qdd_plus_c_qd_plus_g(name):
    robot = models.CATALOG[name]()
    for q, qd, qdd in _states(robot):
        tau = robot.mass_matrix(q) @ qdd + robot.coriolis(q, qd) @ qd + robot.gravity(q)
        np.testing.assert_allclose(robot.inverse_dynamics(q, qd, qdd), tau, atol=ID_TOL)
        np.testing.assert_allclose(
            robot.nonlinear_effects(q, qd),
            robot.coriolis(q, qd) @ qd + robot.gravity(q),
            atol=ID_TOL,
        )


@pytest.mark.parametrize("name", SERIAL_MODELS)
def test_forward_inverse_round_trip(name):
    robot = models.CATALOG[name]()
    for q, qd, qdd in _states(robot):
        tau = robot.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(robot.forward_dynamics(q, qd, tau), qdd, atol=1e-8)


@pytest.mark.parametrize("name", SERIAL_MODELS)
def test_gravity_is_gradient_of_potential_energy(name):
    robot = models.CATALOG[name]()
    h = 1e-6
    for q, _, _ in _states(robot, count=4):
        g_fd = np.array(
            [
                (robot.potential_energy(q + h * e) - robot.potential_energy(q - h * e))
                / (2 * h)
                for e in np.eye(robot.n)
            ]
        )
        np.testing.assert_allclose(robot.gravity(q), g_fd, atol=FD_TOL)


@pytest.mark.parametrize("name", ["planar_2r", "ur5", "panda"])
def test_power_balance_along_a_simulated_motion(name):
    # d/dt (K + P) = qd^T tau: integrate with RK4 under a smooth torque and compare
    # the energy change with the work done (trapezoid on a fine grid).
    robot = models.CATALOG[name]()
    rng = np.random.default_rng(3)
    q = robot.default_q.copy()
    qd = 0.3 * rng.normal(size=robot.n)
    amp = 0.2 * np.abs(robot.gravity(q)) + 0.5
    phase = rng.uniform(0, 2 * np.pi, robot.n)

    def tau(t):
        return robot.gravity(q0) * 0.0 + amp * np.sin(3 * t + phase)

    q0 = q.copy()

    def f(t, x):
        qq, vv = x[: robot.n], x[robot.n :]
        return np.concatenate([vv, robot.forward_dynamics(qq, vv, tau(t))])

    dt, steps = 5e-4, 600
    x = np.concatenate([q, qd])
    E0 = robot.kinetic_energy(q, qd) + robot.potential_energy(q)
    work, p_prev = 0.0, qd @ tau(0.0)
    for k in range(steps):
        t = k * dt
        k1 = f(t, x)
        k2 = f(t + dt / 2, x + dt / 2 * k1)
        k3 = f(t + dt / 2, x + dt / 2 * k2)
        k4 = f(t + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        p_now = x[robot.n :] @ tau(t + dt)
        work += 0.5 * dt * (p_prev + p_now)
        p_prev = p_now
    qe, ve = x[: robot.n], x[robot.n :]
    E1 = robot.kinetic_energy(qe, ve) + robot.potential_energy(qe)
    scale = max(1.0, abs(work))
    assert abs((E1 - E0) - work) < 1e-5 * scale


def _two_r_closed_form(l1, l2, lc1, lc2, m1, m2, I1, I2, g0, q, qd):
    """Spong §7.4.2, derived from K = 1/2 qd^T D qd and P = sum m_i g0 y_ci."""
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    d11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2
    d12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    d22 = m2 * lc2**2 + I2
    h = -m2 * l1 * lc2 * s2
    C = np.array([[h * qd[1], h * qd[0] + h * qd[1]], [-h * qd[0], 0.0]])
    g1 = (m1 * lc1 + m2 * l1) * g0 * math.cos(q[0]) + m2 * lc2 * g0 * math.cos(
        q[0] + q[1]
    )
    g2 = m2 * lc2 * g0 * math.cos(q[0] + q[1])
    return np.array([[d11, d12], [d12, d22]]), C, np.array([g1, g2]), h


def test_planar_2r_matches_the_textbook_closed_form():
    p = dict(
        l1=0.9, l2=0.7, lc1=0.4, lc2=0.3, m1=2.0, m2=1.5, I1=0.12, I2=0.07, g0=9.81
    )
    robot = models.planar_2r(**p)
    rng = np.random.default_rng(11)
    for _ in range(10):
        q, qd = rng.uniform(-3, 3, 2), rng.normal(size=2)
        D, C, g, h = _two_r_closed_form(*p.values(), q, qd)
        np.testing.assert_allclose(robot.mass_matrix(q), D, atol=1e-9)
        np.testing.assert_allclose(robot.coriolis(q, qd), C, atol=1e-9)
        np.testing.assert_allclose(robot.gravity(q), g, atol=1e-9)
        c = robot.christoffel(q)
        # c_121 = c_211 = c_221 = h, c_112 = -h, all others zero (indices 1-based)
        expected = np.zeros((2, 2, 2))
        expected[0, 1, 0] = expected[1, 0, 0] = expected[1, 1, 0] = h
        expected[0, 0, 1] = -h
        np.testing.assert_allclose(c, expected, atol=1e-9)


def test_cartesian_ppp_closed_form_dynamics():
    # Joint axes z0, z1, z2 are mutually orthogonal (z0 vertical): D is diagonal
    # with the masses each joint carries, C = 0 and only joint 1 lifts weight.
    m1, m2, m3, g0 = 7.0, 4.0, 2.5, 9.81
    robot = models.cartesian_ppp(m1, m2, m3, g0)
    rng = np.random.default_rng(5)
    for _ in range(5):
        q, qd = rng.uniform(0, 1, 3), rng.normal(size=3)
        np.testing.assert_allclose(
            robot.mass_matrix(q), np.diag([m1 + m2 + m3, m2 + m3, m3]), atol=1e-12
        )
        np.testing.assert_allclose(robot.coriolis(q, qd), 0, atol=1e-12)
        np.testing.assert_allclose(
            robot.gravity(q), [(m1 + m2 + m3) * g0, 0, 0], atol=1e-12
        )


def test_motor_inertia_is_reflected_through_the_gear_ratio_squared():
    def arm(jm, gr):
        # two links of length a along x, their COM halfway along
        return from_dh(
            [
                DHLink(
                    a,
                    0,
                    0,
                    0,
                    mass=m,
                    com=(-a / 2, 0, 0),
                    inertia=np.diag([0, i_rod, i_rod]),
                    motor_inertia=jm,
                    gear_ratio=gr,
                )
                for a, m, i_rod in ((0.5, 1.0, 0.02), (0.4, 0.8, 0.01))
            ]
        )

    direct, geared = arm(0.0, 1.0), arm(2e-4, 50.0)
    q = np.array([0.4, -0.9])
    np.testing.assert_allclose(
        geared.mass_matrix(q) - direct.mass_matrix(q),
        np.eye(2) * 2e-4 * 50.0**2,
        atol=1e-12,
    )
    qd, qdd = np.array([0.3, -0.2]), np.array([1.0, 2.0])
    np.testing.assert_allclose(
        geared.inverse_dynamics(q, qd, qdd) - direct.inverse_dynamics(q, qd, qdd),
        2e-4 * 50.0**2 * qdd,
        atol=1e-12,
    )


def test_perturb_scales_masses_and_leaves_the_original_alone():
    robot = models.ur5()
    q = robot.random_q(4)
    D0 = robot.mass_matrix(q)
    g0 = robot.gravity(q)
    heavy = perturb(robot, mass=1.1)
    # D and g are linear in (mass, inertia) with fixed COMs: a uniform factor scales them
    np.testing.assert_allclose(heavy.mass_matrix(q), 1.1 * D0, rtol=1e-12)
    np.testing.assert_allclose(heavy.gravity(q), 1.1 * g0, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(robot.mass_matrix(q), D0, atol=0)
    assert heavy.model is not robot.model


def test_forward_dynamics_of_a_massless_arm_raises():
    robot = from_dh([DHLink(0.5, 0, 0, 0), DHLink(0.5, 0, 0, 0)])
    with pytest.raises(SingularMassMatrix, match="mass matrix"):
        robot.forward_dynamics([0.1, 0.2], [0, 0], [0, 0])


def _same_inputs(x):
    """The same vector in forms that miss the inline fast path of Robot's calls."""
    return [
        list(x),  # a list
        x.astype(">f8"),  # byte-swapped (pinocchio would misread it)
        np.repeat(x, 2)[::2],  # a strided view
        x.astype(np.float32).astype(np.float64) * 0 + x,  # a fresh float64 copy
    ]


def _outcome(call, args):
    try:
        return np.array(call(*args))
    except ArmtrackError as err:
        return (type(err), err.argument)


@pytest.mark.parametrize("name", ["ur5", "panda", "cartesian_ppp"])
def test_fast_and_validated_paths_agree(name):
    # Robot's hot calls check float64 arrays inline and send anything else to the
    # validated path (robots.validation): both paths must give the same numbers
    # and the same errors (the inline check is the speed kernel, the validated
    # path the reference). A list takes the validated path.
    robot = models.CATALOG[name]()
    rng = np.random.default_rng(11)
    q, qd, qdd = robot.random_q(rng), rng.normal(size=robot.n), rng.normal(size=robot.n)
    calls = {
        "mass_matrix": (lambda a, b, c: robot.mass_matrix(a), 1),
        "coriolis": (lambda a, b, c: robot.coriolis(a, b), 2),
        "gravity": (lambda a, b, c: robot.gravity(a), 1),
        "inverse_dynamics": (robot.inverse_dynamics, 3),
        "forward_dynamics": (robot.forward_dynamics, 3),
    }
    for call, _ in calls.values():
        expected = np.array(call(q, qd, qdd))
        for a, b, c in zip(*(_same_inputs(v) for v in (q, qd, qdd)), strict=True):
            np.testing.assert_array_equal(call(a, b, c), expected)
    n = robot.n
    for call, used in calls.values():
        for value in (1e300, 1e49, 1e51, -1e60, np.nan, np.inf):
            for k in range(used):
                fast = [q, qd, qdd]
                fast[k] = np.full(n, value)
                slow = [list(v) for v in fast]
                a, b = _outcome(call, fast), _outcome(call, slow)
                if isinstance(a, tuple) or isinstance(b, tuple):
                    assert a == b, (value, k)
                else:
                    np.testing.assert_array_equal(a, b)
                if not np.isfinite(value):
                    assert isinstance(a, tuple) and a[1] in ("q", "qd", "qdd", "tau")
        for bad in (np.zeros(n + 1), np.zeros((2, n)), np.array(["a"] * n)):
            for k in range(used):
                args = [q, qd, qdd]
                args[k] = bad
                with pytest.raises(ArmtrackError):
                    call(*args)


def test_huge_inputs_are_refused_where_they_matter():
    # mass_matrix, gravity, coriolis bound their inputs (|x| < 1e50); inverse and
    # forward dynamics bound their result (which huge velocities or accelerations
    # show in) and then name the huge input
    robot = models.ur5()
    q = robot.random_q(3)
    with pytest.raises(ArmtrackError, match="magnitude below") as info:
        robot.mass_matrix(np.full(6, 1e60))
    assert info.value.argument == "q"
    for k, name in ((1, "qd"), (2, "qdd")):
        args = [q, np.zeros(6), np.zeros(6)]
        args[k] = np.full(6, 1e60)
        with pytest.raises(ArmtrackError, match="magnitude below") as info:
            robot.inverse_dynamics(*args)
        assert info.value.argument == name
    tau = robot.inverse_dynamics(q, np.zeros(6), np.zeros(6))
    with pytest.raises(ArmtrackError, match="magnitude below") as info:
        robot.forward_dynamics(q, np.zeros(6), tau + 1e60)
    assert info.value.argument == "tau"
    # a huge angle of a revolute joint is only an angle: both paths accept it
    far = q + 2 * np.pi * 1e60
    np.testing.assert_array_equal(
        robot.inverse_dynamics(far, np.zeros(6), np.zeros(6)),
        robot.inverse_dynamics(list(far), [0.0] * 6, [0.0] * 6),
    )
