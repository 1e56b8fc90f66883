"""robots.symbolic: derive() and lagrangian() against pinocchio and closed forms.

Oracles: the pinocchio path of robots.Robot (CRBA, Coriolis matrix, generalized
gravity) at random states; the textbook 2R closed forms derived by hand in this
file from Spong's definitions; exact symbolic identities.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
import sympy as sp

from robots import ArmtrackError, DHLink, from_dh, models, symbolic
from robots.lagrangian import LagrangianModel

NUM_TOL = 1e-9  # symbolic vs pinocchio numbers
SEED = 11


@cache
def _derived(name: str):
    robot = models.CATALOG[name]()
    eom = symbolic.derive(robot)
    return robot, eom, symbolic.compile_dynamics(eom)


def _random_states(n, count=5, seed=SEED):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(-math.pi, math.pi, n), rng.normal(size=n)


def _compare(robot, compiled, q, qd):
    n = robot.n
    ql, qdl = q.tolist(), qd.tolist()
    np.testing.assert_allclose(
        np.reshape(compiled.D(ql, []), (n, n)), robot.mass_matrix(q), atol=NUM_TOL
    )
    np.testing.assert_allclose(
        np.reshape(compiled.C(ql, qdl, []), (n, n)),
        robot.coriolis(q, qd),
        atol=NUM_TOL,
    )
    np.testing.assert_allclose(compiled.g(ql, []), robot.gravity(q), atol=NUM_TOL)
    np.testing.assert_allclose(
        np.reshape(compiled.christoffel(ql, []), (n, n, n)),
        robot.christoffel(q),
        atol=NUM_TOL,
    )
    qdd = np.linspace(-1, 1, n)
    np.testing.assert_allclose(
        compiled.tau(ql, qdl, qdd.tolist(), []),
        robot.inverse_dynamics(q, qd, qdd),
        atol=NUM_TOL,
    )
    np.testing.assert_allclose(
        compiled.V(ql, []), robot.potential_energy(q), atol=NUM_TOL
    )


@pytest.mark.parametrize("name", ["planar_2r", "planar_3r", "elbow_6dof"])
def test_derived_dynamics_equal_the_pinocchio_path(name):
    robot, _, compiled = _derived(name)
    for q, qd in _random_states(robot.n):
        _compare(robot, compiled, q, qd)


def _random_table(rng, kinds, convention):
    links = []
    for i, kind in enumerate(kinds):
        A = rng.normal(size=(3, 3))
        inertia = A @ A.T * 0.05 + np.eye(3) * 0.01
        links.append(
            DHLink(
                a=float(rng.uniform(0.1, 0.6)),
                alpha=float(rng.choice([0.0, math.pi / 2, -math.pi / 2, 0.7])),
                d=float(rng.uniform(0.0, 0.3)),
                theta=float(rng.uniform(-1, 1)) if kind == "prismatic" else 0.0,
                joint=kind,
                offset=float(rng.uniform(-0.5, 0.5)),
                mass=float(rng.uniform(0.5, 3.0)),
                com=tuple(rng.uniform(-0.2, 0.2, 3)),
                inertia=inertia,
                motor_inertia=float(rng.uniform(0, 1e-3)) if i != 1 else 0.0,
                gear_ratio=float(rng.uniform(1, 40)),
            )
        )
    return links


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_derive_handles_prismatic_joints_offsets_motors_base_and_conventions(
    convention,
):
    rng = np.random.default_rng(3)
    links = _random_table(rng, ["revolute", "prismatic", "revolute"], convention)
    base = np.eye(4)
    c, s = math.cos(0.4), math.sin(0.4)
    base[:3, :3] = [[1, 0, 0], [0, c, -s], [0, s, c]]
    base[:3, 3] = [0.1, -0.2, 0.3]
    robot = from_dh(links, convention=convention, base=base, gravity=(0.5, -1, -9.7))
    eom = symbolic.derive(robot)
    compiled = symbolic.compile_dynamics(eom)
    for q, qd in _random_states(3, count=4, seed=5):
        _compare(robot, compiled, q, qd)


def _two_r_closed_form(l1, lc1, lc2, m1, m2, I1, I2, g0, q1, q2):
    """Planar 2R by hand (Spong §7.4.2), from K = ½Σ m|v_c|² + ½Σ I ω², V = Σ m g y_c.

    v_c1 = lc1 q̇1 e'(q1); v_c2 = l1 q̇1 e'(q1) + lc2 (q̇1 + q̇2) e'(q1 + q2);
    ω1 = q̇1, ω2 = q̇1 + q̇2; e'(a)·e'(b) = cos(a − b).
    """
    c2 = sp.cos(q2)
    d11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2
    d12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    d22 = m2 * lc2**2 + I2
    D = sp.Matrix([[d11, d12], [d12, d22]])
    # Only d11, d12 depend on q2:  c_121 = c_211 = ½ ∂d11/∂q2,
    # c_221 = ∂d12/∂q2 − ½ ∂d22/∂q1, c_112 = ∂d21/∂q1 − ½ ∂d11/∂q2.
    h = -m2 * l1 * lc2 * sp.sin(q2)
    ch = {(1, 2, 1): h, (2, 1, 1): h, (2, 2, 1): h, (1, 1, 2): -h}
    V = g0 * (m1 * lc1 * sp.sin(q1) + m2 * (l1 * sp.sin(q1) + lc2 * sp.sin(q1 + q2)))
    g = sp.Matrix(
        [
            (m1 * lc1 + m2 * l1) * g0 * sp.cos(q1) + m2 * lc2 * g0 * sp.cos(q1 + q2),
            m2 * lc2 * g0 * sp.cos(q1 + q2),
        ]
    )
    return D, ch, V, g


TWO_R = dict(l1=0.8, l2=0.6, lc1=0.3, lc2=0.25, m1=2.0, m2=1.5, I1=0.05, I2=0.03)


def test_derive_2r_equals_the_hand_derived_closed_form_exactly():
    robot = models.planar_2r(**TWO_R, g0=9.81)
    eom = symbolic.derive(robot)
    q1, q2 = eom.q
    R = {k: sp.Rational(str(v)) for k, v in TWO_R.items()}
    D, ch, V, g = _two_r_closed_form(
        R["l1"], R["lc1"], R["lc2"], R["m1"], R["m2"], R["I1"], R["I2"],
        sp.Rational("9.81"), q1, q2,
    )  # fmt: skip
    assert sp.simplify(eom.D - D) == sp.zeros(2, 2)
    assert sp.simplify(eom.g - g) == sp.zeros(2, 1)
    assert sp.simplify(eom.V - V) == 0
    for i in range(1, 3):
        for j in range(1, 3):
            for k in range(1, 3):
                expected = ch.get((i, j, k), 0)
                assert sp.simplify(eom.c(i, j, k) - expected) == 0, (i, j, k)


def test_hand_derived_2r_closed_form_matches_pinocchio_numbers():
    robot = models.planar_2r(**TWO_R)
    q1, q2 = sp.symbols("q1 q2")
    D, ch, _, g = _two_r_closed_form(
        *(TWO_R[k] for k in ("l1", "lc1", "lc2", "m1", "m2", "I1", "I2")),
        9.81, q1, q2,
    )  # fmt: skip
    fD = sp.lambdify([q1, q2], D)
    fg = sp.lambdify([q1, q2], g)
    for q, _ in _random_states(2):
        np.testing.assert_allclose(fD(*q), robot.mass_matrix(q), atol=NUM_TOL)
        np.testing.assert_allclose(np.ravel(fg(*q)), robot.gravity(q), atol=NUM_TOL)
        c = robot.christoffel(q)
        for (i, j, k), expr in ch.items():
            val = float(expr.subs({q1: q[0], q2: q[1]}))
            assert c[i - 1, j - 1, k - 1] == pytest.approx(val, abs=NUM_TOL)


def test_lagrangian_from_closed_form_2r_matches_derive():
    q1, q2 = sp.symbols("q1 q2", real=True)
    p = sp.symbols("l1 lc1 lc2 m1 m2 I1 I2 g0", positive=True)
    D, ch, V, g = _two_r_closed_form(*p, q1, q2)
    eom = symbolic.lagrangian(D, V, [q1, q2])
    assert sp.simplify(eom.g - g) == sp.zeros(2, 1)
    for (i, j, k), expr in ch.items():
        assert sp.simplify(eom.c(i, j, k) - expr) == 0
    # c_ijk = c_jik and C q̇ = Σ_ij c_ijk q̇_i q̇_j
    qd = sp.Matrix(eom.qd)
    for k in range(2):
        quad = sum(
            eom.christoffel[i, j, k] * qd[i] * qd[j] for i in range(2) for j in range(2)
        )
        assert sp.simplify((eom.C * qd)[k] - quad) == 0
    assert sp.simplify(eom.tau - (eom.D * sp.Matrix(eom.qdd) + eom.C * qd + eom.g)) == (
        sp.zeros(2, 1)
    )
    assert set(eom.params) == set(p)


def test_ddot_minus_two_c_is_skew_symbolically():
    _, eom, _ = _derived("planar_3r")
    Ddot = sp.zeros(3, 3)
    for q, qd in zip(eom.q, eom.qd, strict=True):
        Ddot += eom.D.diff(q) * qd
    N = Ddot - 2 * eom.C
    assert sp.simplify(sp.expand(N + N.T)) == sp.zeros(3, 3)


def test_latex_lists_d_c_g_and_the_christoffel_symbols():
    _, eom, _ = _derived("planar_2r")
    text = eom.latex()
    names = eom.symbol_names()
    assert "D(q) = " + sp.latex(eom.D, symbol_names=names) in text
    assert "g(q) = " + sp.latex(eom.g, symbol_names=names) in text
    assert r"C(q, \dot{q}) = " in text
    assert "c_{121} = c_{211} = " in text
    assert r"\dot{q}_{2}" in text


def test_subs_and_from_equations_give_a_model_with_the_same_numbers():
    q1, q2 = sp.symbols("q1 q2", real=True)
    p = sp.symbols("l1 lc1 lc2 m1 m2 I1 I2 g0", positive=True)
    D, _, V, _ = _two_r_closed_form(*p, q1, q2)
    eom = symbolic.lagrangian(D, V, [q1, q2])
    values = {**{k: TWO_R[k] for k in ("l1", "lc1", "lc2", "m1", "m2", "I1", "I2")}}
    values["g0"] = 9.81
    model = LagrangianModel.from_equations(eom, values)
    robot = models.planar_2r(**TWO_R)
    for q, qd in _random_states(2):
        np.testing.assert_allclose(
            model.coriolis(q, qd), robot.coriolis(q, qd), atol=NUM_TOL
        )
    sub = eom.subs(values)
    assert sub.params == ()
    f = sp.lambdify([q1, q2], sub.D)
    np.testing.assert_allclose(f(0.3, -0.7), robot.mass_matrix([0.3, -0.7]), atol=1e-12)


# ------------------------------------------------------------------ bad input
def test_lagrangian_rejects_a_non_symmetric_d():
    q1, q2 = sp.symbols("q1 q2")
    with pytest.raises(ArmtrackError, match="D must be symmetric"):
        symbolic.lagrangian([[1, sp.cos(q2)], [0, 1]], 0, [q1, q2])


def test_lagrangian_rejects_d_of_the_wrong_shape():
    q1, q2 = sp.symbols("q1 q2")
    with pytest.raises(ArmtrackError, match=r"D must be an 2x2 matrix"):
        symbolic.lagrangian([[1, 0, 0], [0, 1, 0]], 0, [q1, q2])


def test_lagrangian_rejects_non_symbol_coordinates():
    q1 = sp.Symbol("q1")
    with pytest.raises(ArmtrackError, match="q must be a sequence of sympy Symbols"):
        symbolic.lagrangian([[1, 0], [0, 1]], 0, [q1, sp.cos(q1)])
    with pytest.raises(ArmtrackError, match="q must be distinct symbols"):
        symbolic.lagrangian([[1, 0], [0, 1]], 0, [q1, q1])


def test_lagrangian_rejects_a_vector_potential_and_velocity_dependence():
    q1, q2 = sp.symbols("q1 q2")
    with pytest.raises(ArmtrackError, match="V must be a scalar"):
        symbolic.lagrangian([[1, 0], [0, 1]], [q1, q2], [q1, q2])
    qd1 = sp.Symbol("qd1", real=True)
    with pytest.raises(ArmtrackError, match="D and V must depend on q"):
        symbolic.lagrangian([[1 + qd1**2, 0], [0, 1]], 0, [q1, q2])


def test_derive_rejects_bad_tables_and_options():
    with pytest.raises(ArmtrackError, match="at least one DHLink"):
        symbolic.derive([])
    with pytest.raises(ArmtrackError, match=r"links\[0\] must be a DHLink"):
        symbolic.derive([(1.0, 0.0, 0.0, 0.0)])
    links = [DHLink(1.0, 0.0, 0.0, 0.0, mass=1.0)]
    with pytest.raises(ArmtrackError, match="convention must be 'standard' or"):
        symbolic.derive(links, convention="craig")
    with pytest.raises(ArmtrackError, match="gravity must be a vector of length 3"):
        symbolic.derive(links, gravity=(0.0, -9.81))


def test_subs_rejects_an_unknown_parameter():
    q1 = sp.Symbol("q1")
    m = sp.Symbol("m")
    eom = symbolic.lagrangian([[m]], 0, [q1])
    with pytest.raises(ArmtrackError, match="unknown parameter 'mass'"):
        eom.subs({"mass": 1.0})
