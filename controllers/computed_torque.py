r"""Computed-torque (inverse dynamics) control.

.. math::

    \tau = \hat D(q)\,(\ddot q_{ref} + K_d \dot e + K_p e)
           + \hat C(q, \dot q)\,\dot q + \hat g(q),

with :math:`e = q_{ref} - q` and the hats denoting the controller's model. With an
exact model the closed loop is :math:`\ddot e + K_d \dot e + K_p e = 0`, a
decoupled double integrator per joint (see :mod:`controllers.tuning`). For a
:class:`robots.Robot` the torque is evaluated in pinocchio's RNEA form,
``rnea(q, qd, v)`` with ``v = qdd_ref + Kd ė + Kp e``, which is the same quantity.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .base import ModelController, as_gain_matrix

Array = NDArray[np.float64]

__all__ = ["ComputedTorque"]


class ComputedTorque(ModelController):
    r"""Computed-torque control on the controller's model.

    Args:
        model: a :class:`robots.Robot` (RNEA via pinocchio) or any DynamicsModel
            (``mass_matrix``, ``coriolis``, ``gravity``); it may differ from the
            plant (:func:`robots.perturb`).
        kp: proportional gain of the error dynamics [1/s²]: scalar, (n,) or
            symmetric PSD (n, n).
        kd: derivative gain [1/s], same forms.
        tau_limit: None, True (the model's ``tau_lim``) or a scalar / (n,)
            vector of limits [N·m or N].

    Raises:
        InvalidArgument: bad model, gains or ``tau_limit``.
    """

    def _compute(
        self, q: Array, qd: Array, q_ref: Array, qd_ref: Array, qdd_ref: Array
    ) -> Array:
        v = self._pd(q_ref - q, qd_ref - qd)
        v += qdd_ref
        if self._is_robot:
            return pin.rnea(self._pm, self._pdata, q, qd, v)
        m = self.model
        return m.mass_matrix(q) @ v + m.coriolis(q, qd) @ qd + m.gravity(q)

    def _damping(self, q: Array) -> Array | None:
        return self._mass_matrix(q) @ as_gain_matrix(self._kd, self.n)

    def _stiffness(self, q: Array) -> Array | None:
        return self._mass_matrix(q) @ as_gain_matrix(self._kp, self.n)
