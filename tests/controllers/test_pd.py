"""PD and PD + gravity: torque law, set-point behaviour, bad input."""

import math

import control
import numpy as np
import pytest

from controllers import PD, ComputedTorque, PDGravity, Quintic, simulate, tuning
from robots import ArmtrackError, models
from tests.support.references import Hold

G0 = 9.81


def gravity_2r(q, l1=1.0, lc1=0.5, lc2=0.5, m1=1.0, m2=1.0):
    """Spong's closed-form gravity vector of the planar 2R arm."""
    c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
    return np.array(
        [(m1 * lc1 + m2 * l1) * G0 * c1 + m2 * lc2 * G0 * c12, m2 * lc2 * G0 * c12]
    )


def test_pd_torque_is_kp_e_plus_kd_edot_for_every_gain_form():
    rng = np.random.default_rng(0)
    q, qd, qr, qdr, qddr = rng.normal(size=(5, 3))
    e, ed = qr - q, qdr - qd
    kp_v, kd_v = np.array([1.0, 2.0, 3.0]), np.array([0.5, 0.1, 0.2])
    A = rng.normal(size=(3, 3))
    kp_m, kd_m = A @ A.T, np.eye(3) * 0.3
    cases = [
        (5.0, 2.0, 5.0 * e + 2.0 * ed),
        (kp_v, kd_v, kp_v * e + kd_v * ed),
        (kp_m, kd_m, kp_m @ e + kd_m @ ed),
        (kp_m, 0.7, kp_m @ e + 0.7 * ed),
    ]
    for kp, kd, expected in cases:
        tau = PD(kp, kd).torque(q, qd, qr, qdr, qddr)
        np.testing.assert_allclose(tau, expected, rtol=1e-13, atol=1e-13)


def test_pd_gravity_adds_the_closed_form_gravity_of_the_2r_arm():
    arm = models.planar_2r()
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, qd, qr, qdr = rng.uniform(-2, 2, size=(4, 2))
        tau = PDGravity(arm, 40.0, [3.0, 2.0]).torque(q, qd, qr, qdr, np.zeros(2))
        expected = 40.0 * (qr - q) + np.array([3.0, 2.0]) * (qdr - qd) + gravity_2r(q)
        np.testing.assert_allclose(tau, expected, atol=1e-10)


def test_pd_without_gravity_settles_where_kp_e_balances_gravity():
    # At rest D q'' = 0 = Kp e - g(q*): the static offset is e = Kp^-1 g(q*).
    arm = models.planar_2r()
    kp, kd = np.array([200.0, 100.0]), np.array([40.0, 20.0])
    qr = np.array([0.4, 0.3])
    res = simulate(arm, PD(kp, kd), Hold(qr, 6.0), q0=qr, qd0=np.zeros(2))
    q_star = res.q[-1]
    np.testing.assert_allclose(kp * (qr - q_star), gravity_2r(q_star), atol=1e-4)
    assert np.abs(res.qd[-1]).max() < 1e-5


def test_pd_gravity_converges_to_a_set_point_on_ur5():
    robot = models.ur5()
    q0 = robot.default_q
    qr = q0 + np.array([0.3, -0.25, 0.3, 0.2, -0.2, 0.3])
    J = np.array([np.diag(robot.mass_matrix(q)) for q in (q0, qr)]).max(axis=0)
    wn = 8.0
    ctrl = PDGravity(robot, J * wn**2, 2.0 * wn * J)
    res = simulate(robot, ctrl, Hold(qr, 3.0), q0=q0, qd0=np.zeros(6))
    assert np.abs(res.final_error).max() <= 1e-3
    assert res.max_error == pytest.approx(0.3, rel=1e-9)  # the initial step


def test_pd_gravity_tracks_worse_than_computed_torque_on_the_same_gains_scale():
    robot = models.ur5()
    q0 = robot.default_q
    ref = Quintic(q0, q0 + np.array([0.4, -0.3, 0.4, 0.3, -0.3, 0.4]), 1.5)
    J = np.array(
        [np.diag(robot.mass_matrix(q)) for q in ref.sample(np.linspace(0, 1.5, 20))[0]]
    ).max(axis=0)
    pdg = simulate(robot, PDGravity(robot, 100.0 * J, 20.0 * J), ref)
    ct = simulate(robot, ComputedTorque(robot, 100.0, 20.0), ref)
    assert pdg.rms_error > 10.0 * ct.rms_error


