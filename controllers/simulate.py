r"""Closed-loop simulation at a fixed step: :func:`simulate` → :class:`SimResult`.

The plant obeys :math:`D(q)\ddot q + C(q,\dot q)\dot q + g(q) = \tau - \tau_f + \tau_d`
with friction :math:`\tau_f = F_v \dot q + F_c\,\mathrm{sign}(\dot q)` and an
external disturbance :math:`\tau_d(t)`. The controller's torque is held constant
over each step (zero-order hold, as in a digital controller) and clipped at the
torque limit. For a :class:`robots.Robot` plant the forward dynamics is
pinocchio's ABA on a private ``pin.Data``; other plants use their
``forward_dynamics``.
"""

from __future__ import annotations

import logging
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from robots import Robot
from robots.errors import ArmtrackError, InvalidArgument
from robots.validation import as_array, as_scalar, as_vector

from .base import Controller, as_tau_limit, check_model
from .metrics import error_stats

Array = NDArray[np.float64]
_log = logging.getLogger(__name__)

__all__ = ["SimResult", "SimulationDiverged", "simulate"]

_CHUNK = 250  # steps between divergence checks / progress reports


class SimulationDiverged(ArmtrackError):
    """The closed loop blew up (non-finite state); ``t`` is the first bad time [s]."""


@dataclass(frozen=True)
class SimResult:
    """The record of one closed-loop simulation (arrays are read-only).

    Attributes:
        t: (m,) sample times [s], ``t[k] = k dt``.
        q, qd: (m, n) plant positions [rad or m] and velocities at ``t``.
        tau: (m, n) torque applied over ``[t_k, t_k + dt)`` (after saturation).
        tau_command: (m, n) controller torque before saturation.
        q_ref, qd_ref, qdd_ref: (m, n) reference sampled at ``t``.
        error: (m, n) ``q_ref - q``; ``qd_error``: ``qd_ref - qd``.
        rms_error, max_error: RMS and max |e| over all joints and samples.
        rms_error_joint, max_error_joint: (n,) the same per joint.
        saturated_fraction: (n,) fraction of samples at which each joint's
            command exceeded the torque limit (zeros without a limit).
        tau_limit: (n,) limit used, or None.
        tool_error: (m,) distance [m] between the tool positions at ``q_ref``
            and at ``q`` for plants with forward kinematics, else None.
        tool_rms_error, tool_max_error: its RMS and maximum [m], or None.
        dt: step [s]; ``integrator``: ``"semi-implicit"`` or ``"rk4"``.
    """

    t: Array
    q: Array
    qd: Array
    tau: Array
    tau_command: Array
    q_ref: Array
    qd_ref: Array
    qdd_ref: Array
    error: Array
    qd_error: Array
    rms_error: float
    max_error: float
    rms_error_joint: Array
    max_error_joint: Array
    saturated_fraction: Array
    tau_limit: Array | None
    tool_error: Array | None
    tool_rms_error: float | None
    tool_max_error: float | None
    dt: float
    integrator: str

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])

    @property
    def final_error(self) -> Array:
        """(n,) error at the last sample."""
        return self.error[-1]


