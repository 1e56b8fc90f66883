r"""Closed-loop simulation at a fixed step: :func:`simulate` → :class:`SimResult`.

The plant obeys :math:`D(q)\ddot q + C(q,\dot q)\dot q + g(q) = \tau - \tau_f + \tau_d`
with friction :math:`\tau_f = F_v \dot q + F_c\,\mathrm{sign}(\dot q)` and an
external disturbance :math:`\tau_d(t)`. The controller's torque is held constant
over each step (zero-order hold, as in a digital controller) and clipped at the
torque limit. For a :class:`robots.Robot` plant the forward dynamics is
pinocchio's ABA on a private ``pin.Data``; other plants use their
``forward_dynamics``. The integrators (explicit, RK4, and one with the damping
implicit for stiff loops) are in :mod:`controllers.integrate`.

Work is bounded up front: a run of more than :data:`MAX_STEPS` steps
(``duration / dt``) is refused before anything is sampled.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from robots import Robot
from robots.errors import InvalidArgument
from robots.validation import as_array, as_scalar, as_vector

from .base import Controller, as_tau_limit, check_model
from .integrate import Loop, run
from .metrics import error_stats
from .result import SimResult, SimulationDiverged

Array = NDArray[np.float64]

__all__ = ["MAX_STEPS", "SimOptions", "SimResult", "SimulationDiverged", "simulate"]

_INTEGRATORS = ("semi-implicit", "rk4", "implicit")

#: Most steps ``floor(duration / dt) + 1`` one :func:`simulate` call accepts
#: (≈ 10 arrays of (steps, n) floats are kept: 0.5 GB for 6 joints at the bound).
MAX_STEPS = 1_000_000


def _float(x: Any, name: str, form: str) -> Array:
    """``np.asarray(x, float)`` with every failure named (str, objects, 1e309)."""
    bad = isinstance(x, (bool, str, bytes))
    if not bad:
        try:
            raw = np.asarray(x)
            bad = raw.dtype.kind not in "iuf"
        except (TypeError, ValueError):
            bad = True
    if bad:
        raise InvalidArgument(
            f"{name} must be {form}, got {repr(x)[:80]}", argument=name
        )
    return np.asarray(raw, dtype=float)


def _per_joint(x: Any, n: int, name: str) -> Array | None:
    if x is None:
        return None
    v = _float(x, name, f"a number >= 0 or a vector of {n} numbers >= 0")
    if v.ndim > 1:
        raise InvalidArgument(
            f"{name} must be a number or a vector of length {n}, got shape {v.shape}",
            argument=name,
        )
    v = np.full(n, float(v)) if v.ndim == 0 else as_vector(v, n, name)
    if not np.isfinite(v).all():
        raise InvalidArgument(f"{name} must be finite, got {v}", argument=name)
    if (v < 0).any():
        j = int(np.flatnonzero(v < 0)[0])
        raise InvalidArgument(
            f"{name} must be >= 0 per joint; joint {j + 1} (index {j}) has {v[j]:g}",
            argument=name,
            index=j,
        )
    return v


def _rng(seed: Any) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    ok = seed is None or (
        isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0
    )
    if not ok:
        raise InvalidArgument(
            f"seed must be None, an int >= 0 or a numpy Generator, got {seed!r:.40}",
            argument="seed",
        )
    return np.random.default_rng(seed)


def _friction(given: Any, plant: Any, attr: str, n: int, name: str) -> Array | None:
    """The given friction, else the plant's own ``viscous``/``coulomb`` (n,)."""
    if given is None:
        given = getattr(plant, attr, None)
        name = f"plant.{attr}"
    v = _per_joint(given, n, name)
    return None if v is None or not v.any() else v


def _steps(duration: float, dt: float, max_steps: int) -> int:
    """``floor(duration / dt) + 1``, refused above ``max_steps`` before any work."""
    ratio = duration / dt
    if not math.isfinite(ratio) or ratio + 1 > max_steps:
        raise InvalidArgument(
            f"duration / dt = {ratio:.3g} steps is more than max_steps = "
            f"{max_steps} (simulate refuses before working); raise dt, shorten "
            f"duration or pass max_steps=",
            argument="dt",
        )
    m = int(math.floor(ratio + 1e-9)) + 1
    if m < 2:
        raise InvalidArgument(
            f"duration ({duration} s) must be at least one step dt ({dt} s)",
            argument="duration",
        )
    return m


