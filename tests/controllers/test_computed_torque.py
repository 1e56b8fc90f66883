"""Computed torque: RNEA form vs D, C, g; exact-model tracking; mismatch; saturation."""

import numpy as np
import pytest

from controllers import ComputedTorque, Quintic, simulate
from robots import ArmtrackError, models, perturb


class DCgOnly:
    """A DynamicsModel exposing only D, C, g of a robot (not a robots.Robot)."""

    def __init__(self, robot):
        self._r = robot
        self.n = robot.n

    def mass_matrix(self, q):
        return self._r.mass_matrix(q)

    def coriolis(self, q, qd):
        return self._r.coriolis(q, qd)

    def christoffel(self, q):
        return self._r.christoffel(q)

    def gravity(self, q):
        return self._r.gravity(q)

    def inverse_dynamics(self, q, qd, qdd):
        return self._r.inverse_dynamics(q, qd, qdd)

    def forward_dynamics(self, q, qd, tau):
        return np.linalg.solve(
            self.mass_matrix(q), tau - self.coriolis(q, qd) @ qd - self.gravity(q)
        )


@pytest.fixture(scope="module")
def ur5_ref(ur5):
    q0 = ur5.default_q
    return Quintic(q0, q0 + np.array([0.5, -0.4, 0.6, 0.5, -0.5, 0.8]), 1.5)


def test_rnea_form_equals_d_v_plus_c_qd_plus_g(ur5):
    rng = np.random.default_rng(3)
    kp, kd = np.linspace(50, 150, 6), np.linspace(5, 30, 6)
    fast = ComputedTorque(ur5, kp, kd)
    slow = ComputedTorque(DCgOnly(ur5), kp, kd)
    for _ in range(10):
        q, qr = ur5.random_q(rng), ur5.random_q(rng)
        qd, qdr, qddr = rng.normal(size=(3, 6))
        v = qddr + kd * (qdr - qd) + kp * (qr - q)
        D, C, g = ur5.mass_matrix(q), ur5.coriolis(q, qd), ur5.gravity(q)
        expected = D @ v + C @ qd + g
        np.testing.assert_allclose(
            fast.torque(q, qd, qr, qdr, qddr), expected, rtol=1e-10, atol=1e-9
        )
        np.testing.assert_allclose(
            slow.torque(q, qd, qr, qdr, qddr), expected, rtol=1e-10, atol=1e-9
        )


def test_exact_model_tracks_at_integration_error_level_on_ur5(ur5, ur5_ref):
    res = simulate(ur5, ComputedTorque(ur5, 100.0, 20.0), ur5_ref, dt=1e-3)
    assert res.rms_error <= 1e-4
    # halving the step halves the (first-order, zero-order-hold) error
    fine = simulate(ur5, ComputedTorque(ur5, 100.0, 20.0), ur5_ref, dt=5e-4)
    ratio = res.rms_error / fine.rms_error
    assert ratio > 1.6 and ratio < 2.4


def test_matrix_gains_equal_their_diagonal_vector_form(ur5, ur5_ref):
    kp, kd = np.linspace(60, 120, 6), np.linspace(15, 25, 6)
    a = simulate(ur5, ComputedTorque(ur5, kp, kd), ur5_ref, q0=ur5_ref.q0 + 0.01)
    b = simulate(
        ur5,
        ComputedTorque(ur5, np.diag(kp), np.diag(kd)),
        ur5_ref,
        q0=ur5_ref.q0 + 0.01,
    )
    np.testing.assert_allclose(a.q, b.q, atol=1e-12)


def test_mass_mismatch_stays_bounded_and_grows_with_the_mismatch(ur5, ur5_ref):
    rms = []
    for k in (1.05, 1.10, 1.20):
        ctrl = ComputedTorque(perturb(ur5, mass=k), 100.0, 20.0)
        rms.append(simulate(ur5, ctrl, ur5_ref).rms_error)
    assert rms[1] <= 0.05
    assert rms[0] < rms[1] < rms[2]
    exact = simulate(ur5, ComputedTorque(ur5, 100.0, 20.0), ur5_ref).rms_error
    assert exact < rms[0]