def _per_joint(x: Any, n: int, name: str, *, nonneg: bool = True) -> Array | None:
    if x is None:
        return None
    v = np.asarray(x, dtype=float) if not isinstance(x, (str, bytes)) else None
    if v is None or v.ndim > 1:
        raise InvalidArgument(
            f"{name} must be a number or a vector of length {n}, got {x!r}",
            argument=name,
        )
    v = np.full(n, float(v)) if v.ndim == 0 else as_vector(v, n, name)
    if not np.isfinite(v).all():
        raise InvalidArgument(f"{name} must be finite, got {v}", argument=name)
    if nonneg and (v < 0).any():
        raise InvalidArgument(f"{name} must be >= 0 per joint, got {v}", argument=name)
    return v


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
    a = np.asarray(dist, dtype=float)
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
    friction_viscous: Any = None,
    friction_coulomb: Any = None,
    noise_std: Any = None,
    noise_std_qd: Any = None,
    seed: int | np.random.Generator | None = None,
    disturbance: Callable[[float], Any] | Any = None,
    duration: float | None = None,
    progress: bool | Callable[[float], None] = False,
) -> SimResult:
    r"""Simulate ``controller`` driving ``plant`` along ``reference``.

    Args:
        plant: the simulated system: a :class:`robots.Robot` (pinocchio ABA) or
            any DynamicsModel with ``forward_dynamics(q, qd, tau)``.
        controller: a :class:`~controllers.base.Controller`.
        reference: anything with ``duration`` [s] and ``sample(t)`` →
            ``(q, qd, qdd)``; sampled once at all step times (vectorised).
        dt: fixed step [s], > 0.
        q0: (n,) initial position [rad or m]; default the reference at t = 0.
        qd0: (n,) initial velocity; default the reference velocity at t = 0.
        tau_limit: torque saturation [N·m or N]: None (only the controller's own
            limit, if any), True or ``"plant"`` (the plant's ``tau_lim``), or a
            scalar / (n,) vector. Combined with the controller's limit (the
            smaller wins).
        integrator: ``"semi-implicit"`` (symplectic Euler: q̇ first, then q with
            the new q̇) or ``"rk4"`` (classical Runge–Kutta, torque held).
        friction_viscous: F_v, scalar or (n,) >= 0 [N·m·s/rad].
        friction_coulomb: F_c, scalar or (n,) >= 0 [N·m].
        noise_std: standard deviation of Gaussian noise on the measured q
            (scalar or (n,)) [rad or m]; the error record uses the true q.
        noise_std_qd: the same for the measured q̇ [rad/s or m/s].
        seed: seed or Generator for the noise (reproducible).
        disturbance: external torque on the plant: a callable ``t -> (n,)``, a
            constant (n,) or an (m, n) array at the step times [N·m or N].
        duration: simulated time [s] (default ``reference.duration``).
        progress: True writes a one-line progress report to stderr; a callable
            receives the completed fraction in [0, 1]; False (default) is silent.

    Returns:
        The :class:`SimResult` with ``m = floor(duration / dt) + 1`` samples.

    Raises:
        InvalidArgument: bad dt, duration, q0/qd0 length, option values, a
            reference whose samples have the wrong shape, or a controller for a
            different joint count.
        SimulationDiverged: the state became non-finite (unstable loop).
    """
    plant = check_model(plant, "plant")
    if not isinstance(controller, Controller):
        raise InvalidArgument(
            "controller must be a controllers Controller (PD, PDGravity, "
            f"ComputedTorque, ...), got {type(controller).__name__}",
            argument="controller",
        )
    n = int(plant.n)
    controller._bind(n)
    ctrl = controller._fresh()
    dt = as_scalar(dt, "dt", positive=True)
    if integrator not in ("semi-implicit", "rk4"):
        raise InvalidArgument(
            f"integrator must be 'semi-implicit' or 'rk4', got {integrator!r}",
            argument="integrator",
        )
    if duration is None:
        if not hasattr(reference, "duration"):
            _sample_reference(reference, np.zeros(1), n)  # raises the right error
        duration = reference.duration
    duration = as_scalar(duration, "duration", positive=True)
    m = int(math.floor(duration / dt + 1e-9)) + 1
    if m < 2:
        raise InvalidArgument(
            f"duration ({duration} s) must be at least one step dt ({dt} s)",
            argument="duration",
        )
    t = np.arange(m) * dt
    QR, QDR, QDDR = _sample_reference(reference, t, n)
    q = QR[0].copy() if q0 is None else as_vector(q0, n, "q0").copy()
    qd = QDR[0].copy() if qd0 is None else as_vector(qd0, n, "qd0").copy()

    if isinstance(tau_limit, str) and tau_limit == "plant":
        tau_limit = True
    lim = _min_limit(ctrl.tau_limit, as_tau_limit(tau_limit, plant, n, "tau_limit"))
    if lim is not None and np.isinf(lim).all():
        lim = None
    fv = _per_joint(friction_viscous, n, "friction_viscous")
    fc = _per_joint(friction_coulomb, n, "friction_coulomb")
    s_q = _per_joint(noise_std, n, "noise_std")
    s_qd = _per_joint(noise_std_qd, n, "noise_std_qd")
    dist = _disturbance(disturbance, t, n)
    rng = np.random.default_rng(seed)
    noise_q = None if s_q is None else rng.standard_normal((m, n)) * s_q
    noise_qd = None if s_qd is None else rng.standard_normal((m, n)) * s_qd
    if progress is not False and progress is not True and not callable(progress):
        raise InvalidArgument(
            "progress must be True, False or a callable(fraction)",
            argument="progress",
        )

    Q = np.empty((m, n))
    QD = np.empty((m, n))
    TAU = np.empty((m, n))
    CMD = np.empty((m, n)) if lim is not None else TAU
    compute = ctrl._compute
    if isinstance(plant, Robot):
        pm = plant.model
        pdata = pm.createData()
        aba = pin.aba

        def fd(q: Array, qd: Array, tau: Array) -> Array:
            return aba(pm, pdata, q, qd, tau)

    else:
        fd = plant.forward_dynamics

    plain = (
        fv is None
        and fc is None
        and dist is None
        and noise_q is None
        and noise_qd is None
        and lim is None
        and integrator == "semi-implicit"
    )
    _log.debug("simulate: %d steps of %g s, plain loop=%s", m, dt, plain)
    lo = None if lim is None else -lim
    start = 0
    while start < m:
        stop = min(start + _CHUNK, m)
        if plain and isinstance(plant, Robot):
            # The hot loop: controller, ABA and symplectic Euler, nothing else.
            for k in range(start, stop):
                tau = compute(q, qd, QR[k], QDR[k], QDDR[k])
                Q[k] = q
                QD[k] = qd
                TAU[k] = tau
                qd += dt * aba(pm, pdata, q, qd, tau)
                q += dt * qd
        else:
            for k in range(start, stop):
                qm = q if noise_q is None else q + noise_q[k]
                qdm = qd if noise_qd is None else qd + noise_qd[k]
                cmd = compute(qm, qdm, QR[k], QDR[k], QDDR[k])
                Q[k] = q
                QD[k] = qd
                CMD[k] = cmd
                if lim is not None:
                    tau = np.minimum(cmd, lim)
                    np.maximum(tau, lo, out=tau)
                    TAU[k] = tau
                else:
                    tau = cmd
                ext = None if dist is None else dist[k]
                if integrator == "semi-implicit":
                    qd += dt * fd(q, qd, _plant_torque(tau, qd, fv, fc, ext))
                    q += dt * qd
                else:
                    q, qd = _rk4(fd, q, qd, tau, fv, fc, ext, dt)
        if not (np.isfinite(q).all() and np.isfinite(qd).all()):
            bad = np.flatnonzero(~np.isfinite(Q[start:stop]).all(axis=1))
            k_bad = start + int(bad[0]) if bad.size else stop
            t_bad = k_bad * dt
            raise SimulationDiverged(
                f"simulate: the closed loop diverged (non-finite state) at "
                f"t = {t_bad:.4g} s; lower the gains or dt, or check the plant",
                argument="controller",
                t=t_bad,
            )
        start = stop
        if progress is True:
            sys.stderr.write(f"\rsimulate: {100.0 * stop / m:5.1f} %")
            if stop == m:
                sys.stderr.write("\n")
            sys.stderr.flush()
        elif progress is not False:
            progress(stop / m)

    E = QR - Q
    stats = error_stats(E, t)
    if lim is not None:
        sat = np.mean(np.abs(CMD) > lim, axis=0)
    else:
        sat = np.zeros(n)
    tool = _tool_error(plant, Q, QR)
    arrays = [t, Q, QD, TAU, CMD, QR, QDR, QDDR, E]
    for a in arrays:
        a.setflags(write=False)
    qd_err = QDR - QD
    qd_err.setflags(write=False)
    return SimResult(
        t=t,
        q=Q,
        qd=QD,
        tau=TAU,
        tau_command=CMD,
        q_ref=QR,
        qd_ref=QDR,
        qdd_ref=QDDR,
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
        dt=dt,
        integrator=integrator,
    )