def _sample_reference(ref: Any, t: Array, n: int) -> tuple[Array, Array, Array]:
    if not (hasattr(ref, "sample") and hasattr(ref, "duration")):
        raise InvalidArgument(
            "reference must have `duration` [s] and `sample(t) -> (q, qd, qdd)`, "
            f"got {type(ref).__name__}",
            argument="reference",
        )
    out = ref.sample(t)
    if not isinstance(out, (tuple, list)) or len(out) != 3:
        raise InvalidArgument(
            "reference.sample(t) must return a tuple (q, qd, qdd)",
            argument="reference",
        )
    res = []
    for name, a in zip(("q", "qd", "qdd"), out, strict=True):
        a = np.asarray(a, dtype=float)
        if n == 1 and a.ndim == 1:
            a = a[:, None]
        a = as_array(a, (t.shape[0], n), f"reference.sample(t) {name}")
        res.append(np.ascontiguousarray(a))
    return res[0], res[1], res[2]


def _disturbance(dist: Any, t: Array, n: int) -> Array | None:
    if dist is None:
        return None
    if callable(dist):
        D = np.empty((t.shape[0], n))
        for k in range(t.shape[0]):
            D[k] = as_vector(dist(float(t[k])), n, "disturbance(t)")
        return D
    a = _float(dist, "disturbance", "a callable t -> (n,), an (n,) or (m, n) array")
    if a.ndim == 1:
        return np.broadcast_to(as_vector(a, n, "disturbance"), (t.shape[0], n))
    return as_array(a, (t.shape[0], n), "disturbance")


def _tool_error(plant: Any, Q: Array, QR: Array) -> Array | None:
    if isinstance(plant, Robot):
        pm = plant.model
        pdata = pm.createData()
        fid = plant.tool_frame_id
        out = np.empty(Q.shape[0])
        for k in range(Q.shape[0]):
            pin.forwardKinematics(pm, pdata, Q[k])
            p = pin.updateFramePlacement(pm, pdata, fid).translation.copy()
            pin.forwardKinematics(pm, pdata, QR[k])
            p -= pin.updateFramePlacement(pm, pdata, fid).translation
            out[k] = math.sqrt(p.dot(p))
        return out
    fk = getattr(plant, "fk", None)
    if fk is None:
        return None
    try:
        T0 = np.asarray(fk(Q[0]), dtype=float)
    except Exception:  # a model whose fk does not take a joint vector
        return None
    if T0.shape != (4, 4):
        return None
    out = np.empty(Q.shape[0])
    for k in range(Q.shape[0]):
        d = np.asarray(fk(Q[k]))[:3, 3] - np.asarray(fk(QR[k]))[:3, 3]
        out[k] = float(np.linalg.norm(d))
    return out


def _min_limit(a: Array | None, b: Array | None) -> Array | None:
    if a is None:
        return b
    if b is None:
        return a
    return np.minimum(a, b)


@dataclass(frozen=True)
class SimOptions:
    """The rarely used options of :func:`simulate` (also accepted as keywords).

    ``simulate(..., friction_viscous=0.5)`` and
    ``simulate(..., options=SimOptions(friction_viscous=0.5))`` are the same call.

    Attributes:
        friction_viscous: F_v, scalar or (n,) >= 0 [N·m·s/rad]. Default: the
            plant's ``viscous`` attribute (URDF ``<dynamics damping>``) when it
            has one, else none; pass 0 for no friction.
        friction_coulomb: F_c, scalar or (n,) >= 0 [N·m]. Default: the plant's
            ``coulomb`` attribute (URDF ``<dynamics friction>``) when it has one.
        noise_std: standard deviation of Gaussian noise on the measured q
            (scalar or (n,)) [rad or m]; the error record uses the true q.
        noise_std_qd: the same for the measured q̇ [rad/s or m/s].
        seed: None, an int >= 0 or a numpy Generator for the noise.
        disturbance: external torque on the plant: a callable ``t -> (n,)``, a
            constant (n,) or an (m, n) array at the step times [N·m or N].
        progress: True writes a one-line progress report to stderr; a callable
            receives the completed fraction in [0, 1]; False (default) is silent.
        max_steps: refuse runs of more steps than this (default
            :data:`MAX_STEPS`), checked before any work.
    """

    friction_viscous: Any = None
    friction_coulomb: Any = None
    noise_std: Any = None
    noise_std_qd: Any = None
    seed: int | np.random.Generator | None = None
    disturbance: Callable[[float], Any] | Any = None
    progress: bool | Callable[[float], None] = False
    max_steps: int = MAX_STEPS