def test_exact_model_error_obeys_the_linear_error_dynamics():
    # e'' + Kd e' + Kp e = 0: from e(0) = e0, e'(0) = 0 with critical damping,
    # e(t) = e0 (1 + wn t) exp(-wn t).
    arm = models.planar_2r()
    wn = 10.0
    ref = Quintic([0.2, 0.5], [0.2, 0.5], 1.0)
    e0 = np.array([0.05, -0.03])
    res = simulate(
        arm,
        ComputedTorque(arm, wn**2, 2 * wn),
        ref,
        q0=ref.q0 - e0,
        dt=1e-4,
        integrator="rk4",
    )
    t = res.t[:, None]
    np.testing.assert_allclose(
        res.error, e0 * (1 + wn * t) * np.exp(-wn * t), atol=5e-5
    )


def test_saturation_clips_and_is_reported(ur5, ur5_ref):
    lim = np.array([50.0, 10.0, 10.0, 1.0, 1.0, 1.0])
    res = simulate(ur5, ComputedTorque(ur5, 100.0, 20.0, tau_limit=lim), ur5_ref)
    assert np.all(np.abs(res.tau) <= lim + 1e-12)
    np.testing.assert_array_equal(res.tau, np.clip(res.tau_command, -lim, lim))
    frac = np.mean(np.abs(res.tau_command) > lim, axis=0)
    np.testing.assert_array_equal(res.saturated_fraction, frac)
    # at rest on the reference, the command is g(q0): 17 N m on joints 2 and 3
    assert np.all(np.abs(ur5.gravity(ur5_ref.q0))[1:3] > 10.0)
    assert np.all(res.saturated_fraction[1:3] > 0.0)
    unsat = simulate(ur5, ComputedTorque(ur5, 100.0, 20.0), ur5_ref)
    assert res.rms_error > unsat.rms_error
    np.testing.assert_array_equal(unsat.saturated_fraction, np.zeros(6))


def test_tau_limit_true_uses_the_model_limits(ur5):
    ctrl = ComputedTorque(ur5, 1.0, 1.0, tau_limit=True)
    np.testing.assert_array_equal(ctrl.tau_limit, ur5.tau_lim)


def test_controller_for_another_joint_count_is_refused(ur5, ur5_ref):
    with pytest.raises(
        ArmtrackError, match="controller is for 2 joints but the plant has 6"
    ):
        simulate(ur5, ComputedTorque(models.planar_2r(), 1.0, 1.0), ur5_ref)


def test_bad_model_is_refused():
    with pytest.raises(
        ArmtrackError, match="model must be a robots.Robot or a DynamicsModel"
    ):
        ComputedTorque(object(), 1.0, 1.0)


@pytest.mark.parametrize("factory", [models.remote_2link, models.five_bar])
def test_exact_model_computed_torque_on_lagrangian_models(factory):
    arm = factory()
    ref = Quintic([0.0, 0.5], [1.0, 1.8], 1.0)
    res = simulate(arm, ComputedTorque(arm, 100.0, 20.0), ref)
    assert res.rms_error <= 1e-3
    # what is left is integration error: first order in dt
    fine = simulate(arm, ComputedTorque(arm, 100.0, 20.0), ref, dt=5e-4)
    ratio = res.rms_error / fine.rms_error
    assert ratio > 1.6 and ratio < 2.4
    mism = simulate(arm, ComputedTorque(perturb(arm, mass=1.2), 100.0, 20.0), ref)
    assert res.rms_error < mism.rms_error <= 0.05


def test_remote_arm_has_no_coriolis_cross_term_unlike_the_direct_drive_arm():
    # c121 = c211 = 0 for the belt drive (d11, d22 constant); nonzero for the 2R
    q = np.array([0.3, 1.1])
    c_remote = models.remote_2link().christoffel(q)
    c_direct = models.planar_2r().christoffel(q)
    np.testing.assert_allclose(c_remote[0, 1, :], 0.0, atol=1e-12)
    np.testing.assert_allclose(c_remote[1, 0, :], 0.0, atol=1e-12)
    # Spong: 2R c121 = c211 = -m2 l1 lc2 sin q2 (the q1' q2' term of joint 1)
    assert c_direct[0, 1, 0] == pytest.approx(-0.5 * np.sin(q[1]), rel=1e-10)
