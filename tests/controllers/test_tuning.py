"""Gain design with python-control: closed forms, and the simulated step response."""

import math

import control
import numpy as np
import pytest

from controllers import ComputedTorque, PDGravity, simulate, tuning
from robots import ArmtrackError, models
from tests.support.references import Hold


@pytest.mark.parametrize(("wn", "zeta"), [(10.0, 0.7), (5.0, 1.0), (20.0, 1.5)])
def test_place_gives_kp_wn2_and_kd_2_zeta_wn(wn, zeta):
    d = tuning.design_computed_torque(wn, zeta, n=3)
    np.testing.assert_allclose(d.kp, wn**2, rtol=1e-9)
    np.testing.assert_allclose(d.kd, 2 * zeta * wn, rtol=1e-9)
    # closed-loop poles are the roots of s^2 + 2 zeta wn s + wn^2
    np.testing.assert_allclose(
        np.sort_complex(d.poles),
        np.sort_complex(np.roots([1, 2 * zeta * wn, wn**2])),
        rtol=1e-6,
    )


@pytest.mark.parametrize("zeta", [1 / math.sqrt(2), 0.8, 1.0, 2.0])
def test_lqr_design_reaches_the_same_gains(zeta):
    d = tuning.design_computed_torque(7.0, zeta, method="lqr")
    assert d.method == "lqr"
    np.testing.assert_allclose(d.kp, 49.0, rtol=1e-7)
    np.testing.assert_allclose(d.kd, 14.0 * zeta, rtol=1e-7)


def test_lqr_gains_match_the_riccati_closed_form_of_a_double_integrator():
    q1, q2, r = 400.0, 30.0, 2.0
    kp, kd = tuning.lqr_computed_torque(q1, q2, r, n=2)
    np.testing.assert_allclose(kp, math.sqrt(q1 / r), rtol=1e-8)
    np.testing.assert_allclose(kd, math.sqrt(q2 / r + 2 * math.sqrt(q1 / r)), rtol=1e-8)


@pytest.mark.parametrize("zeta", [0.3, 0.5, 0.7])
def test_predicted_overshoot_and_peak_time_match_second_order_formulas(zeta):
    wn = 10.0
    d = tuning.design_computed_torque(wn, zeta)
    wd = wn * math.sqrt(1 - zeta**2)
    assert d.step["Overshoot"] == pytest.approx(
        100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-3
    )
    assert d.step["PeakTime"] == pytest.approx(math.pi / wd, rel=1e-3)


def test_computed_torque_step_on_ur5_rises_as_python_control_predicts():
    robot = models.ur5()
    q0 = robot.default_q
    d = tuning.design_computed_torque(12.0, 0.7, n=6)
    step = np.array([0.2, -0.15, 0.25, 0.1, -0.2, 0.3])
    res = simulate(
        robot,
        ComputedTorque(robot, d.kp, d.kd),
        Hold(q0 + step, 1.5),
        q0=q0,
        qd0=np.zeros(6),
    )
    cmp = tuning.compare_response(d, res)
    assert np.all(cmp.rise_time_rel_error <= 0.05)
    for info in cmp.simulated_info:
        assert info["RiseTime"] == pytest.approx(d.step["RiseTime"], rel=0.05)
        assert info["Overshoot"] == pytest.approx(d.step["Overshoot"], abs=1.0)
    assert cmp.max_deviation.max() < 0.02


def test_pd_gravity_design_on_the_cartesian_arm_matches_its_step_response():
    # D is constant and diagonal for the Cartesian arm: each axis is exactly J x'' = u.
    arm = models.cartesian_ppp()
    J = np.diag(arm.mass_matrix(np.zeros(3)))
    d = tuning.design_pd(arm, Hold(np.zeros(3), 1.0), wn=8.0, zeta=0.8)
    np.testing.assert_allclose(d.inertia_max, J, rtol=1e-12)
    np.testing.assert_allclose(d.kp, J * 64.0, rtol=1e-12)
    np.testing.assert_allclose(d.kd, J * 12.8, rtol=1e-12)
    res = simulate(
        arm,
        PDGravity(arm, d.kp, d.kd),
        Hold([0.1, 0.2, -0.1], 2.0),
        q0=np.zeros(3),
        qd0=np.zeros(3),
    )
    cmp = tuning.compare_response(d, res)
    assert np.all(cmp.rise_time_rel_error <= 0.05)
    for info, pred in zip(cmp.simulated_info, d.step, strict=True):
        assert info["RiseTime"] == pytest.approx(pred["RiseTime"], rel=0.05)


def test_pd_margins_match_the_closed_form_phase_margin():
    # L = (Kd s + Kp)/(J s^2): crossover J^2 w^4 = Kd^2 w^2 + Kp^2, PM = atan(Kd w / Kp)
    arm = models.planar_2r()
    ref = Hold([0.2, 0.4], 1.0)
    d = tuning.design_pd(arm, ref, wn=6.0, zeta=0.9, q=[[0.0, 0.0], [0.0, 2.5]])
    for margins, J_all in (
        (d.margins_at_max, d.inertia_max),
        (d.margins_at_min, d.inertia_min),
    ):
        for j, m in enumerate(margins):
            J, kp, kd = J_all[j], d.kp[j], d.kd[j]
            w2 = (kd**2 + math.sqrt(kd**4 + 4 * J**2 * kp**2)) / (2 * J**2)
            wc = math.sqrt(w2)
            assert m.crossover == pytest.approx(wc, rel=1e-4)
            assert m.phase_margin == pytest.approx(
                math.degrees(math.atan2(kd * wc, kp)), rel=1e-4
            )
            assert math.isinf(m.gain_margin)


