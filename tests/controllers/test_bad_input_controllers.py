"""Bad input to controllers: this package's part of the bad-input battery.

The harness and the conventions are in ``tests/bad_input_support.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

import controllers
from controllers import PD, ComputedTorque, PDGravity, simulate
from planner import (
    ptp,
)
from robots import models
from robots.errors import (
    InvalidArgument,
)
from tests.bad_input_support import (
    INF,
    NAN,
    BadShapeRef,
    Battery,
    NoSample,
    check_rejected,
)

BATTERY = Battery("controllers")
case = BATTERY.case

# ------------------------------------------------------------------ fixtures
UR5 = models.ur5()
R2 = models.planar_2r()
PANDA = models.panda()
ELBOW = models.elbow_6dof()
Q_UR5 = np.array([0.1, -1.2, 1.3, -1.6, -1.5, 0.2])
Q_R2 = np.array([0.3, 0.6])
T_UR5 = UR5.fk(Q_UR5)
TRAJ_R2 = ptp(R2, [0.0, 0.0], [0.4, -0.3])


def _sim(**kw):
    ctrl = kw.pop("ctrl", PD(50.0, 10.0))
    plant = kw.pop("plant", R2)
    ref = kw.pop("ref", TRAJ_R2)
    return simulate(plant, ctrl, ref, **kw)


# ------------------------------------------------------------------ the table
# ---- controllers --------------------------------------------------------
case("PD-kp-negative", lambda t: PD(-1.0, 1.0), InvalidArgument, "kp must be >= 0")
case("PD-kd-nan", lambda t: PD(1.0, NAN), InvalidArgument, "kd must be finite")
case("PD-kp-string", lambda t: PD("stiff", 1.0), InvalidArgument, "kp must be")
case("PD-kp-none", lambda t: PD(None, 1.0), InvalidArgument, "kp must be")
case(
    "PD-kp-nonsymmetric",
    lambda t: PD([[1.0, 2.0], [0.0, 1.0]], 1.0),
    InvalidArgument,
    "kp must be a symmetric",
)
case(
    "PD-kd-indefinite",
    lambda t: PD(1.0, [[1.0, 0.0], [0.0, -2.0]]),
    InvalidArgument,
    "kd must be positive semidefinite",
)
case(
    "PD-kp-3d",
    lambda t: PD(np.ones((2, 2, 2)), 1.0),
    InvalidArgument,
    "kp must be a scalar",
)
case(
    "PD-kp-nonsquare",
    lambda t: PD(np.ones((2, 3)), 1.0),
    InvalidArgument,
    "kp must be a scalar",
)
case(
    "PD-gain-lengths",
    lambda t: PD([1.0, 2.0], [1.0, 2.0, 3.0]),
    InvalidArgument,
    "kp and kd must have the same joint count",
)
case(
    "PD-tau_limit-negative",
    lambda t: PD(1.0, 1.0, tau_limit=[-1.0, 1.0]),
    InvalidArgument,
    "tau_limit must be > 0",
)
case(
    "PDGravity-model",
    lambda t: PDGravity("ur5", 1.0, 1.0),
    InvalidArgument,
    "model must be a robots.Robot",
)
case(
    "PDGravity-kp-length",
    lambda t: PDGravity(UR5, [1.0, 2.0], 1.0),
    InvalidArgument,
    "kp must be a scalar, a vector of length 6",
)
case(
    "ComputedTorque-kd-negative",
    lambda t: ComputedTorque(UR5, 100.0, -20.0),
    InvalidArgument,
    "kd must be >= 0",
)
case(
    "ComputedTorque-tau_limit-zero",
    lambda t: ComputedTorque(UR5, 100.0, 20.0, tau_limit=0.0),
    InvalidArgument,
    "tau_limit must be > 0",
)
case(
    "ComputedTorque-tau_limit-string",
    lambda t: ComputedTorque(UR5, 100.0, 20.0, tau_limit="max"),
    InvalidArgument,
    "tau_limit must be",
)
case(
    "torque-q-short",
    lambda t: PDGravity(R2, 10.0, 2.0).torque([0.0], Q_R2, Q_R2, Q_R2, Q_R2),
    InvalidArgument,
    "q must be a vector of length 2",
)
case(
    "torque-qdd_ref-nan",
    lambda t: ComputedTorque(R2, 10.0, 2.0).torque(Q_R2, Q_R2, Q_R2, Q_R2, [NAN, 0.0]),
    InvalidArgument,
    "qdd_ref must be finite",
)
case("simulate-dt-zero", lambda t: _sim(dt=0.0), InvalidArgument, "dt must be > 0")
case(
    "simulate-dt-negative", lambda t: _sim(dt=-1e-3), InvalidArgument, "dt must be > 0"
)
case("simulate-dt-nan", lambda t: _sim(dt=NAN), InvalidArgument, "dt must be finite")
case(
    "simulate-dt-string",
    lambda t: _sim(dt="1ms"),
    InvalidArgument,
    "dt must be a real number",
)
case(
    "simulate-dt-above-duration", lambda t: _sim(dt=100.0), InvalidArgument, "duration"
)
case(
    "simulate-q0-long",
    lambda t: _sim(q0=np.zeros(3)),
    InvalidArgument,
    "q0 must be a vector of length 2",
)
case(
    "simulate-q0-nan",
    lambda t: _sim(q0=[NAN, 0.0]),
    InvalidArgument,
    "q0 must be finite",
)
case(
    "simulate-qd0-inf",
    lambda t: _sim(qd0=[0.0, INF]),
    InvalidArgument,
    "qd0 must be finite",
)
case(
    "simulate-controller",
    lambda t: _sim(ctrl=lambda *a: 0.0),
    InvalidArgument,
    "controller must be",
)
case(
    "simulate-controller-n",
    lambda t: _sim(ctrl=PD(np.ones(6), np.ones(6))),
    InvalidArgument,
    "controller is for 6 joints",
)
case(
    "simulate-plant",
    lambda t: _sim(plant="planar_2r"),
    InvalidArgument,
    "plant must be",
)
case(
    "simulate-reference-no-sample",
    lambda t: _sim(ref=NoSample()),
    InvalidArgument,
    "reference must have `duration`",
)
case(
    "simulate-reference-shape",
    lambda t: _sim(ref=BadShapeRef()),
    InvalidArgument,
    r"reference\.sample\(t\) q must be an array of shape",
)
case(
    "simulate-integrator",
    lambda t: _sim(integrator="euler"),
    InvalidArgument,
    "integrator must be",
)
case(
    "simulate-tau_limit-negative",
    lambda t: _sim(tau_limit=-1.0),
    InvalidArgument,
    "tau_limit must be > 0",
)
case(
    "simulate-duration-zero",
    lambda t: _sim(duration=0.0),
    InvalidArgument,
    "duration must be > 0",
)
case(
    "simulate-friction-negative",
    lambda t: _sim(friction_viscous=-0.1),
    InvalidArgument,
    "friction_viscous",
)
case("simulate-noise-nan", lambda t: _sim(noise_std=NAN), InvalidArgument, "noise_std")
case(
    "simulate-disturbance-shape",
    lambda t: _sim(disturbance=np.zeros(5)),
    InvalidArgument,
    "disturbance",
)
case(
    "simulate-progress",
    lambda t: _sim(progress="yes"),
    InvalidArgument,
    "progress must be",
)
case(
    "tuning-wn-zero",
    lambda t: controllers.tuning.design_computed_torque(0.0),
    InvalidArgument,
    "wn must be > 0",
)
case(
    "tuning-zeta-nan",
    lambda t: controllers.tuning.design_computed_torque(10.0, NAN),
    InvalidArgument,
    "zeta must be finite",
)
case(
    "tuning-method",
    lambda t: controllers.tuning.design_computed_torque(10.0, method="pole"),
    InvalidArgument,
    "method",
)


@pytest.mark.parametrize(("call", "expected", "match"), BATTERY.params())
def test_bad_input_is_rejected_with_a_named_armtrack_error(
    tmp_path, call, expected, match
):
    check_rejected(call, expected, match, tmp_path)


def test_battery_is_large_and_ids_are_unique():
    BATTERY.check_table(minimum=1)
