r"""Controller interface and the reference protocol.

A :class:`Controller` maps the measured state and the reference to a joint torque,

.. math:: \tau = f(q, \dot q, q_{ref}, \dot q_{ref}, \ddot q_{ref}),

with the tracking error :math:`e = q_{ref} - q` (SI units, radians). A
:class:`Reference` is anything with ``duration`` [s] and ``sample(t)`` returning
``(q, qd, qdd)``; a ``planner.Trajectory`` fits without an import.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, Protocol, runtime_checkable

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from robots import Robot
from robots.errors import InvalidArgument
from robots.validation import MAX_MAGNITUDE, as_array, as_real_array, as_vector

Array = NDArray[np.float64]

#: Largest accepted gain entry (SI units): with errors of a few radians and
#: inertias of a few kg·m² the torque stays far from float overflow.
MAX_GAIN = MAX_MAGNITUDE

__all__ = [
    "Controller",
    "GainController",
    "ModelController",
    "Reference",
    "as_gain",
    "as_gain_matrix",
    "as_tau_limit",
    "check_model",
    "gain_dim",
]


@runtime_checkable
class Reference(Protocol):
    """A joint reference: ``duration`` [s] and ``sample(t) -> (q, qd, qdd)``.

    ``sample`` takes a scalar t and returns three (n,) arrays, or an array t of
    shape (m,) and returns three (m, n) arrays [rad, rad/s, rad/s²].
    """

    @property
    def duration(self) -> float:  # noqa: D102
        ...

    def sample(self, t: Any) -> tuple[Array, Array, Array]:  # noqa: D102
        ...


def as_gain(k: Any, n: int | None, name: str) -> float | Array:
    """Validate a gain: a scalar >= 0, an (n,) vector >= 0 or a symmetric PSD (n, n).

    Args:
        k: the gain.
        n: expected dimension, or None when not yet known (then any length).
        name: argument name for the error message (``"kp"``, ``"kd"``).

    Returns:
        A float (scalar gain, only when ``n`` is None), an (n,) vector or an
        (n, n) matrix, as a fresh read-only float64 array.

    Raises:
        InvalidArgument: wrong shape, NaN/inf, a negative entry, an entry above
            :data:`MAX_GAIN`, or a matrix that is not symmetric positive
            semidefinite.
    """
    m = n or "n"
    form = f"a number >= 0, a vector of {m} numbers >= 0 or a symmetric PSD ({m}, {m}) "
    a = np.array(as_real_array(k, name, form + "matrix"))  # (a fresh copy)
    if a.ndim > 2 or (a.ndim == 2 and a.shape[0] != a.shape[1]):
        raise InvalidArgument(
            f"{name} must be a scalar, an (n,) vector or a square (n, n) matrix, "
            f"got shape {a.shape}",
            argument=name,
        )
    if n is not None and a.ndim >= 1 and a.shape[0] != n:
        raise InvalidArgument(
            f"{name} must be a scalar, a vector of length {n} or an ({n}, {n}) "
            f"matrix, got shape {a.shape}",
            argument=name,
        )
    if not np.isfinite(a).all():
        raise InvalidArgument(f"{name} must be finite, got {a}", argument=name)
    if a.size and float(np.abs(a).max()) > MAX_GAIN:
        raise InvalidArgument(
            f"{name} must be <= {MAX_GAIN:g} in magnitude (larger gains overflow "
            f"the torque), got {float(np.abs(a).max()):.3g}",
            argument=name,
        )
    if a.ndim == 2:
        scale = max(1.0, float(np.abs(a).max()))
        if np.abs(a - a.T).max() > 1e-12 * scale:
            raise InvalidArgument(
                f"{name} must be a symmetric (n, n) matrix; |{name} - {name}^T| = "
                f"{np.abs(a - a.T).max():.3e}",
                argument=name,
            )
        lam = float(np.linalg.eigvalsh(a).min())
        if lam < -1e-12 * scale:
            raise InvalidArgument(
                f"{name} must be positive semidefinite (gains >= 0); its smallest "
                f"eigenvalue is {lam:.4g}",
                argument=name,
            )
    elif (a < 0).any():
        bad = float(a.min())
        raise InvalidArgument(
            f"{name} must be >= 0 (scalar or per joint), got {bad:g}", argument=name
        )
    if a.ndim == 0:
        if n is None:
            return float(a)
        a = np.full(n, float(a))
    a.setflags(write=False)
    return a


def as_tau_limit(limit: Any, model: Any, n: int | None, name: str) -> Array | None:
    """Resolve a torque limit: None/False, True (the model's ``tau_lim``) or values.

    Args:
        limit: None or False (no limit), True or ``"model"`` (``model.tau_lim``),
            a scalar or an (n,) vector of positive limits [N·m or N]; ``inf``
            entries mean unlimited.
        model: the model whose ``tau_lim`` is used for True/``"model"``.
        n: joint count (None when unknown: then the limit fixes it).
        name: argument name for messages.

    Returns:
        An (n,) array of positive limits, or None.

    Raises:
        InvalidArgument: bad values, or True with a model that has no ``tau_lim``.
    """
    if limit is None or limit is False:
        return None
    if limit is True or (isinstance(limit, str) and limit == "model"):
        lim = getattr(model, "tau_lim", None)
        if lim is None:
            raise InvalidArgument(
                f"{name}=True needs a model with tau_lim; give an (n,) vector of "
                "limits instead",
                argument=name,
            )
        v = np.array(lim, dtype=np.float64)
    elif isinstance(limit, str):
        raise InvalidArgument(
            f"{name} must be None, True, 'model', a number or an (n,) vector, "
            f"got {limit!r}",
            argument=name,
        )
    else:
        v = np.array(
            as_array(limit, (None,) if np.ndim(limit) else (), name, finite=False)
        )
        if v.ndim == 0:
            if n is None:
                raise InvalidArgument(
                    f"{name}: a scalar limit needs a known joint count; give an "
                    "(n,) vector",
                    argument=name,
                )
            v = np.full(n, float(v))
    if n is not None and v.shape != (n,):
        raise InvalidArgument(
            f"{name} must be a number or a vector of length {n}, got shape {v.shape}",
            argument=name,
        )
    if np.isnan(v).any() or (v <= 0).any():
        raise InvalidArgument(
            f"{name} must be > 0 per joint (inf = unlimited), got {v}", argument=name
        )
    v.setflags(write=False)
    return v


class Controller(ABC):
    """Base class of joint-space tracking controllers.

    Subclasses implement :meth:`_compute` (no validation, no clipping: the hot
    path :func:`controllers.simulate` calls it directly after validating once).

    Attributes:
        n: joint count, or None for a model-free controller with scalar gains.
        model: the controller's dynamics model (may differ from the plant), or None.
        tau_limit: (n,) torque saturation [N·m or N] applied by :meth:`torque`
            (and by ``simulate``), or None.
    """

    n: int | None = None
    model: Any = None
    tau_limit: Array | None = None

    @abstractmethod
    def _compute(
        self, q: Array, qd: Array, q_ref: Array, qd_ref: Array, qdd_ref: Array
    ) -> Array:
        """Return the unsaturated torque (n,) for validated float64 inputs."""

    def _bind(self, n: int) -> None:
        """Check that the controller can drive an ``n``-joint plant.

        Raises:
            InvalidArgument: the controller's joint count differs from ``n``.
        """
        if self.n is not None and self.n != n:
            raise InvalidArgument(
                f"controller is for {self.n} joints but the plant has {n}",
                argument="controller",
            )

    def _fresh(self) -> Controller:
        """Return a controller sharing nothing mutable (own pinocchio Data).

        ``simulate`` uses it so that several simulations may run in threads.
        """
        return self

    def _damping(self, q: Array) -> Array | None:
        """Return ``-∂τ/∂q̇`` (n, n) at ``q`` (the controller's damping), or None.

        :func:`controllers.simulate` with ``integrator="implicit"`` integrates
        this part implicitly; None (the default for a user's controller) leaves
        only the plant's viscous friction implicit.
        """
        return None

    def _stiffness(self, q: Array) -> Array | None:
        """Return ``-∂τ/∂q`` (n, n) at ``q`` (the proportional part), or None.

        Used only to say which ``dt`` would be stable when a simulation diverges.
        """
        return None

    def torque(self, q: Any, qd: Any, q_ref: Any, qd_ref: Any, qdd_ref: Any) -> Array:
        """Return the joint torque (n,) [N·m or N] for the state and the reference.

        Args:
            q: measured joint positions (n,) [rad or m].
            qd: measured joint velocities (n,) [rad/s or m/s].
            q_ref: reference positions (n,).
            qd_ref: reference velocities (n,).
            qdd_ref: reference accelerations (n,) [rad/s² or m/s²].

        Returns:
            τ (n,), clipped to ``±tau_limit`` when the controller has one.

        Raises:
            InvalidArgument: an input of the wrong length or not finite, or a
                torque that is not finite.
        """
        n = self.n if self.n is not None else int(np.size(q))
        q = as_vector(q, n, "q")
        qd = as_vector(qd, n, "qd")
        q_ref = as_vector(q_ref, n, "q_ref")
        qd_ref = as_vector(qd_ref, n, "qd_ref")
        qdd_ref = as_vector(qdd_ref, n, "qdd_ref")
        tau = np.asarray(self._compute(q, qd, q_ref, qd_ref, qdd_ref), dtype=float)
        if tau.shape != (n,):
            tau = np.broadcast_to(tau, (n,)).copy()
        if not np.isfinite(tau).all():
            j = int(np.flatnonzero(~np.isfinite(tau))[0])
            raise InvalidArgument(
                f"{type(self).__name__}: the torque of joint {j + 1} (index {j}) is "
                f"not finite for this state; check the gains and the model",
                argument="controller",
                index=j,
            )
        if self.tau_limit is not None:
            np.clip(tau, -self.tau_limit, self.tau_limit, out=tau)
        return tau


def check_model(model: Any, name: str = "model") -> Any:
    """Check that ``model`` has the dynamics interface (``n``, D, C, g, ...).

    Raises:
        InvalidArgument: a missing attribute.
    """
    if isinstance(model, Robot):
        return model
    missing = [
        a
        for a in ("n", "mass_matrix", "coriolis", "gravity", "forward_dynamics")
        if not hasattr(model, a)
    ]
    if missing:
        raise InvalidArgument(
            f"{name} must be a robots.Robot or a DynamicsModel (n, mass_matrix, "
            f"coriolis, gravity, inverse_dynamics, forward_dynamics); "
            f"{type(model).__name__} lacks {', '.join(missing)}",
            argument=name,
        )
    return model


def gain_dim(*gains: float | Array) -> int | None:
    """Return the joint count fixed by vector/matrix gains (None for scalars).

    Raises:
        InvalidArgument: the gains disagree on the joint count.
    """
    dims = {g.shape[0] for g in gains if isinstance(g, np.ndarray)}
    if len(dims) > 1:
        raise InvalidArgument(
            f"kp and kd must have the same joint count, got {sorted(dims)}",
            argument="kd",
        )
    return dims.pop() if dims else None


class GainController(Controller):
    """A controller with a proportional and a derivative gain (``kp``, ``kd``).

    The gains are kept in one form for the hot loop: scalars or (n,) vectors act
    elementwise; if either is an (n, n) matrix both are stored as matrices.
    """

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
            dim = n if n is not None else gain_dim(self._kp, self._kd)
            # One form for the hot loop: both as (n, n) matrices.
            self._kp = as_gain_matrix(self._kp, dim)
            self._kd = as_gain_matrix(self._kd, dim)

    @property
    def kp(self) -> float | Array:
        """Proportional gain (scalar, (n,) or (n, n)) [N·m/rad]."""
        return self._kp

    @property
    def kd(self) -> float | Array:
        """Derivative gain (scalar, (n,) or (n, n)) [N·m·s/rad]."""
        return self._kd

    def _damping(self, q: Array) -> Array | None:
        return as_gain_matrix(self._kd, self.n if self.n is not None else q.shape[0])

    def _stiffness(self, q: Array) -> Array | None:
        return as_gain_matrix(self._kp, self.n if self.n is not None else q.shape[0])

    def _pd(self, e: Array, ed: Array) -> Array:
        if self._matrix:
            return self._kp @ e + self._kd @ ed
        v = self._kp * e
        v += self._kd * ed
        return v


def as_gain_matrix(k: float | Array, n: int | None) -> Array:
    """Return a gain (scalar, (n,) or (n, n)) as a read-only (n, n) matrix."""
    if isinstance(k, np.ndarray) and k.ndim == 2:
        return k
    assert n is not None  # a matrix gain fixes n
    m = np.diag(np.broadcast_to(np.asarray(k, dtype=float), (n,))).astype(float)
    m.setflags(write=False)
    return m


class ModelController(GainController):
    """Base of the controllers that evaluate a dynamics model (PD + g, CT).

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

    def _mass_matrix(self, q: Array) -> Array:
        """The controller model's D(q) (n, n), on its own pinocchio Data."""
        if self._is_robot:
            M = pin.crba(self._pm, self._pdata, q)
            return np.triu(M) + np.triu(M, 1).T
        return np.asarray(self.model.mass_matrix(q), dtype=float)

    def _fresh(self) -> Any:
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        new._setup()
        return new

    def __getstate__(self) -> dict[str, Any]:
        """Pickle state without the pinocchio Data (rebuilt on unpickling)."""
        return {k: v for k, v in self.__dict__.items() if k not in ("_pm", "_pdata")}

    def __repr__(self) -> str:
        model = getattr(self.model, "name", type(self.model).__name__)
        gains = f"kp={self._kp!r}, kd={self._kd!r}"
        return f"{type(self).__name__}(model={model!r}, {gains})"

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore from :meth:`__getstate__` with a fresh pinocchio Data."""
        self.__dict__.update(state)
        self._setup()
