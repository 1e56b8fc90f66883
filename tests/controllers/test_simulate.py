"""simulate: energy and power balance, integrator orders, options, bad input."""

import numpy as np
import pytest

from controllers import PD, ComputedTorque, PDGravity, SimulationDiverged, simulate
from robots import ArmtrackError, models
from tests.support.references import Hold, Sine


def trapezoid(y, t):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def energy(robot, q, qd):
    return np.array(
        [
            robot.kinetic_energy(a, b) + robot.potential_energy(a)
            for a, b in zip(q, qd, strict=True)
        ]
    )


def test_free_plant_conserves_energy_with_rk4(ur5):
    q0 = ur5.default_q + 0.2
    qd0 = np.array([0.5, -0.4, 0.3, 0.6, -0.5, 0.4])
    res = simulate(ur5, PD(0.0, 0.0), Hold(q0, 0.5), q0=q0, qd0=qd0, integrator="rk4")
    E = energy(ur5, res.q, res.qd)
    assert np.ptp(E) <= 1e-7 * max(1.0, abs(E[0]))
    assert np.abs(res.tau).max() == 0.0


def test_gravity_compensation_plus_damping_never_raises_kinetic_energy(ur5):
    # tau = g(q) - Kd qd  =>  dK/dt = -qd^T Kd qd <= 0  (power balance)
    kd = np.array([5.0, 5.0, 3.0, 1.0, 1.0, 0.5])
    q0 = ur5.default_q
    qd0 = np.array([1.0, -0.8, 0.9, 1.2, -1.0, 1.5])
    res = simulate(
        ur5,
        PDGravity(ur5, 0.0, kd),
        Hold(q0, 1.0),
        q0=q0,
        qd0=qd0,
        dt=5e-4,
        integrator="rk4",
    )
    K = np.array([ur5.kinetic_energy(a, b) for a, b in zip(res.q, res.qd, strict=True)])
    assert np.all(np.diff(K) <= 1e-9)
    dissipated = trapezoid(np.einsum("ij,j,ij->i", res.qd, kd, res.qd), res.t)
    assert K[0] - K[-1] == pytest.approx(dissipated, rel=2e-3)


def test_viscous_friction_dissipates_what_the_power_balance_says():
    arm = models.planar_2r(g0=0.0)
    fv = np.array([0.8, 0.3])
    q0, qd0 = np.array([0.1, 0.7]), np.array([2.0, -1.0])
    res = simulate(
        arm,
        PD(0.0, 0.0),
        Hold(q0, 1.0),
        q0=q0,
        qd0=qd0,
        friction_viscous=fv,
        dt=5e-4,
        integrator="rk4",
    )
    K = np.array([arm.kinetic_energy(a, b) for a, b in zip(res.q, res.qd, strict=True)])
    dissipated = trapezoid(np.einsum("ij,j,ij->i", res.qd, fv, res.qd), res.t)
    assert K[0] - K[-1] == pytest.approx(dissipated, rel=2e-3)
    assert np.all(np.diff(K) <= 1e-12)


def test_coulomb_friction_stops_a_free_joint_in_closed_form_time():
    # one prismatic axis without gravity: m x'' = -Fc sign(x'), stop time m v0 / Fc
    arm = models.cartesian_ppp(g0=0.0)
    D = arm.mass_matrix(np.zeros(3))
    fc = np.array([0.0, 0.0, 6.0])
    v0 = 1.2
    res = simulate(
        arm,
        PD(0.0, 0.0),
        Hold(np.zeros(3), 1.0),
        q0=np.zeros(3),
        qd0=[0, 0, v0],
        friction_coulomb=fc,
        dt=1e-4,
    )
    t_stop = D[2, 2] * v0 / fc[2]
    moving = res.t[np.abs(res.qd[:, 2]) > 1e-2]
    # |x'| = v0 - (Fc / m) t falls below 1e-2 m/s at (v0 - 1e-2) m / Fc
    assert moving.max() == pytest.approx(t_stop * (v0 - 1e-2) / v0, abs=2e-4)
    assert np.abs(res.qd[res.t > t_stop + 1e-3, 2]).max() < 1e-3


def test_constant_disturbance_leaves_the_static_offset_minus_d_over_kp():
    arm = models.planar_2r()
    kp, kd = np.array([400.0, 200.0]), np.array([60.0, 30.0])
    d = np.array([3.0, -1.5])
    qr = np.array([0.3, 0.4])
    for dist in (d, lambda t: d):
        res = simulate(arm, PDGravity(arm, kp, kd), Hold(qr, 4.0), disturbance=dist)
        np.testing.assert_allclose(res.final_error, -d / kp, atol=1e-6)


def test_integrator_orders_on_a_free_plant():
    arm = models.planar_2r()
    q0, qd0 = np.array([0.3, 0.5]), np.array([0.5, -0.5])
    ref = Hold(q0, 0.4)

    def final(dt, integ):
        res = simulate(arm, PD(0.0, 0.0), ref, q0=q0, qd0=qd0, dt=dt, integrator=integ)
        return res.q[-1]

    truth = final(1e-4, "rk4")
    e1 = np.abs(final(4e-3, "semi-implicit") - truth).max()
    e2 = np.abs(final(2e-3, "semi-implicit") - truth).max()
    ratio = e1 / e2
    assert ratio > 1.6 and ratio < 2.5  # first order
    r1 = np.abs(final(2e-2, "rk4") - truth).max()
    r2 = np.abs(final(1e-2, "rk4") - truth).max()
    assert 10.0 < r1 / r2 < 22.0  # fourth order


