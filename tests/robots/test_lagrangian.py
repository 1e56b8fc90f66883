"""LagrangianModel: physical identities, the 2R cross-check against pinocchio, errors.

Oracles: finite differences of D along q̇ (Ḋ − 2C skew), the Christoffel
contraction, energy balance along an RK4-simulated motion, and the pinocchio
dynamics of robots.models.planar_2r for a model built from the hand-derived 2R
closed forms D(q), V(q).
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from robots import ArmtrackError, models, perturb
from robots.errors import SingularMassMatrix
from robots.lagrangian import LagrangianModel
from robots.protocols import DynamicsModel

ID_TOL = 1e-9  # identities that hold to rounding
FD_TOL = 1e-6  # central finite differences, h = 1e-6
ENERGY_TOL = 1e-7  # RK4 (dt = 1e-3) energy balance, relative to the energy scale
SEED = 21

TWO_R = dict(l1=0.8, lc1=0.3, lc2=0.25, m1=2.0, m2=1.5, I1=0.05, I2=0.03, g0=9.81)


def _two_r_model(**kw):
    """The direct-drive 2R from its closed forms (derived by hand, Spong §7.4.2)."""
    q1, q2 = sp.symbols("q1 q2", real=True)
    l1, lc1, lc2, m1, m2, I1, I2, g0 = sp.symbols(
        "l1 lc1 lc2 m1 m2 I1 I2 g0", positive=True
    )
    c2 = sp.cos(q2)
    d11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2
    d12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    d22 = m2 * lc2**2 + I2
    V = g0 * (m1 * lc1 * sp.sin(q1) + m2 * (l1 * sp.sin(q1) + lc2 * sp.sin(q1 + q2)))
    return LagrangianModel(
        [[d11, d12], [d12, d22]], V, [q1, q2], params={**TWO_R, **kw}, name="2r"
    )


MODELS = {
    "remote_2link": lambda: models.remote_2link(),
    "five_bar": lambda: models.five_bar(m3=1.3, lc3=0.4),
    "five_bar_decoupled": lambda: models.five_bar(decoupled=True),
    "closed_form_2r": _two_r_model,
}


def _states(n, count=6, seed=SEED):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield (
            rng.uniform(-math.pi, math.pi, n),
            rng.normal(size=n),
            rng.normal(size=n),
        )


@pytest.fixture(scope="module", params=list(MODELS))
def model(request):
    return MODELS[request.param]()


def test_model_satisfies_the_dynamics_protocol(model):
    assert isinstance(model, DynamicsModel)
    assert model.n == 2
    assert model.qlim.shape == (2, 2)
    for lim in (model.vlim, model.alim, model.tau_lim, model.jlim):
        assert lim.shape == (2,)


def test_mass_matrix_is_symmetric_positive_definite(model):
    for q, _, _ in _states(2):
        D = model.mass_matrix(q)
        np.testing.assert_allclose(D, D.T, atol=ID_TOL)
        assert np.linalg.eigvalsh(D).min() > 0


def test_ddot_minus_two_c_is_skew_symmetric(model):
    h = 1e-6
    for q, qd, _ in _states(2):
        Ddot = (model.mass_matrix(q + h * qd) - model.mass_matrix(q - h * qd)) / (2 * h)
        N = Ddot - 2 * model.coriolis(q, qd)
        np.testing.assert_allclose(N + N.T, 0.0, atol=FD_TOL)


def test_christoffel_contracted_with_qd_is_coriolis(model):
    for q, qd, _ in _states(2):
        c = model.christoffel(q)
        np.testing.assert_allclose(
            np.einsum("ijk,i->kj", c, qd), model.coriolis(q, qd), atol=ID_TOL
        )
        np.testing.assert_allclose(c, np.swapaxes(c, 0, 1), atol=ID_TOL)


def test_christoffel_symbols_match_the_definition_by_finite_differences(model):
    h = 1e-6
    for q, _, _ in _states(2, count=3):
        dD = np.array(
            [
                (model.mass_matrix(q + h * e) - model.mass_matrix(q - h * e)) / (2 * h)
                for e in np.eye(2)
            ]
        )  # dD[i, a, b] = ∂d_ab/∂q_i
        c = 0.5 * (
            np.einsum("ikj->ijk", dD)
            + np.einsum("jki->ijk", dD)
            - np.einsum("kij->ijk", dD)
        )
        np.testing.assert_allclose(model.christoffel(q), c, atol=FD_TOL)


def test_gravity_is_the_gradient_of_the_potential(model):
    h = 1e-6
    for q, _, _ in _states(2, count=3):
        grad = [
            (model.potential_energy(q + h * e) - model.potential_energy(q - h * e))
            / (2 * h)
            for e in np.eye(2)
        ]
        np.testing.assert_allclose(model.gravity(q), grad, atol=FD_TOL)


def test_inverse_dynamics_is_d_qdd_plus_c_qd_plus_g_and_forward_inverts_it(model):
    for q, qd, qdd in _states(2):
        tau = model.inverse_dynamics(q, qd, qdd)
        expected = (
            model.mass_matrix(q) @ qdd + model.coriolis(q, qd) @ qd + model.gravity(q)
        )
        np.testing.assert_allclose(tau, expected, atol=ID_TOL)
        np.testing.assert_allclose(model.forward_dynamics(q, qd, tau), qdd, atol=ID_TOL)
        np.testing.assert_allclose(
            model.nonlinear_effects(q, qd),
            model.coriolis(q, qd) @ qd + model.gravity(q),
            atol=ID_TOL,
        )
        assert model.kinetic_energy(q, qd) == pytest.approx(
            0.5 * qd @ model.mass_matrix(q) @ qd, abs=ID_TOL
        )


def test_power_balance_along_a_simulated_motion(model):
    # d/dt (K + P) = q̇ᵀ τ: integrate with RK4 under a smooth torque and compare the
    # energy change with the work done (Simpson's rule on the same samples).
    def tau_of(t):
        return np.array([2.0 * math.sin(3 * t), -1.0 + math.cos(5 * t)])

    def f(t, x):
        return np.concatenate([x[2:], model.forward_dynamics(x[:2], x[2:], tau_of(t))])

    dt, steps = 1e-3, 400
    x = np.array([0.3, -0.5, 0.4, -0.2])
    ts = np.arange(steps + 1) * dt
    power = np.empty(steps + 1)
    energy0 = model.kinetic_energy(x[:2], x[2:]) + model.potential_energy(x[:2])
    for k, t in enumerate(ts):
        power[k] = x[2:] @ tau_of(t)
        if k == steps:
            break
        k1 = f(t, x)
        k2 = f(t + dt / 2, x + dt / 2 * k1)
        k3 = f(t + dt / 2, x + dt / 2 * k2)
        k4 = f(t + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    energy1 = model.kinetic_energy(x[:2], x[2:]) + model.potential_energy(x[:2])
    work = (
        dt
        / 3
        * (power[0] + power[-1] + 4 * power[1:-1:2].sum() + 2 * power[2:-1:2].sum())
    )
    scale = max(1.0, abs(energy0), abs(energy1))
    assert abs((energy1 - energy0) - work) < ENERGY_TOL * scale
    assert abs(work) > 1e-2  # the test moved the arm


def test_closed_form_2r_equals_pinocchio_planar_2r():
    lag = _two_r_model()
    robot = models.planar_2r(l2=0.6, **TWO_R)
    for q, qd, qdd in _states(2, count=8):
        np.testing.assert_allclose(
            lag.mass_matrix(q), robot.mass_matrix(q), atol=ID_TOL
        )
        np.testing.assert_allclose(
            lag.coriolis(q, qd), robot.coriolis(q, qd), atol=ID_TOL
        )
        np.testing.assert_allclose(
            lag.christoffel(q), robot.christoffel(q), atol=ID_TOL
        )
        np.testing.assert_allclose(lag.gravity(q), robot.gravity(q), atol=ID_TOL)
        np.testing.assert_allclose(
            lag.inverse_dynamics(q, qd, qdd),
            robot.inverse_dynamics(q, qd, qdd),
            atol=ID_TOL,
        )
        tau = np.array([1.5, -0.7])
        np.testing.assert_allclose(
            lag.forward_dynamics(q, qd, tau),
            robot.forward_dynamics(q, qd, tau),
            atol=ID_TOL,
        )
        assert lag.potential_energy(q) == pytest.approx(
            robot.potential_energy(q), abs=ID_TOL
        )


def test_symbolic_views_have_the_parameter_values_substituted():
    lag = _two_r_model()
    q1, q2 = lag.equations.q
    f = sp.lambdify([q1, q2], lag.D)
    np.testing.assert_allclose(f(0.2, 1.1), lag.mass_matrix([0.2, 1.1]), atol=1e-12)
    fg = sp.lambdify([q1, q2], lag.g)
    np.testing.assert_allclose(np.ravel(fg(0.2, 1.1)), lag.gravity([0.2, 1.1]))
    assert lag.D.free_symbols <= {q1, q2}
    assert "D(q) = " in lag.latex() and "m_{2}" in lag.latex()
    assert "m_{2}" not in lag.latex(numeric=True)


def test_perturbed_scales_masses_and_inertias_and_leaves_the_original():
    lag = _two_r_model()
    q, qd = np.array([0.4, -1.0]), np.array([0.3, 0.8])
    D0, C0, g0 = lag.mass_matrix(q), lag.coriolis(q, qd), lag.gravity(q)
    # D, C and g are linear in the masses and inertias jointly.
    big = perturb(lag, mass=1.1)
    np.testing.assert_allclose(big.mass_matrix(q), 1.1 * D0, rtol=1e-12)
    np.testing.assert_allclose(big.coriolis(q, qd), 1.1 * C0, rtol=1e-12)
    np.testing.assert_allclose(big.gravity(q), 1.1 * g0, rtol=1e-12)
    np.testing.assert_allclose(lag.mass_matrix(q), D0, rtol=0)
    # inertia only: d22 = m2 lc2² + I2 changes by exactly 0.5 I2
    only_i = lag.perturbed(mass=1.0, inertia=1.5)
    d22 = only_i.mass_matrix(q)[1, 1]
    assert d22 == pytest.approx(D0[1, 1] + 0.5 * TWO_R["I2"], abs=1e-12)
    np.testing.assert_allclose(only_i.gravity(q), g0, rtol=1e-12)


def test_import_robots_does_not_import_sympy():
    code = (
        "import sys, robots; robots.models.planar_2r(); print('sympy' in sys.modules)"
    )
    root = Path(__file__).resolve().parents[2]
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=root
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


# ------------------------------------------------------------------ bad input
def test_singular_mass_matrix_raises_in_forward_dynamics():
    q1, q2 = sp.symbols("q1 q2")
    m = sp.Symbol("m")
    lag = LagrangianModel([[m, 0], [0, 0]], 0, [q1, q2], params={"m": 1.0})
    with pytest.raises(SingularMassMatrix, match="singular"):
        lag.forward_dynamics([0.0, 0.0], [0.0, 0.0], [1.0, 1.0])
    q3 = sp.Symbol("q3")
    lag3 = LagrangianModel(
        [[m, m, 0], [m, m, 0], [0, 0, 1]], 0, [q1, q2, q3], params={"m": 2.0}
    )
    with pytest.raises(SingularMassMatrix, match="singular"):
        lag3.forward_dynamics(np.zeros(3), np.zeros(3), np.ones(3))


def test_state_arguments_are_validated(model):
    with pytest.raises(ArmtrackError, match="q must be a vector of length 2"):
        model.mass_matrix([0.0, 0.0, 0.0])
    with pytest.raises(ArmtrackError, match="qd must be finite"):
        model.coriolis([0.0, 0.0], [0.0, float("nan")])
    with pytest.raises(ArmtrackError, match="tau must be a vector of length 2"):
        model.forward_dynamics([0.0, 0.0], [0.0, 0.0], "ab")
    with pytest.raises(ArmtrackError, match="qdd must be finite"):
        model.inverse_dynamics([0.0, 0.0], [0.0, 0.0], [math.inf, 0.0])


def test_parameters_must_be_complete_known_and_finite():
    q1 = sp.Symbol("q1")
    m, k = sp.symbols("m k")
    with pytest.raises(ArmtrackError, match=r"missing \['k'\]"):
        LagrangianModel([[m]], k * sp.cos(q1), [q1], params={"m": 1.0})
    with pytest.raises(ArmtrackError, match="unknown parameter 'mass'"):
        LagrangianModel([[m]], 0, [q1], params={"m": 1.0, "mass": 2.0})
    with pytest.raises(ArmtrackError, match=r"params\['m'\] must be finite"):
        LagrangianModel([[m]], 0, [q1], params={"m": float("nan")})


def test_limits_are_validated():
    q1, q2 = sp.symbols("q1 q2")
    D = [[1, 0], [0, 1]]
    with pytest.raises(ArmtrackError, match="qlim must have min <= max"):
        LagrangianModel(D, 0, [q1, q2], qlim=[(1.0, -1.0), (0.0, 1.0)])
    with pytest.raises(ArmtrackError, match=r"qlim must be an array of shape \(2, 2\)"):
        LagrangianModel(D, 0, [q1, q2], qlim=[1.0, 2.0])
    with pytest.raises(ArmtrackError, match="vlim must be > 0"):
        LagrangianModel(D, 0, [q1, q2], vlim=-1.0)
    with pytest.raises(ArmtrackError, match="joint_types must be 2 entries"):
        LagrangianModel(D, 0, [q1, q2], joint_types=["revolute", "helical"])


def test_perturbed_rejects_bad_factors_and_models_without_mass_parameters():
    lag = _two_r_model()
    with pytest.raises(ArmtrackError, match="mass must be > 0"):
        lag.perturbed(mass=-1.0)
    q1 = sp.Symbol("q1")
    k = sp.Symbol("k")
    rigid = LagrangianModel([[k]], 0, [q1], params={"k": 1.0})
    with pytest.raises(ArmtrackError, match="no mass parameters"):
        rigid.perturbed(mass=1.2)