@pytest.mark.parametrize(
    ("kp", "kd", "match"),
    [
        (-1.0, 1.0, "kp"),
        (1.0, -0.5, "kd"),
        ([1.0, -2.0], 1.0, "kp"),
        (np.array([[1.0, 2.0], [0.0, 1.0]]), 1.0, "kp must be a symmetric"),
        (np.array([[1.0, 2.0], [2.0, 1.0]]), 1.0, "kp must be positive semidefinite"),
        (1.0, np.ones((2, 3)), "kd"),
        (float("nan"), 1.0, "kp must be finite"),
        ("10", 1.0, "kp"),
        ([1.0, 2.0], [1.0, 2.0, 3.0], "kd"),
    ],
)
def test_bad_pd_gains_raise_naming_the_gain(kp, kd, match):
    with pytest.raises(ArmtrackError, match=match):
        PD(kp, kd)


@pytest.mark.parametrize("cls", [PDGravity, ComputedTorque])
def test_gains_of_the_wrong_length_for_the_model_raise(cls):
    arm = models.planar_2r()
    with pytest.raises(
        ArmtrackError, match="kp must be a scalar, a vector of length 2"
    ):
        cls(arm, [1.0, 2.0, 3.0], 1.0)
    with pytest.raises(ArmtrackError, match="kd must be >= 0"):
        cls(arm, 1.0, [-1.0, 2.0])


def test_torque_rejects_state_of_the_wrong_length():
    arm = models.planar_2r()
    with pytest.raises(ArmtrackError, match="q must be a vector of length 2"):
        PDGravity(arm, 1.0, 1.0).torque(
            np.zeros(3), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2)
        )


def test_torque_limit_clips_pd_output():
    ctrl = PD(100.0, 0.0, tau_limit=[1.0, 2.0])
    tau = ctrl.torque([0.0, 0.0], [0, 0], [1.0, -1.0], [0, 0], [0, 0])
    np.testing.assert_allclose(tau, [1.0, -2.0])
    with pytest.raises(ArmtrackError, match="tau_limit must be > 0"):
        PD(1.0, 1.0, tau_limit=[1.0, 0.0])


def _independent_joint_run(arm, ref, wn=10.0, zeta=1.0, dt=1e-3):
    d = tuning.design_pd(arm, ref, wn=wn, zeta=zeta)
    return d, simulate(arm, PDGravity(arm, d.kp, d.kd), ref, dt=dt)


def test_decoupled_five_bar_follows_the_linear_prediction_exactly():
    # D = diag(J), C = 0, g_i(q_i): with PD + gravity, J e'' + Kd e' + Kp e = J q''_ref
    arm = models.five_bar(decoupled=True)
    ref = Quintic([0.0, 0.5], [1.2, 2.0], 1.0)
    # the simulation's zero-order hold and Euler step add O(wn dt) = 1e-3 relative
    d, res = _independent_joint_run(arm, ref, dt=1e-4)
    for j in range(2):
        J = d.inertia_max[j]
        sys = control.tf([J], [J, d.kd[j], d.kp[j]])
        pred = control.forced_response(sys, T=res.t, U=res.qdd_ref[:, j]).outputs
        np.testing.assert_allclose(
            res.error[:, j], pred, atol=2e-3 * np.abs(pred).max()
        )


def test_same_independent_joint_pd_design_tracks_better_on_the_five_bar_than_on_2r():
    # the source's point on drive arrangements: decoupled dynamics suit per-joint PD
    ref = Quintic([0.0, 0.5], [1.2, 2.0], 1.0)
    _, five = _independent_joint_run(models.five_bar(decoupled=True), ref)
    _, direct = _independent_joint_run(models.planar_2r(), ref)
    assert five.rms_error < 0.6 * direct.rms_error
    # and with literally the same gains on both arms
    ctrl = dict(kp=100.0, kd=20.0)
    five_same = simulate(
        models.five_bar(decoupled=True),
        PDGravity(models.five_bar(decoupled=True), **ctrl),
        ref,
    )
    direct_same = simulate(
        models.planar_2r(), PDGravity(models.planar_2r(), **ctrl), ref
    )
    assert five_same.rms_error < direct_same.rms_error


@pytest.mark.parametrize("factory", [models.remote_2link, models.five_bar])
def test_pd_gravity_settles_on_lagrangian_models(factory):
    arm = factory()
    qr = np.array([0.4, 1.3])
    res = simulate(
        arm,
        PDGravity(arm, 150.0, 30.0),
        Quintic(qr, qr, 3.0),
        q0=[0.2, 1.0],
        qd0=[0.0, 0.0],
    )
    assert np.abs(res.final_error).max() <= 1e-3
