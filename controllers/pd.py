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

from robots import Robot

from .base import Controller, as_gain, as_tau_limit, check_model

Array = NDArray[np.float64]

__all__ = ["PD", "PDGravity"]


def _gain_dim(*gains: float | Array) -> int | None:
    dims = {g.shape[0] for g in gains if isinstance(g, np.ndarray)}
    if len(dims) > 1:
        from robots.errors import InvalidArgument

        raise InvalidArgument(
            f"kp and kd must have the same joint count, got {sorted(dims)}",
            argument="kd",
        )
    return dims.pop() if dims else None


class _GainMixin:
    _kp: Any
    _kd: Any
    _matrix: bool

    def _set_gains(self, kp: Any, kd: Any, n: int | None) -> None:
        self._kp = as_gain(kp, n, "kp")
        self._kd = as_gain(kd, n, "kd")
        kpm = isinstance(self._kp, np.ndarray) and self._kp.ndim == 2
        kdm = isinstance(self._kd, np.ndarray) and self._kd.ndim == 2
        self._matrix = kpm or kdm
        if self._matrix:
            dim = n if n is not None else _gain_dim(self._kp, self._kd)
            # One form for the hot loop: both as (n, n) matrices.
            self._kp = _as_matrix(self._kp, dim)
            self._kd = _as_matrix(self._kd, dim)

    @property
    def kp(self) -> float | Array:
        """Proportional gain (scalar, (n,) or (n, n)) [N·m/rad]."""
        return self._kp

    @property
    def kd(self) -> float | Array:
        """Derivative gain (scalar, (n,) or (n, n)) [N·m·s/rad]."""
        return self._kd

    def _pd(self, e: Array, ed: Array) -> Array:
        if self._matrix:
            return self._kp @ e + self._kd @ ed
        v = self._kp * e
        v += self._kd * ed
        return v


def _as_matrix(k: float | Array, n: int | None) -> Array:
    if isinstance(k, np.ndarray) and k.ndim == 2:
        return k
    assert n is not None  # a matrix gain fixes n
    m = np.diag(np.broadcast_to(np.asarray(k, dtype=float), (n,))).astype(float)
    m.setflags(write=False)
    return m


class _ModelMixin(_GainMixin):
    """Shared set-up of the controllers that evaluate a dynamics model.

    On a :class:`robots.Robot` they call pinocchio directly on a private
    ``Data`` (so parallel simulations do not share one); ``_fresh`` gives a copy
    with its own.
    """

    model: Any
    n: int

    def __init__(self, model: Any, kp: Any, kd: Any, *, tau_limit: Any = None) -> None:
        self.model = check_model(model)
        self.n = int(model.n)
        self._set_gains(kp, kd, self.n)
        self.tau_limit = as_tau_limit(tau_limit, model, self.n, "tau_limit")
        self._setup()

    def _setup(self) -> None:
        self._is_robot = isinstance(self.model, Robot)
        if self._is_robot:
            self._pm = self.model.model
            self._pdata = self._pm.createData()

    def _fresh(self) -> Any:
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        new._setup()
        return new


class PD(_GainMixin, Controller):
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
            self.n = _gain_dim(self._kp, self._kd)
        self.tau_limit = as_tau_limit(tau_limit, None, self.n, "tau_limit")
        if self.n is None and self.tau_limit is not None:
            self.n = self.tau_limit.shape[0]

    def _compute(
        self, q: Array, qd: Array, q_ref: Array, qd_ref: Array, qdd_ref: Array
    ) -> Array:
        return self._pd(q_ref - q, qd_ref - qd)

    def __repr__(self) -> str:
        return f"PD(kp={self._kp!r}, kd={self._kd!r})"


class PDGravity(_ModelMixin, Controller):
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

    def __repr__(self) -> str:
        name = getattr(self.model, "name", type(self.model).__name__)
        return f"PDGravity(model={name!r}, kp={self._kp!r}, kd={self._kd!r})"