_OPTION_NAMES = tuple(f.name for f in fields(SimOptions))


def _options(options: Any, overrides: dict[str, Any]) -> SimOptions:
    if options is None:
        options = SimOptions()
    elif not isinstance(options, SimOptions):
        raise InvalidArgument(
            f"options must be a controllers.SimOptions or None, got "
            f"{type(options).__name__}",
            argument="options",
        )
    unknown = sorted(set(overrides) - set(_OPTION_NAMES))
    if unknown:
        raise InvalidArgument(
            f"simulate got unknown keyword(s) {', '.join(unknown)}; the options are "
            f"{', '.join(_OPTION_NAMES)}",
            argument=unknown[0],
        )
    return replace(options, **overrides)


def simulate(
    plant: Any,
    controller: Controller,
    reference: Any,
    *,
    dt: float = 1e-3,
    q0: Any = None,
    qd0: Any = None,
    tau_limit: Any = None,
    integrator: str = "semi-implicit",
    duration: float | None = None,
    options: SimOptions | None = None,
    **option_kwargs: Any,
) -> SimResult:
    r"""Simulate ``controller`` driving ``plant`` along ``reference``.

    Args:
        plant: a :class:`robots.Robot` (pinocchio ABA) or any DynamicsModel with
            ``forward_dynamics(q, qd, tau)``.
        controller: a :class:`~controllers.base.Controller`.
        reference: anything with ``duration`` [s] and ``sample(t)`` →
            ``(q, qd, qdd)``; sampled once at all step times (vectorised).
        dt: fixed step [s], > 0.
        q0: (n,) initial position [rad or m]; default the reference at t = 0.
        qd0: (n,) initial velocity; default the reference velocity at t = 0.
        tau_limit: torque saturation [N·m or N]: None (only the controller's
            limit), True or ``"plant"`` (the plant's ``tau_lim``, which the
            planner's ``Limits.torque`` defaults to), or a scalar / (n,) vector;
            combined with the controller's limit (the smaller wins).
        integrator: ``"semi-implicit"`` (symplectic Euler), ``"rk4"`` (torque
            held) or ``"implicit"`` (symplectic Euler with the controller's
            damping and the viscous friction implicit, as MuJoCo's
            ``implicitfast``: for stiff loops; :mod:`controllers.integrate`).
        duration: simulated time [s] (default ``reference.duration``).
        options: a :class:`SimOptions` (friction, noise, seed, disturbance,
            progress, max_steps).
        **option_kwargs: :class:`SimOptions` fields as keywords
            (``friction_viscous=0.5``); they override ``options``.

    Returns:
        The :class:`SimResult` with ``m = floor(duration / dt) + 1`` samples.

    Raises:
        InvalidArgument: bad dt, duration, q0/qd0, option values or keywords,
            more than ``max_steps`` steps, a reference whose samples have the
            wrong shape, or a controller for a different joint count.
        SimulationDiverged: the state became non-finite; the message names the
            stiffest joint and a stable dt, and suggests ``integrator="implicit"``.
    """
    opt = _options(options, option_kwargs)
    plant = check_model(plant, "plant")
    if not isinstance(controller, Controller):
        raise InvalidArgument(
            "controller must be a controllers Controller (PD, PDGravity, "
            f"ComputedTorque, ...), got {type(controller).__name__}",
            argument="controller",
        )
    n = int(plant.n)
    controller._bind(n)
    dt = as_scalar(dt, "dt", positive=True)
    _check_flags(integrator, opt)
    if duration is None:
        if not hasattr(reference, "duration"):
            _sample_reference(reference, np.zeros(1), n)  # raises the right error
        duration = reference.duration
    duration = as_scalar(duration, "duration", positive=True)
    m = _steps(duration, dt, int(opt.max_steps))
    loop = _loop(plant, controller, reference, (dt, m), (q0, qd0), tau_limit, opt)
    loop = replace(loop, integrator=integrator)
    return _result(loop, *run(loop))


