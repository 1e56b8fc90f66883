r"""Fixed-step integrators of the closed loop and the explicit step's stability.

Per step the controller's torque :math:`\tau_k` is held (zero-order hold) and the
plant :math:`D(q)\ddot q = \tau - \tau_f + \tau_d - C(q,\dot q)\dot q - g(q)` is
advanced by one of:

* ``"semi-implicit"`` — symplectic Euler, :math:`\dot q_{k+1} = \dot q_k + h\ddot
  q_k`, :math:`q_{k+1} = q_k + h\dot q_{k+1}`;
* ``"rk4"`` — classical Runge–Kutta with the torque held;
* ``"implicit"`` — symplectic Euler with the velocity-proportional forces taken
  implicitly, as MuJoCo's ``implicitfast`` integrator does [MuJoCo]_: with
  :math:`B = B_c(q) + F_v` (the controller's damping :math:`B_c = -\partial\tau/
  \partial\dot q`, e.g. :math:`K_d` for PD, :math:`\hat D K_d` for computed torque,
  plus the viscous friction), the acceleration solves
  :math:`(D + hB)\,\ddot q = D\,\ddot q_{\rm explicit}`, i.e. the damping force is
  evaluated at :math:`\dot q_{k+1}` (linearised). It is unconditionally stable for
  the damping and identical to ``"semi-implicit"`` as :math:`h \to 0`.

Stability of the explicit step on one joint (inertia :math:`D_{jj}`, damping
:math:`b`, stiffness :math:`k`; :math:`c = b/D_{jj}`, :math:`\omega^2 = k/D_{jj}`):
symplectic Euler maps :math:`(e, \dot e)` by a matrix with determinant
:math:`1 - hc` and trace :math:`2 - hc - h^2\omega^2`; the Jury conditions give
:math:`h^2\omega^2 + 2hc < 4`, i.e.

.. math:: h < h^* = \frac{4}{c + \sqrt{c^2 + 4\omega^2}}

(:math:`2/c` without stiffness — the ``dt·b/D < 2`` rule — and :math:`2/\omega`
without damping). :func:`stable_dt` evaluates it per joint.

.. [MuJoCo] E. Todorov et al., MuJoCo documentation, "Numerical integration:
   implicitfast", https://mujoco.readthedocs.io/en/stable/computation/index.html
"""

from __future__ import annotations

import functools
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

from .base import Controller
from .result import SimulationDiverged

Array = NDArray[np.float64]
_log = logging.getLogger(__name__)

__all__ = ["Loop", "implicit_step", "plant_torque", "rk4_step", "run", "stable_dt"]

_CHUNK = 250  # steps between divergence checks / progress reports

Dynamics = Callable[[Array, Array, Array], Array]


def plant_torque(
    tau: Array, qd: Array, fv: Array | None, fc: Array | None, ext: Array | None
) -> Array:
    """Return ``τ - F_v q̇ - F_c sign(q̇) + τ_d`` (n,) [N·m or N]."""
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


def rk4_step(
    fd: Dynamics,
    q: Array,
    qd: Array,
    tau: Array,
    fv: Array | None,
    fc: Array | None,
    ext: Array | None,
    h: float,
) -> tuple[Array, Array]:
    """Advance ``(q, q̇)`` by one classical Runge–Kutta step with ``tau`` held."""

    def acc(qq: Array, vv: Array) -> Array:
        return np.asarray(fd(qq, vv, plant_torque(tau, vv, fv, fc, ext)))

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


def implicit_step(
    qdd_explicit: Array, D: Array, B: Array, qd: Array, q: Array, h: float
) -> None:
    """Advance ``q, q̇`` in place by one step with the damping ``B`` implicit.

    Args:
        qdd_explicit: (n,) the explicit acceleration ``D⁻¹(τ - h(q, q̇))`` with
            every force (damping included) evaluated at ``q̇_k``.
        D: (n, n) mass matrix at ``q_k``.
        B: (n, n) damping ``-∂(forces)/∂q̇`` at ``q_k``.
        qd: (n,) velocity, updated to ``q̇_{k+1}``.
        q: (n,) position, updated to ``q_k + h q̇_{k+1}``.
        h: step [s].
    """
    qdd = np.linalg.solve(D + h * B, D @ qdd_explicit)
    qd += h * qdd
    q += h * qd


