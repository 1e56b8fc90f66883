"""simulate on stiff loops: the implicit-damping integrator (issue 15).

Oracles: the explicit step's stability bound h* = 4 / (c + sqrt(c² + 4ω²)) per
joint (Jury conditions of symplectic Euler on e'' + c e' + ω² e = 0), a fine
explicit run at the suggested stable dt, RK4 at dt / 10, first-order convergence.
"""

import numpy as np
import pytest

from controllers import PD, PDGravity, SimulationDiverged, simulate
from controllers.integrate import stable_dt
from planner import ptp
from robots import models

Q_UR5 = np.array([0.1, -1.2, 1.3, -1.6, -1.5, 0.2])


@pytest.fixture(scope="module")
def ur5_case():
    robot = models.ur5()
    return robot, ptp(robot, Q_UR5, Q_UR5 + 0.3), PDGravity(robot, 100.0, 20.0)


def test_explicit_step_diverges_naming_the_stiff_joint_and_a_stable_dt(ur5_case):
    robot, ref, ctrl = ur5_case
    with pytest.raises(SimulationDiverged, match=r"joint 6 \(index 5\)") as info:
        simulate(robot, ctrl, ref)
    err = info.value
    assert err.index == 5 and "integrator='implicit'" in str(err)
    # the stability bound at the start state, from the closed form
    D = robot.mass_matrix(Q_UR5)
    h = stable_dt(D, np.diag(np.full(6, 20.0)), np.diag(np.full(6, 100.0)))
    assert int(np.argmin(h)) == 5
    assert 0.001 * 20.0 / D[5, 5] > 2.0  # dt·b/D > 2: explicit Euler is unstable
    assert err.stable_dt == pytest.approx(0.5 * h.min(), rel=0.05)


def test_implicit_step_stays_bounded_and_matches_a_fine_explicit_run(ur5_case):
    robot, ref, ctrl = ur5_case
    try:
        simulate(robot, ctrl, ref)
    except SimulationDiverged as err:
        fine_dt = err.stable_dt
    fine = simulate(robot, ctrl, ref, dt=fine_dt, duration=ref.duration)
    coarse = simulate(robot, ctrl, ref, integrator="implicit")
    assert np.isfinite(coarse.q).all() and coarse.integrator == "implicit"
    q_at = np.column_stack(
        [np.interp(fine.t, coarse.t, coarse.q[:, j]) for j in range(6)]
    )
    # first-order error of the slow (kp/kd) dynamics: 1 % of the 0.3 rad motion
    assert np.abs(q_at - fine.q).max() < 0.01 * 0.3


def test_viscous_friction_alone_is_stiff_for_the_explicit_step(ur5_case):
    robot, ref, _ = ur5_case
    ctrl = PDGravity(robot, 100.0, 2.0)
    with pytest.raises(SimulationDiverged, match=r"joint 6 \(index 5\)"):
        simulate(robot, ctrl, ref, friction_viscous=0.5)
    res = simulate(robot, ctrl, ref, friction_viscous=0.5, integrator="implicit")
    assert np.isfinite(res.q).all() and res.max_error < 0.3


def test_implicit_equals_explicit_to_integration_error_on_a_non_stiff_loop():
    robot = models.planar_2r()
    ref = ptp(robot, [0.0, 0.0], [0.6, -0.4])
    ctrl = PD(50.0, 10.0)
    exact = simulate(robot, ctrl, ref, dt=1e-4, integrator="rk4")

    def errors(dt):
        k = int(round(dt / 1e-4))
        out = []
        for integ in ("implicit", "semi-implicit"):
            q = simulate(robot, ctrl, ref, dt=dt, integrator=integ).q
            out.append(np.abs(q - exact.q[::k][: q.shape[0]]).max())
        return np.array(out)

    e1, e2 = errors(2e-3), errors(1e-3)
    # both are first-order: halving dt halves the error
    np.testing.assert_allclose(e1 / e2, 2.0, rtol=0.15)
    assert (e2 < 1e-3).all()


def test_plant_friction_attributes_apply_by_default():
    robot = models.planar_2r()
    ref = ptp(robot, [0.0, 0.0], [0.6, -0.4])
    ctrl = PD(50.0, 10.0)

    class WithDynamics:
        """The robot with URDF <dynamics> friction attributes (viscous, coulomb)."""

        def __init__(self, r, viscous, coulomb):
            self._r, self.viscous, self.coulomb = r, viscous, coulomb
            self.n = r.n

        def __getattr__(self, name):
            return getattr(self._r, name)

    plant = WithDynamics(robot, np.array([0.3, 0.1]), np.array([0.05, 0.02]))
    given = simulate(
        robot, ctrl, ref, friction_viscous=[0.3, 0.1], friction_coulomb=[0.05, 0.02]
    )
    default = simulate(plant, ctrl, ref)
    np.testing.assert_array_equal(default.q, given.q)
    # passing friction explicitly overrides the plant's (0 = none)
    off = simulate(plant, ctrl, ref, friction_viscous=0.0, friction_coulomb=0.0)
    np.testing.assert_array_equal(off.q, simulate(robot, ctrl, ref).q)


def test_stable_dt_closed_form_limits():
    D = np.diag([2.0, 1.0, 4.0])
    h = stable_dt(D, np.diag([4.0, 0.0, 0.0]), np.diag([0.0, 9.0, 0.0]))
    # damping only: 2 D / b; stiffness only: 2 / ω; neither: unbounded
    np.testing.assert_allclose(h[:2], [2.0 * 2.0 / 4.0, 2.0 / 3.0])
    assert h[2] == np.inf


def test_sim_options_object_and_keywords_are_the_same_call():
    from controllers import SimOptions

    robot = models.planar_2r()
    ref = ptp(robot, [0.0, 0.0], [0.6, -0.4])
    ctrl = PD(50.0, 10.0)
    opts = SimOptions(friction_viscous=0.2, noise_std=1e-3, seed=3)
    a = simulate(robot, ctrl, ref, options=opts)
    b = simulate(robot, ctrl, ref, friction_viscous=0.2, noise_std=1e-3, seed=3)
    np.testing.assert_array_equal(a.q, b.q)
    c = simulate(robot, ctrl, ref, options=opts, seed=4)  # keywords override
    assert not np.array_equal(c.q, a.q)