def test_effective_inertia_is_the_extreme_of_the_closed_form_d11():
    # Spong: d11 = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I1 + I2
    arm = models.planar_2r()
    q = np.array([[0.0, q2] for q2 in np.linspace(0.0, 2.0, 9)])
    jmax, jmin = tuning.effective_inertia(arm, q=q)
    d11 = 0.25 + (1 + 0.25 + np.cos(q[:, 1])) + 2 / 12
    assert jmax[0] == pytest.approx(d11.max(), rel=1e-10)
    assert jmin[0] == pytest.approx(d11.min(), rel=1e-10)
    assert jmax[1] == pytest.approx(0.25 + 1 / 12, rel=1e-10)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"wn": 0.0}, "wn must be > 0"),
        ({"wn": -3.0}, "wn must be > 0"),
        ({"wn": float("nan")}, "wn must be finite"),
        ({"wn": 5.0, "zeta": 0.0}, "zeta must be > 0"),
        ({"wn": 5.0, "method": "magic"}, "method must be"),
        ({"wn": 5.0, "zeta": 0.5, "method": "lqr"}, "zeta must be >= 1/sqrt"),
        ({"wn": 5.0, "n": 0}, "n must be an integer"),
    ],
)
def test_bad_design_arguments_raise(kwargs, match):
    with pytest.raises(ArmtrackError, match=match):
        tuning.design_computed_torque(**kwargs)


def test_compare_response_needs_a_step():
    arm = models.planar_2r()
    d = tuning.design_computed_torque(10.0, 1.0, n=2)
    res = simulate(arm, ComputedTorque(arm, d.kp, d.kd), Hold([0.1, 0.1], 0.2))
    with pytest.raises(ArmtrackError, match="set-point step"):
        tuning.compare_response(d, res)
    with pytest.raises(ArmtrackError, match="give a reference or an"):
        tuning.effective_inertia(arm)


# ------------------------------------------- closed-form step metrics (issue 14)
@pytest.mark.parametrize(
    ("kp", "kd", "J"),
    [
        (100.0, 4.0, 1.0),  # zeta = 0.2
        (100.0, 10.0, 1.0),  # 0.5
        (400.0, 28.28, 1.0),  # 0.707
        (100.0, 20.0, 1.0),  # 1 (critical)
        (100.0, 30.0, 1.0),  # 1.5
        (2.5, 0.3, 0.05),  # a PD joint: wn = 7.07, zeta = 0.42
        (900.0, 400.0, 2.0),  # overdamped, J != 1
    ],
)
def test_closed_form_step_metrics_match_python_control(kp, kd, J):
    # independent oracle: python-control's step_info on a dense sampled response;
    # its times are quantised to the grid, so they agree to within two samples
    from controllers.step_response import second_order_step_info

    ours = second_order_step_info(kp, kd, J)
    wn, zeta = math.sqrt(kp / J), kd / (2.0 * math.sqrt(kp * J))
    horizon = 10.0 * (2.0 * zeta + 1.0 / zeta) / wn  # the slowest mode settles
    T = np.linspace(0.0, horizon, 60001)
    ref = control.step_info(control.tf([kp], [J, kd, kp]), T=T)
    grid = T[1]
    # a sampled maximum misses the true one by at most max|y''| grid² / 2, and
    # |y''| <= 2 wn² for these responses
    peak_tol = wn * wn * grid * grid
    assert ours["RiseTime"] == pytest.approx(ref["RiseTime"], abs=2 * grid)
    assert ours["SettlingTime"] == pytest.approx(ref["SettlingTime"], abs=2 * grid)
    assert ours["Overshoot"] == pytest.approx(ref["Overshoot"], abs=100 * peak_tol)
    assert ours["SettlingMax"] == pytest.approx(ref["SettlingMax"], abs=peak_tol)
    assert ours["SettlingMin"] == pytest.approx(ref["SettlingMin"], abs=1e-4)
    if zeta < 1.0:
        assert ours["PeakTime"] == pytest.approx(ref["PeakTime"], abs=2 * grid)
        assert ours["Peak"] == pytest.approx(ref["Peak"], abs=peak_tol)
    else:
        assert ours["PeakTime"] == math.inf and ours["Overshoot"] == 0.0


def test_design_pd_prints_a_table_numbered_from_one():
    arm = models.ur5()
    q = np.tile(arm.default_q, (3, 1)) + np.linspace(0.0, 0.3, 3)[:, None]
    d = tuning.design_pd(arm, q=q, wn=15.0)
    lines = str(d).splitlines()
    assert len(lines) == 2 + arm.n and "{" not in str(d)
    rows = [line.split() for line in lines[2:]]
    assert [int(r[0]) for r in rows] == list(range(1, arm.n + 1))
    np.testing.assert_allclose([float(r[1]) for r in rows], d.kp, rtol=1e-3)
    assert repr(d).startswith("PDDesign(n=6, wn=15 rad/s") and len(repr(d)) < 300
    ct = tuning.design_computed_torque(10.0, 0.7)
    assert repr(ct).startswith("CTDesign(n=1, kp=100 1/s²") and "{" not in repr(ct)