def stable_dt(D: Array, B: Array | None, K: Array | None) -> Array:
    """Return the per-joint step bound ``h*`` (n,) [s] of the explicit step.

    Args:
        D: (n, n) mass matrix.
        B: (n, n) damping (controller + viscous friction), or None.
        K: (n, n) stiffness (the controller's ``-∂τ/∂q``), or None.

    Returns:
        ``4 / (c + sqrt(c² + 4ω²))`` per joint with ``c = B_jj / D_jj`` and
        ``ω² = K_jj / D_jj`` (inf where both vanish).
    """
    d = np.maximum(np.diag(D), 1e-300)
    c = np.zeros_like(d) if B is None else np.maximum(np.diag(B), 0.0) / d
    w2 = np.zeros_like(d) if K is None else np.maximum(np.diag(K), 0.0) / d
    den = c + np.sqrt(c * c + 4.0 * w2)
    with np.errstate(divide="ignore"):
        return np.where(den > 0.0, 4.0 / np.where(den > 0.0, den, 1.0), math.inf)


@dataclass
class Loop:
    """Validated ingredients of one run (the reference sampled at the step times)."""

    plant: Any
    ctrl: Controller
    dt: float
    t: Array
    QR: Array
    QDR: Array
    QDDR: Array
    q: Array
    qd: Array
    lim: Array | None
    fv: Array | None
    fc: Array | None
    dist: Array | None
    noise_q: Array | None
    noise_qd: Array | None
    integrator: str
    progress: bool | Callable[[float], None]


def _dynamics(plant: Any) -> tuple[Any, Any]:
    """(forward dynamics, mass matrix) callables of the plant, on a private Data."""
    if isinstance(plant, Robot):
        pm = plant.model
        pdata = pm.createData()
        crba = pin.crba
        fd = functools.partial(pin.aba, pm, pdata)  # a C call in the hot loop

        def mass(q: Array) -> Array:
            M = crba(pm, pdata, q)
            return np.triu(M) + np.triu(M, 1).T

        return fd, mass
    return plant.forward_dynamics, plant.mass_matrix


def run(lp: Loop) -> tuple[Array, Array, Array, Array]:
    """Integrate the loop; return the (m, n) records Q, QD, TAU, CMD."""
    m, n = lp.QR.shape
    Q, QD, TAU = np.empty((m, n)), np.empty((m, n)), np.empty((m, n))
    CMD = np.empty((m, n)) if lp.lim is not None else TAU
    fd, mass = _dynamics(lp.plant)
    compute, q, qd, dt, lim = lp.ctrl._compute, lp.q, lp.qd, lp.dt, lp.lim
    QR, QDR, QDDR = lp.QR, lp.QDR, lp.QDDR
    plain = lp.integrator == "semi-implicit" and all(
        x is None for x in (lp.fv, lp.fc, lp.dist, lp.noise_q, lp.noise_qd, lim)
    )
    _log.debug("simulate: %d steps of %g s, plain loop=%s", m, dt, plain)
    start = 0
    while start < m:
        stop = min(start + _CHUNK, m)
        if plain:
            # The hot loop: controller, forward dynamics and symplectic Euler.
            for k in range(start, stop):
                tau = compute(q, qd, QR[k], QDR[k], QDDR[k])
                Q[k] = q
                QD[k] = qd
                TAU[k] = tau
                qd += dt * fd(q, qd, tau)
                q += dt * qd
        else:
            for k in range(start, stop):
                qm = q if lp.noise_q is None else q + lp.noise_q[k]
                qdm = qd if lp.noise_qd is None else qd + lp.noise_qd[k]
                cmd = compute(qm, qdm, QR[k], QDR[k], QDDR[k])
                Q[k] = q
                QD[k] = qd
                CMD[k] = cmd
                tau = cmd if lim is None else np.clip(cmd, -lim, lim)
                TAU[k] = tau
                q, qd = _step(lp, fd, mass, q, qd, tau, k)
        if not (np.isfinite(q).all() and np.isfinite(qd).all()):
            raise _diverged(lp, mass, Q, start, stop)
        start = stop
        _report(lp.progress, stop / m)
    return Q, QD, TAU, CMD


