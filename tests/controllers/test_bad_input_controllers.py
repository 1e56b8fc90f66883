"""Bad input to controllers: this package's part of the bad-input battery.

The harness and the conventions are in ``tests/bad_input_support.py``.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

import controllers
import controllers.tuning  # imported up front: cases time the rejection only
from controllers import PD, ComputedTorque, PDGravity, simulate
from robots.errors import (
    InvalidArgument,
)
from tests.bad_input_arms import Q_R2, R2, TRAJ_R2, UR5
from tests.bad_input_support import (
    HUGE_INT,
    INF,
    NAN,
    BadShapeRef,
    Battery,
    NoSample,
)

BATTERY = Battery("controllers")
case = BATTERY.case

# ------------------------------------------------------------------ fixtures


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


# ---- issue 15: gains of every controller, table-driven ---------------------
BAD_GAINS = [
    ("nan", NAN, "must be finite"),
    ("inf", INF, "must be finite"),
    ("negative", -1.0, "must be >= 0"),
    ("str-number", "1", "must be a number"),
    ("none", None, "must be a number"),
    ("true", True, "must be a number"),
    ("huge-int", HUGE_INT, "must be a number"),
    ("1e300", 1e300, "must be <= 1e\\+50"),
    ("1e51-vector", [1.0, 1e51], "must be <= 1e\\+50"),
    ("nonsymmetric", [[1.0, 2.0], [3.0, 4.0]], "must be a symmetric"),
    ("3d", np.ones((2, 2, 2)), "must be a scalar"),
    ("dict", {"a": 1.0}, "must be"),
    ("list-with-str", [1.0, "a"], "must be"),
]
CTORS = {
    "PD": lambda **g: PD(**g),
    "PDGravity": lambda **g: PDGravity(R2, **g),
    "ComputedTorque": lambda **g: ComputedTorque(R2, **g),
}
for _ctor, _make in CTORS.items():
    for _arg in ("kp", "kd"):
        for _name, _value, _match in BAD_GAINS:
            case(
                f"{_ctor}-{_arg}-bad-{_name}",
                lambda t, m=_make, a=_arg, v=_value: m(**{"kp": 1.0, "kd": 1.0, a: v}),
                InvalidArgument,
                f"{_arg} {_match}",
            )
        if _ctor != "PD":  # PD takes any joint count
            case(
                f"{_ctor}-{_arg}-bad-length",
                lambda t, m=_make, a=_arg: m(**{"kp": 1.0, "kd": 1.0, a: [1, 2, 3]}),
                InvalidArgument,
                f"{_arg} must be a scalar, a vector of length 2",
            )

# ---- issue 15: simulate options, table-driven -----------------------------
BAD_PER_JOINT = [
    ("str", "a", "must be a number"),
    ("str-list", ["a", "b"], "must be a number"),
    ("nan", NAN, "must be finite"),
    ("negative", -1.0, r"must be >= 0 per joint; joint 1 \(index 0\)"),
    ("negative-joint-2", [0.1, -1.0], r"must be >= 0 per joint; joint 2 \(index 1\)"),
    ("length", [1.0, 2.0, 3.0], "must be a vector of length 2"),
    ("huge-int", HUGE_INT, "must be a number"),
    ("matrix", [[1.0]], "must be a number or a vector of length 2"),
    ("true", True, "must be a number"),
]
for _opt in ("friction_viscous", "friction_coulomb", "noise_std", "noise_std_qd"):
    for _name, _value, _match in BAD_PER_JOINT:
        case(
            f"simulate-{_opt}-{_name}",
            lambda t, o=_opt, v=_value: _sim(**{o: v}),
            InvalidArgument,
            f"{_opt} {_match}",
        )
for _name, _value in [("negative", -1), ("str", "abc"), ("float", 1.5)]:
    case(
        f"simulate-seed-{_name}",
        lambda t, v=_value: _sim(seed=v, noise_std=0.01),
        InvalidArgument,
        "seed must be None, an int >= 0 or a numpy Generator",
    )
case("simulate-seed-bool", lambda t: _sim(seed=True), InvalidArgument, "seed must be")
case("simulate-seed-list", lambda t: _sim(seed=[1]), InvalidArgument, "seed must be")


class _Eternal:
    """A reference lasting 1e12 s (at 1 kHz: 1e15 steps)."""

    duration = 1e12

    def sample(self, t):
        raise AssertionError("simulate must refuse before sampling")


_STEP_CASES = [
    (
        "dt-1e-9",
        dict(dt=1e-9),
        "duration / dt = 3.57e\\+08 steps is more than max_steps",
    ),
    ("reference-1e12-s", dict(ref=_Eternal()), "1e\\+15 steps is more than max"),
    ("duration-1e12", dict(duration=1e12), "steps is more than max_steps"),
    ("dt-huge-int", dict(dt=HUGE_INT), "dt must be finite, got an int too large"),
    ("dt-nan", dict(dt=NAN), "dt must be finite"),
    ("dt-inf", dict(dt=INF), "dt must be finite"),
    ("dt-true", dict(dt=True), "dt must be a real number"),
    ("dt-none", dict(dt=None), "dt must be a real number"),
    ("duration-huge-int", dict(duration=HUGE_INT), "duration must be finite"),
    ("max_steps-str", dict(max_steps="many"), "max_steps must be an int"),
    ("max_steps-bool", dict(max_steps=True), "max_steps must be an int"),
    ("max_steps-small", dict(max_steps=10), "more than max_steps = 10"),
    ("integrator-implicitfast", dict(integrator="implicitfast"), "integrator"),
    ("integrator-none", dict(integrator=None), "integrator must be one of"),
    ("unknown-keyword", dict(frction_viscous=0.5), "unknown keyword.*frction_viscous"),
    ("options-dict", dict(options={"seed": 1}), "options must be a controllers"),
]
for _name, _kw, _match in _STEP_CASES:
    case(f"simulate-bad-{_name}", lambda t, k=_kw: _sim(**k), InvalidArgument, _match)

# ---- issue 15: assert_tracking ----------------------------------------------
RES_R2 = _sim()
NO_TOOL = SimpleNamespace(t=RES_R2.t, error=RES_R2.error, tool_rms_error=None)
_TRACK_CASES = [
    ("tool_rms-nan", dict(tool_rms=NAN), "tool_rms must be finite"),
    ("tool_rms-negative", dict(tool_rms=-1.0), "tool_rms must be > 0"),
    ("tool_rms-zero", dict(tool_rms=0.0), "tool_rms must be > 0"),
    ("tool_rms-str", dict(tool_rms="1"), "tool_rms must be a real number"),
    ("tool_rms-huge-int", dict(tool_rms=HUGE_INT), "tool_rms must be finite"),
    ("after-none", dict(rms=1.0, after=None), "after must be a real number"),
    ("after-str", dict(rms=1.0, after="0.1"), "after must be a real number"),
    ("after-nan", dict(rms=1.0, after=NAN), "after must be finite"),
    ("after-inf", dict(rms=1.0, after=INF), "after must be finite"),
    ("after-beyond", dict(rms=1.0, after=1e3), "after must be a time within"),
    ("rms-huge-int", dict(rms=HUGE_INT), "rms must be a number > 0"),
    ("max-nan", dict(max=NAN), "max must be a number > 0"),
    ("joints-float", dict(rms=1.0, joints=[0.5]), "joints must be joint indices"),
    ("joints-str", dict(rms=1.0, joints=["a"]), "joints must be joint indices"),
    ("joints-negative", dict(rms=1.0, joints=[-1]), "joints must be joint indices"),
    ("joints-empty", dict(rms=1.0, joints=[]), "joints must be joint indices"),
]
for _name, _kw, _match in _TRACK_CASES:
    case(
        f"assert_tracking-{_name}",
        lambda t, k=_kw: controllers.testing.assert_tracking(RES_R2, **k),
        InvalidArgument,
        _match,
    )
case(
    "assert_tracking-tool_rms-without-tool-error",
    lambda t: controllers.testing.assert_tracking(NO_TOOL, tool_rms=1e-3),
    InvalidArgument,
    "tool_rms needs a result with a tool error",
)


# ---- issue 15: sweep grids ---------------------------------------------------
def _make_pd(kp=10.0, kd=1.0):
    return PD(kp, kd)


_SWEEP_CASES = [
    ("grid-scalar-value", {"kp": 5}, r"grid\['kp'\] must be a list of values"),
    ("grid-str-value", {"kp": "ab"}, r"grid\['kp'\] must be a list of values"),
    ("grid-dict-value", {"kp": {"a": 1}}, r"grid\['kp'\] must be a list"),
    ("grid-empty-value", {"kp": []}, r"grid\['kp'\] must not be empty"),
    ("grid-empty", {}, "grid must contain at least one gain set"),
    ("grid-int", 5, "grid must be a mapping"),
    ("grid-str", "kp", "grid must be a mapping"),
    ("grid-list-of-ints", [1, 2], "grid must be a mapping name -> values"),
]
for _name, _grid, _match in _SWEEP_CASES:
    case(
        f"sweep-{_name}",
        lambda t, g=_grid: controllers.sweep(g, _make_pd, R2, TRAJ_R2),
        InvalidArgument,
        _match,
    )
case(
    "sweep-metric",
    lambda t: controllers.sweep({"kp": [1.0]}, _make_pd, R2, TRAJ_R2, metric="x"),
    InvalidArgument,
    "metric must be one of",
)
case(
    "sweep-executor",
    lambda t: controllers.sweep(
        {"kp": [1.0]}, _make_pd, R2, TRAJ_R2, executor=object()
    ),
    InvalidArgument,
    "executor must be a concurrent.futures.Executor",
)
case(
    "sweep-make_controller",
    lambda t: controllers.sweep({"kp": [1.0]}, 5, R2, TRAJ_R2),
    InvalidArgument,
    "make_controller must be a callable",
)

# ---- issue 15: gain design -------------------------------------------------
_TUNING_CASES = [
    ("design_pd-wn-1e300", lambda: _tuning().design_pd(R2, TRAJ_R2, wn=1e300), "wn"),
    (
        "design_pd-wn-huge-int",
        lambda: _tuning().design_pd(R2, TRAJ_R2, wn=HUGE_INT),
        "wn must be finite",
    ),
    (
        "design_pd-zeta-negative",
        lambda: _tuning().design_pd(R2, TRAJ_R2, wn=5.0, zeta=-1.0),
        "zeta must be > 0",
    ),
    (
        "design_pd-zeta-1e300",
        lambda: _tuning().design_pd(R2, TRAJ_R2, wn=5.0, zeta=1e300),
        "zeta <= 1e6",
    ),
    (
        "design_computed_torque-wn-huge-int",
        lambda: _tuning().design_computed_torque(HUGE_INT),
        "wn must be finite",
    ),
    ("step_info-kp-negative", lambda: _tuning().step_info(-1.0, 1.0), "kp must be >"),
    ("step_info-kd-nan", lambda: _tuning().step_info(1.0, NAN), "kd must be finite"),
    (
        "step_info-inertia-zero",
        lambda: _tuning().step_info(1.0, 1.0, 0.0),
        "inertia must be > 0",
    ),
]
for _name, _call, _match in _TUNING_CASES:
    case(f"tuning-{_name}", lambda t, c=_call: c(), InvalidArgument, _match)


def _tuning():
    return controllers.tuning


# ---- issue 15: every writer of this package --------------------------------
BATTERY.writer_cases("plot", lambda p: controllers.plot(RES_R2, p), InvalidArgument)
BATTERY.writer_cases(
    "plot_trajectory",
    lambda p: controllers.plot_trajectory(TRAJ_R2, p),
    InvalidArgument,
)

(
    test_bad_input_is_rejected_with_a_named_armtrack_error,
    test_battery_is_large_and_ids_are_unique,
) = BATTERY.tests(minimum=220)
