"""Structural types other layers may rely on (``typing.Protocol``)."""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@runtime_checkable
class DynamicsModel(Protocol):
    """Anything with the dynamics interface of :class:`robots.Robot`.

    ``D(q) q̈ + C(q, q̇) q̇ + g(q) = τ``; all vectors (n,), matrices (n, n).
    """

    n: int

    def mass_matrix(self, q: Any) -> Array: ...  # noqa: D102

    def coriolis(self, q: Any, qd: Any) -> Array: ...  # noqa: D102

    def christoffel(self, q: Any) -> Array: ...  # noqa: D102

    def gravity(self, q: Any) -> Array: ...  # noqa: D102

    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any) -> Array: ...  # noqa: D102

    def forward_dynamics(self, q: Any, qd: Any, tau: Any) -> Array: ...  # noqa: D102