def _loop(
    plant: Any,
    controller: Controller,
    reference: Any,
    steps: tuple[float, int],
    start: tuple[Any, Any],
    tau_limit: Any,
    opt: SimOptions,
) -> Loop:
    """Validate the options and sample the reference: the run's ingredients."""
    n = int(plant.n)
    (dt, m), (q0, qd0) = steps, start
    rng = _rng(opt.seed)
    fv = _friction(opt.friction_viscous, plant, "viscous", n, "friction_viscous")
    fc = _friction(opt.friction_coulomb, plant, "coulomb", n, "friction_coulomb")
    s_q = _per_joint(opt.noise_std, n, "noise_std")
    s_qd = _per_joint(opt.noise_std_qd, n, "noise_std_qd")
    t = np.arange(m) * dt
    QR, QDR, QDDR = _sample_reference(reference, t, n)
    if isinstance(tau_limit, str) and tau_limit == "plant":
        tau_limit = True
    ctrl = controller._fresh()
    lim = _min_limit(ctrl.tau_limit, as_tau_limit(tau_limit, plant, n, "tau_limit"))
    loop = Loop(
        plant=plant,
        ctrl=ctrl,
        dt=dt,
        t=t,
        QR=QR,
        QDR=QDR,
        QDDR=QDDR,
        q=QR[0].copy() if q0 is None else as_vector(q0, n, "q0").copy(),
        qd=QDR[0].copy() if qd0 is None else as_vector(qd0, n, "qd0").copy(),
        lim=None if lim is None or np.isinf(lim).all() else lim,
        fv=fv,
        fc=fc,
        dist=_disturbance(opt.disturbance, t, n),
        noise_q=None if s_q is None else rng.standard_normal((m, n)) * s_q,
        noise_qd=None if s_qd is None else rng.standard_normal((m, n)) * s_qd,
        integrator="semi-implicit",
        progress=opt.progress,
    )
    return loop


def _check_flags(integrator: Any, opt: SimOptions) -> None:
    if integrator not in _INTEGRATORS:
        raise InvalidArgument(
            f"integrator must be one of {', '.join(map(repr, _INTEGRATORS))}, got "
            f"{integrator!r:.40}",
            argument="integrator",
        )
    progress = opt.progress
    if progress is not False and progress is not True and not callable(progress):
        raise InvalidArgument(
            "progress must be True, False or a callable(fraction)",
            argument="progress",
        )
    ms = opt.max_steps
    if isinstance(ms, bool) or not isinstance(ms, (int, np.integer)):
        raise InvalidArgument(
            f"max_steps must be an int >= 2, got {ms!r:.40}", argument="max_steps"
        )


def _result(lp: Loop, Q: Array, QD: Array, TAU: Array, CMD: Array) -> SimResult:
    t, QR, lim = lp.t, lp.QR, lp.lim
    E = QR - Q
    stats = error_stats(E, t)
    sat = (
        np.mean(np.abs(CMD) > lim, axis=0) if lim is not None else np.zeros(Q.shape[1])
    )
    tool = _tool_error(lp.plant, Q, QR)
    qd_err = lp.QDR - QD
    for a in (t, Q, QD, TAU, CMD, QR, lp.QDR, lp.QDDR, E, qd_err):
        a.setflags(write=False)
    return SimResult(
        t=t,
        q=Q,
        qd=QD,
        tau=TAU,
        tau_command=CMD,
        q_ref=QR,
        qd_ref=lp.QDR,
        qdd_ref=lp.QDDR,
        error=E,
        qd_error=qd_err,
        rms_error=stats.rms,
        max_error=stats.max,
        rms_error_joint=stats.rms_joint,
        max_error_joint=stats.max_joint,
        saturated_fraction=sat,
        tau_limit=lim,
        tool_error=tool,
        tool_rms_error=None if tool is None else float(np.sqrt(np.mean(tool**2))),
        tool_max_error=None if tool is None else float(tool.max()),
        dt=lp.dt,
        integrator=lp.integrator,
    )
