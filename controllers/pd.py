r"""PD and PD + gravity control.

.. math::

    \tau = K_p e + K_d \dot e \quad (\text{PD}), \qquad
    \tau = K_p e + K_d \dot e + g(q) \quad (\text{PD + gravity}),

with :math:`e = q_{ref} - q`, :math:`\dot e = \dot q_{ref} - \dot q`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .base import GainController, ModelController, as_tau_limit, gain_dim

Array = NDArray[np.float64]

__all__ = ["PD", "PDGravity"]


class PD(GainController):
    r"""Model-free PD control, :math:`\tau = K_p e + K_d \dot e`.

    Args:
        kp: proportional gain: scalar, (n,) per joint, or symmetric PSD (n, n)
            [N·m/rad or N/m].
        kd: derivative gain, same forms [N·m·s/rad or N·s/m].
        tau_limit: optional saturation: a scalar or (n,) vector of limits
            [N·m or N] (inf = unlimited).

    Raises:
        InvalidArgument: a negative, non-finite or wrong-shape gain, a matrix gain
            that is not symmetric PSD, or a bad ``tau_limit``.
    """

    def __init__(self, kp: Any, kd: Any, *, tau_limit: Any = None) -> None:
        self._set_gains(kp, kd, None)
        if isinstance(self._kp, np.ndarray) or isinstance(self._kd, np.ndarray):
            self.n = gain_dim(self._kp, self._kd)
        self.tau_limit = as_tau_limit(tau_limit, None, self.n, "tau_limit")
        if self.n is None and self.tau_limit is not None:
            self.n = self.tau_limit.shape[0]

    def _compute(
        self, q: Array, qd: Array, q_ref: Array, qd_ref: Array, qdd_ref: Array
    ) -> Array:
        return self._pd(q_ref - q, qd_ref - qd)

    def __repr__(self) -> str:
        return f"PD(kp={self._kp!r}, kd={self._kd!r})"


class PDGravity(ModelController):
    r"""PD control with gravity compensation, :math:`\tau = K_p e + K_d \dot e + g(q)`.

    ``g`` comes from the controller's ``model``, which may differ from the plant
    (e.g. :func:`robots.perturb`). For a :class:`robots.Robot` it is evaluated
    with pinocchio directly on the controller's own ``pin.Data``.

    Args:
        model: a :class:`robots.Robot` or any DynamicsModel.
        kp: proportional gain: scalar, (n,) or symmetric PSD (n, n).
        kd: derivative gain, same forms.
        tau_limit: None (no saturation), True (the model's ``tau_lim``), or a
            scalar / (n,) vector of limits [N·m or N].

    Raises:
        InvalidArgument: bad model, gains or ``tau_limit``.
    """

    def _compute(
        self, q: Array, qd: Array, q_ref: Array, qd_ref: Array, qdd_ref: Array
    ) -> Array:
        tau = self._pd(q_ref - q, qd_ref - qd)
        if self._is_robot:
            tau += pin.computeGeneralizedGravity(self._pm, self._pdata, q)
        else:
            tau += self.model.gravity(q)
        return tau