def test_record_shapes_times_and_defaults(ur5):
    ref = Sine(ur5.default_q, 0.1, 2.0, 0.25)
    res = simulate(ur5, ComputedTorque(ur5, 100.0, 20.0), ref, dt=1e-3)
    m = 251
    assert res.t.shape == (m,) and res.q.shape == (m, 6) and res.tau.shape == (m, 6)
    np.testing.assert_allclose(np.diff(res.t), 1e-3, rtol=1e-12)
    q, qd, _ = ref.sample(0.0)
    np.testing.assert_array_equal(res.q[0], q)
    np.testing.assert_array_equal(res.qd[0], qd)
    np.testing.assert_array_equal(res.error, res.q_ref - res.q)
    assert res.rms_error == pytest.approx(np.sqrt(np.mean(res.error**2)))
    np.testing.assert_allclose(res.max_error_joint, np.abs(res.error).max(axis=0))
    with pytest.raises(ValueError):
        res.q[0, 0] = 1.0  # read-only record


def test_tool_error_is_the_distance_between_fk_positions(ur5):
    ref = Sine(ur5.default_q, 0.2, 3.0, 0.3)
    res = simulate(ur5, ComputedTorque(ur5, 100.0, 20.0), ref, q0=ur5.default_q + 0.02)
    for k in (0, 100, 300):
        d = ur5.fk(res.q_ref[k])[:3, 3] - ur5.fk(res.q[k])[:3, 3]
        assert res.tool_error[k] == pytest.approx(np.linalg.norm(d), abs=1e-12)
    assert res.tool_rms_error == pytest.approx(np.sqrt(np.mean(res.tool_error**2)))


def test_noise_is_seeded_and_only_enters_the_measurement():
    arm = models.planar_2r()
    ref = Sine([0.2, 0.3], 0.2, 2.0, 0.5)
    ctrl = PDGravity(arm, 200.0, 20.0)
    a = simulate(arm, ctrl, ref, noise_std=1e-3, seed=7)
    b = simulate(arm, ctrl, ref, noise_std=1e-3, seed=7)
    c = simulate(arm, ctrl, ref, noise_std=1e-3, seed=8)
    clean = simulate(arm, ctrl, ref)
    np.testing.assert_array_equal(a.q, b.q)
    assert np.abs(a.q - c.q).max() > 0
    np.testing.assert_array_equal(a.q_ref, clean.q_ref)
    # at t=0 the true state is on the reference: the torque differs by
    # -Kp * noise plus the gravity term evaluated at the noisy position
    rng = np.random.default_rng(7)
    noise0 = rng.standard_normal((a.t.size, 2))[0] * 1e-3
    q0 = ref.sample(0.0)[0]
    expected = -200.0 * noise0 + arm.gravity(q0 + noise0) - arm.gravity(q0)
    np.testing.assert_allclose(a.tau[0] - clean.tau[0], expected, atol=1e-12)


def test_progress_callback_and_stderr_line(capsys):
    arm = models.planar_2r()
    seen = []
    simulate(arm, PD(1.0, 1.0), Hold([0, 0], 1.0), progress=seen.append)
    assert seen == sorted(seen) and seen[-1] == 1.0 and len(seen) >= 2
    simulate(arm, PD(1.0, 1.0), Hold([0, 0], 0.1), progress=True)
    assert "100.0 %" in capsys.readouterr().err


def test_an_unstable_loop_raises_instead_of_returning_nan():
    arm = models.planar_2r()
    with pytest.raises(SimulationDiverged, match="diverged"):
        simulate(arm, PD(1e7, 1e5), Hold([0.5, 0.5], 1.0), q0=[0.0, 0.0], dt=1e-2)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dt": 0.0}, "dt must be > 0"),
        ({"dt": -1e-3}, "dt must be > 0"),
        ({"dt": float("nan")}, "dt must be finite"),
        ({"dt": float("inf")}, "dt must be finite"),
        ({"q0": [0.0, 0.0, 0.0]}, "q0 must be a vector of length 2"),
        ({"qd0": [0.0]}, "qd0 must be a vector of length 2"),
        ({"q0": [0.0, float("nan")]}, "q0 must be finite"),
        ({"integrator": "euler"}, "integrator must be"),
        ({"duration": -1.0}, "duration must be > 0"),
        ({"friction_viscous": -1.0}, "friction_viscous must be >= 0"),
        ({"tau_limit": [1.0, -1.0]}, "tau_limit must be > 0"),
        ({"disturbance": np.zeros(3)}, "disturbance must be a vector of length 2"),
        ({"progress": "yes"}, "progress must be"),
    ],
)
def test_bad_simulate_arguments_raise(kwargs, match):
    arm = models.planar_2r()
    with pytest.raises(ArmtrackError, match=match):
        simulate(arm, PD(1.0, 1.0), Hold([0.0, 0.0], 0.1), **kwargs)


def test_bad_reference_and_controller_raise():
    arm = models.planar_2r()

    class WrongShape(Hold):
        def sample(self, t):
            q, qd, qdd = super().sample(t)
            return q[:, :1], qd, qdd

    with pytest.raises(ArmtrackError, match="reference must have"):
        simulate(arm, PD(1.0, 1.0), object())
    with pytest.raises(ArmtrackError, match=r"reference.sample\(t\) q must be"):
        simulate(arm, PD(1.0, 1.0), WrongShape([0.0, 0.0], 0.1))
    with pytest.raises(ArmtrackError, match="controller must be"):
        simulate(arm, lambda *a: 0.0, Hold([0.0, 0.0], 0.1))