def _step(
    lp: Loop, fd: Any, mass: Any, q: Array, qd: Array, tau: Array, k: int
) -> tuple[Array, Array]:
    """One step of the chosen integrator with friction and disturbance."""
    ext = None if lp.dist is None else lp.dist[k]
    if lp.integrator == "rk4":
        return rk4_step(fd, q, qd, tau, lp.fv, lp.fc, ext, lp.dt)
    qdd = fd(q, qd, plant_torque(tau, qd, lp.fv, lp.fc, ext))
    if lp.integrator == "implicit":
        implicit_step(qdd, mass(q), _damping(lp, q), qd, q, lp.dt)
    else:
        qd += lp.dt * qdd
        q += lp.dt * qd
    return q, qd


def _damping(lp: Loop, q: Array) -> Array:
    """B(q) = the controller's -∂τ/∂q̇ plus the viscous friction, (n, n)."""
    n = q.shape[0]
    B = lp.ctrl._damping(q)
    B = np.zeros((n, n)) if B is None else np.array(B, dtype=float)
    if lp.fv is not None:
        B[np.diag_indices(n)] += lp.fv
    return B


def _diverged(
    lp: Loop, mass: Any, Q: Array, start: int, stop: int
) -> SimulationDiverged:
    """The divergence error, naming the joint the explicit step is unstable on."""
    bad = np.flatnonzero(~np.isfinite(Q[start:stop]).all(axis=1))
    k_bad = start + int(bad[0]) if bad.size else stop
    t_bad = k_bad * lp.dt
    head = f"simulate: the closed loop diverged (non-finite state) at t = {t_bad:.4g} s"
    q = Q[start]
    try:
        D = np.asarray(mass(q), dtype=float)
        B = _damping(lp, q)
        K = lp.ctrl._stiffness(q)
        h = stable_dt(D, B, K)
    except Exception:  # noqa: BLE001 - a diagnosis must not mask the divergence
        h = None
    if (
        h is None
        or not np.isfinite(h).any()
        or lp.integrator == "implicit"
        or (float(h.min()) > lp.dt)
    ):
        return SimulationDiverged(
            f"{head}; lower the gains or dt, or check the plant",
            argument="controller",
            t=t_bad,
            index=None,
            stable_dt=None,
        )
    j = int(np.argmin(h))
    ratio = lp.dt * B[j, j] / D[j, j]
    return SimulationDiverged(
        f"{head}: the explicit {lp.integrator!r} step is unstable on joint {j + 1} "
        f"(index {j}): dt·b/D = {ratio:.3g} with damping b = {B[j, j]:.4g} "
        f"(controller + viscous friction) and inertia D = {D[j, j]:.4g}; it is "
        f"stable for dt < {h[j]:.3g} s on that joint — use dt <= "
        f"{0.5 * float(h.min()):.2g} s or integrator='implicit'",
        argument="dt",
        t=t_bad,
        index=j,
        stable_dt=0.5 * float(h.min()),
    )


def _report(progress: bool | Callable[[float], None], fraction: float) -> None:
    if progress is True:
        sys.stderr.write(f"\rsimulate: {100.0 * fraction:5.1f} %")
        if fraction >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()
    elif progress is not False:
        progress(fraction)
