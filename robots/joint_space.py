"""Joint-space helpers shared by :class:`~robots.Robot` and the Lagrangian models.

Limits are ``qlim`` arrays of shape (n, 2), ``[min, max]`` per joint [rad or m],
±inf where a joint is unlimited.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .validation import as_vector

Array = NDArray[np.float64]


class JointSpace:
    """Limit queries and sampling for a class with ``n``, ``qlim``, ``joint_types``."""

    n: int
    qlim: Array
    joint_types: tuple[str, ...]

    def within_limits(self, q: Any, tol: float = 0.0) -> bool:
        """Return True when ``q`` is inside ``qlim`` (widened by ``tol``)."""
        return within_limits(self.qlim, as_vector(q, self.n, "q"), tol)

    def sampling_bounds(self) -> tuple[Array, Array]:
        """Return finite (lo, hi) bounds: qlim, or ±π / ±1 m where unlimited."""
        return sampling_bounds(self.qlim, self.joint_types)

    def random_q(self, rng: np.random.Generator | int | None = None) -> Array:
        """Return a uniformly random configuration within :meth:`sampling_bounds`."""
        return random_q(self.qlim, self.joint_types, rng)


def within_limits(qlim: Array, q: Array, tol: float = 0.0) -> bool:
    """Return True when every ``q[i]`` is inside ``qlim[i]`` widened by ``tol``."""
    return bool(np.all(q >= qlim[:, 0] - tol) and np.all(q <= qlim[:, 1] + tol))


def sampling_bounds(qlim: Array, joint_types: Sequence[str]) -> tuple[Array, Array]:
    """Return finite (lo, hi) bounds: qlim, or ±π (revolute) / ±1 m where unlimited."""
    default = np.array([math.pi if t == "revolute" else 1.0 for t in joint_types])
    lo = np.where(np.isfinite(qlim[:, 0]), qlim[:, 0], -default)
    hi = np.where(np.isfinite(qlim[:, 1]), qlim[:, 1], default)
    return lo, hi


def random_q(
    qlim: Array, joint_types: Sequence[str], rng: np.random.Generator | int | None
) -> Array:
    """Return a configuration uniform within :func:`sampling_bounds`."""
    lo, hi = sampling_bounds(qlim, joint_types)
    return np.random.default_rng(rng).uniform(lo, hi)
