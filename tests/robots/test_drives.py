"""Drive arrangements: remote_2link and five_bar against independent oracles.

Oracles: kinetic and potential energy computed here directly from the COM
positions/velocities of each link (numpy, no sympy); the direct-drive planar_2r
on pinocchio, related to the belt-driven arm by the coordinate change
p = T q (T = [[1, 0], [1, 1]]) and τ_q = Tᵀ τ_p; closed forms derived by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from robots import ArmtrackError, models

ID_TOL = 1e-9
SEED = 5

REMOTE = dict(l1=0.9, l2=0.7, lc1=0.4, lc2=0.3, m1=2.5, m2=1.2, I1=0.07, I2=0.04)
FIVE = dict(
    l1=0.6, l2=0.4, lc1=0.3, lc2=0.2, lc3=0.35, lc4=0.15,
    m1=1.0, m2=0.8, m3=0.6, m4=1.1, I1=0.03, I2=0.02, I3=0.025, I4=0.035,
)  # fmt: skip
T = np.array([[1.0, 0.0], [1.0, 1.0]])  # p = T q


def _e(x):
    return np.array([math.cos(x), math.sin(x)])


def _de(x):  # d e(x) / dx
    return np.array([-math.sin(x), math.cos(x)])


def _states(count=6, seed=SEED):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(-math.pi, math.pi, 2), rng.normal(size=2), rng.normal(size=2)


def _energies_remote(p, pd, P, g0=9.81):
    v1 = P["lc1"] * pd[0] * _de(p[0])
    v2 = P["l1"] * pd[0] * _de(p[0]) + P["lc2"] * pd[1] * _de(p[1])
    K = 0.5 * (P["m1"] * v1 @ v1 + P["m2"] * v2 @ v2)
    K += 0.5 * (P["I1"] * pd[0] ** 2 + P["I2"] * pd[1] ** 2)
    y1 = P["lc1"] * math.sin(p[0])
    y2 = P["l1"] * math.sin(p[0]) + P["lc2"] * math.sin(p[1])
    return K, g0 * (P["m1"] * y1 + P["m2"] * y2)


def _energies_five_bar(q, qd, P, g0=9.81):
    e1, e2, de1, de2 = _e(q[0]), _e(q[1]), _de(q[0]), _de(q[1])
    r = [
        P["lc1"] * e1,
        P["lc2"] * e2,
        P["l2"] * e2 + P["lc3"] * e1,
        P["l1"] * e1 - P["lc4"] * e2,
    ]
    v = [
        P["lc1"] * qd[0] * de1,
        P["lc2"] * qd[1] * de2,
        P["l2"] * qd[1] * de2 + P["lc3"] * qd[0] * de1,
        P["l1"] * qd[0] * de1 - P["lc4"] * qd[1] * de2,
    ]
    w = [qd[0], qd[1], qd[0], qd[1]]  # links 1, 3 turn with q1; 2, 4 with q2
    m = [P["m1"], P["m2"], P["m3"], P["m4"]]
    inertia = [P["I1"], P["I2"], P["I3"], P["I4"]]
    K = sum(
        0.5 * mi * vi @ vi + 0.5 * Ii * wi**2
        for mi, vi, Ii, wi in zip(m, v, inertia, w, strict=True)
    )
    V = g0 * sum(mi * ri[1] for mi, ri in zip(m, r, strict=True))
    return K, V


# ------------------------------------------------------------------- energies
@pytest.mark.parametrize(
    ("factory", "params", "energies"),
    [
        pytest.param(models.remote_2link, REMOTE, _energies_remote, id="remote_2link"),
        pytest.param(models.five_bar, FIVE, _energies_five_bar, id="five_bar"),
    ],
)
def test_energies_match_the_link_kinematics(factory, params, energies):
    arm = factory(**params)
    for q, qd, _ in _states():
        K, V = energies(q, qd, params)
        assert arm.kinetic_energy(q, qd) == pytest.approx(K, abs=ID_TOL)
        assert arm.potential_energy(q) == pytest.approx(V, abs=ID_TOL)


# --------------------------------------------------------------- remote_2link
def test_remote_mass_matrix_closed_form():
    arm = models.remote_2link(**REMOTE)
    P = REMOTE
    for p, _, _ in _states():
        d12 = P["m2"] * P["l1"] * P["lc2"] * math.cos(p[1] - p[0])
        expected = [
            [P["m1"] * P["lc1"] ** 2 + P["m2"] * P["l1"] ** 2 + P["I1"], d12],
            [d12, P["m2"] * P["lc2"] ** 2 + P["I2"]],
        ]
        np.testing.assert_allclose(arm.mass_matrix(p), expected, atol=ID_TOL)


def test_remote_has_no_cross_term_but_keeps_the_centrifugal_terms():
    arm = models.remote_2link(**REMOTE)
    eom = arm.equations
    for ijk in [(1, 1, 1), (1, 2, 1), (2, 1, 1), (1, 2, 2), (2, 1, 2), (2, 2, 2)]:
        assert eom.c(*ijk) == 0, ijk  # exactly zero symbolically
    h = REMOTE["m2"] * REMOTE["l1"] * REMOTE["lc2"]
    for p, pd, _ in _states():
        c = arm.christoffel(p)
        assert c[0, 1].tolist() == [0.0, 0.0] and c[1, 0].tolist() == [0.0, 0.0]
        s = math.sin(p[1] - p[0])
        assert c[1, 1, 0] == pytest.approx(-h * s, abs=ID_TOL)  # c221
        assert c[0, 0, 1] == pytest.approx(h * s, abs=ID_TOL)  # c112
        Cqd = arm.coriolis(p, pd) @ pd
        np.testing.assert_allclose(
            Cqd, [-h * s * pd[1] ** 2, h * s * pd[0] ** 2], atol=ID_TOL
        )
    assert abs(arm.christoffel([0.1, 1.2])[1, 1, 0]) > 0.1  # centrifugal term is real


def test_remote_equals_the_direct_drive_arm_in_absolute_coordinates():
    # Same links; p = T q, ṗ = T q̇, and by virtual work τ_q = Tᵀ τ_p.
    arm = models.remote_2link(**REMOTE)
    robot = models.planar_2r(**REMOTE)
    for q, qd, qdd in _states(count=8):
        tau_p = arm.inverse_dynamics(T @ q, T @ qd, T @ qdd)
        np.testing.assert_allclose(
            T.T @ tau_p, robot.inverse_dynamics(q, qd, qdd), atol=ID_TOL
        )
        np.testing.assert_allclose(
            T.T @ arm.mass_matrix(T @ q) @ T, robot.mass_matrix(q), atol=ID_TOL
        )
        np.testing.assert_allclose(
            T.T @ arm.gravity(T @ q), robot.gravity(q), atol=ID_TOL
        )


# ------------------------------------------------------------------- five_bar
def test_five_bar_mass_matrix_closed_form():
    arm = models.five_bar(**FIVE)
    P = FIVE
    d11 = P["m1"] * P["lc1"] ** 2 + P["m3"] * P["lc3"] ** 2 + P["m4"] * P["l1"] ** 2
    d11 += P["I1"] + P["I3"]
    d22 = P["m2"] * P["lc2"] ** 2 + P["m3"] * P["l2"] ** 2 + P["m4"] * P["lc4"] ** 2
    d22 += P["I2"] + P["I4"]
    k = P["m3"] * P["l2"] * P["lc3"] - P["m4"] * P["l1"] * P["lc4"]
    for q, _, _ in _states():
        d12 = k * math.cos(q[1] - q[0])
        np.testing.assert_allclose(
            arm.mass_matrix(q), [[d11, d12], [d12, d22]], atol=ID_TOL
        )


def test_five_bar_is_coupled_when_the_condition_fails():
    arm = models.five_bar(**FIVE)  # m3 l2 lc3 = 0.084 != m4 l1 lc4 = 0.099
    default = models.five_bar()
    for model in (arm, default):
        q, qd = np.array([0.2, 1.3]), np.array([0.7, -0.4])
        assert abs(model.mass_matrix(q)[0, 1]) > 1e-3
        assert np.abs(model.coriolis(q, qd)).max() > 1e-3


def test_five_bar_decoupled_argument_makes_d_diagonal_and_c_zero_exactly():
    P = {k: v for k, v in FIVE.items() if k != "lc4"}
    arm = models.five_bar(**P, decoupled=True)
    need = P["m3"] * P["l2"] * P["lc3"] / (P["m4"] * P["l1"])
    assert arm.factory_kwargs["decoupled"] is True
    eom = arm.equations
    assert eom.D[0, 1] == 0 and eom.D[1, 0] == 0
    assert all(e == 0 for e in eom.C) and all(
        e == 0 for e in sp.flatten(eom.christoffel.tolist())
    )
    for q, qd, _ in _states():
        D = arm.mass_matrix(q)
        assert D[0, 1] == 0.0 and D[1, 0] == 0.0
        assert not np.any(arm.coriolis(q, qd))
        # each joint's gravity torque depends on its own angle only
        g = arm.gravity(q)
        assert arm.gravity([q[0], q[1] + 0.7])[0] == g[0]
        assert arm.gravity([q[0] - 0.4, q[1]])[1] == g[1]
        K, V = _energies_five_bar(q, qd, {**P, "lc4": need})
        assert arm.kinetic_energy(q, qd) == pytest.approx(K, abs=ID_TOL)
        assert arm.potential_energy(q) == pytest.approx(V, abs=ID_TOL)


def test_five_bar_with_an_lc4_meeting_the_condition_decouples_and_a_near_miss_not():
    base = dict(l1=1.0, l2=1.0, m3=1.0, m4=1.0, lc3=0.4)
    exact = models.five_bar(**base, lc4=0.4)
    near = models.five_bar(**base, lc4=0.401)
    q, qd = np.array([0.3, -1.1]), np.array([1.0, 2.0])
    assert exact.mass_matrix(q)[0, 1] == 0.0
    assert not np.any(exact.coriolis(q, qd))
    assert near.mass_matrix(q)[0, 1] != 0.0
    assert np.abs(near.coriolis(q, qd)).max() > 1e-4


def test_catalog_lists_the_drive_models():
    for name in ("remote_2link", "five_bar"):
        model = models.CATALOG[name]()
        assert model.n == 2 and model.name.startswith(name)
        np.testing.assert_allclose(model.gravity_vector, [0.0, -9.81, 0.0])


def test_perturbed_drive_models_keep_their_factory_and_decoupling():
    arm = models.five_bar(decoupled=True)
    heavy = arm.perturbed(mass=1.2)
    assert heavy.factory is models.five_bar
    assert heavy.factory_kwargs["m3"] == pytest.approx(1.2 * arm.factory_kwargs["m3"])
    q, qd = np.array([0.3, 0.9]), np.array([-1.0, 0.5])
    np.testing.assert_allclose(heavy.mass_matrix(q), 1.2 * arm.mass_matrix(q))
    assert not np.any(heavy.coriolis(q, qd))
    remote = models.remote_2link(**REMOTE)
    rebuilt = remote.factory(**remote.perturbed(mass=1.3).factory_kwargs)
    np.testing.assert_allclose(
        rebuilt.mass_matrix(q), 1.3 * remote.mass_matrix(q), rtol=1e-12
    )


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    ("factory", "kwargs", "message"),
    [
        (models.remote_2link, {"l1": -1.0}, "l1 must be > 0"),
        (models.remote_2link, {"m2": 0.0}, "m2 must be > 0"),
        (models.remote_2link, {"I1": -0.1}, "I1 must be >= 0"),
        (models.remote_2link, {"lc2": float("nan")}, "lc2 must be finite"),
        (models.remote_2link, {"g0": "down"}, "g0 must be a real number"),
        (models.five_bar, {"lc4": -0.2}, "lc4 must be > 0"),
        (models.five_bar, {"m3": -2.0}, "m3 must be > 0"),
        (models.five_bar, {"I4": -1e-3}, "I4 must be >= 0"),
        (models.five_bar, {"decoupled": "yes"}, "decoupled must be True or False"),
        (models.five_bar, {"decoupled": True, "lc4": 0.3}, r"lc4 must be m3\*l2"),
    ],
)
def test_factories_reject_bad_parameters(factory, kwargs, message):
    with pytest.raises(ArmtrackError, match=message):
        factory(**kwargs)