def _plant_torque(
    tau: Array, qd: Array, fv: Array | None, fc: Array | None, ext: Array | None
) -> Array:
    if fv is None and fc is None and ext is None:
        return tau
    out = tau.copy()
    if fv is not None:
        out -= fv * qd
    if fc is not None:
        out -= fc * np.sign(qd)
    if ext is not None:
        out += ext
    return out


def _rk4(
    fd: Callable[[Array, Array, Array], Array],
    q: Array,
    qd: Array,
    tau: Array,
    fv: Array | None,
    fc: Array | None,
    ext: Array | None,
    h: float,
) -> tuple[Array, Array]:
    def acc(qq: Array, vv: Array) -> Array:
        return np.asarray(fd(qq, vv, _plant_torque(tau, vv, fv, fc, ext)))

    a1 = acc(q, qd)
    v2 = qd + 0.5 * h * a1
    a2 = acc(q + 0.5 * h * qd, v2)
    v3 = qd + 0.5 * h * a2
    a3 = acc(q + 0.5 * h * v2, v3)
    v4 = qd + h * a3
    a4 = acc(q + h * v3, v4)
    q_new = q + (h / 6.0) * (qd + 2.0 * v2 + 2.0 * v3 + v4)
    qd_new = qd + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return q_new, qd_new
