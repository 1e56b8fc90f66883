r"""Torque along a path: ``τ = a(s) s̈ + b(s) ṡ² + c(s)`` by batched RNEA.

With ``q̇ = q′ ṡ`` and ``q̈ = q′ s̈ + q″ ṡ²`` the inverse dynamics ``τ = D(q) q̈ +
C(q, q̇) q̇ + g(q)`` is affine in ``(s̈, ṡ²)``: ``a = D q′ = rnea(q, 0, q′) − g``,
``b = D q″ + C(q, q′) q′ = rnea(q, q′, q″) − g`` (C q̇ is quadratic in q̇) and ``c
= g = rnea(q, 0, 0)``. Three RNEA per point, run for all points at once by
pinocchio's ``rneaInParallel`` (C++, one thread) on a pinocchio robot; models
without a pinocchio ``Model`` (the Lagrangian catalog models) use their own
``inverse_dynamics`` point by point.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .stages import TorqueTerms

Array = NDArray[np.float64]


class BatchDynamics:
    """Inverse dynamics of many ``(q, q̇, q̈)`` at once for one robot.

    Args:
        robot: a robot with a pinocchio ``model`` (batched, in C++) or any
            model with ``inverse_dynamics(q, qd, qdd)`` (a Python loop).
    """

    def __init__(self, robot: Any) -> None:
        self.robot = robot
        model = getattr(robot, "model", None)
        self._pool = pin.ModelPool(model, 1) if isinstance(model, pin.Model) else None

    def rnea(self, q: Array, qd: Array, qdd: Array) -> Array:
        """Return τ (m, n) for the rows of ``q``, ``qd``, ``qdd`` (m, n) each."""
        if q.shape[0] == 0:
            return np.zeros_like(q)
        if self._pool is None:
            f = self.robot.inverse_dynamics
            return np.array([f(*x) for x in zip(q, qd, qdd, strict=True)])
        tau = np.empty((q.shape[1], q.shape[0]), order="F")
        pin.rneaInParallel(
            1,
            self._pool,
            np.asfortranarray(q.T),
            np.asfortranarray(qd.T),
            np.asfortranarray(qdd.T),
            tau,
        )
        return tau.T

    def path_terms(self, q: Array, dq: Array, ddq: Array) -> TorqueTerms:
        """Return a(s), b(s), c(s) (each (m, n)) of ``τ = a s̈ + b ṡ² + c``."""
        m = q.shape[0]
        zero = np.zeros_like(dq)
        Q = np.concatenate([q, q, q])
        V = np.concatenate([zero, zero, dq])
        A = np.concatenate([zero, dq, ddq])
        tau = self.rnea(Q, V, A)
        c = tau[:m]
        return TorqueTerms(tau[m : 2 * m] - c, tau[2 * m :] - c, c)
