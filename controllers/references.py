"""Simple joint references for tuning controllers without a planner.

Anything with ``duration`` and ``sample(t)`` is a reference for
:func:`controllers.simulate`; :class:`Quintic` is the smallest useful one.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.validation import as_array, as_scalar

Array = NDArray[np.float64]


class Quintic:
    r"""Rest-to-rest quintic joint motion ``q0 → q1`` in ``duration`` seconds.

    ``q(t) = q0 + (10 s³ − 15 s⁴ + 6 s⁵)(q1 − q0)`` with ``s = t / duration``:
    zero velocity and acceleration at both ends; outside ``[0, duration]`` the
    motion holds its end state. ``Quintic(q, q, T)`` is a set-point held for T.

    Args:
        q0: (n,) start configuration [rad or m].
        q1: (n,) goal configuration [rad or m].
        duration: motion time [s] (> 0).

    Raises:
        InvalidArgument: non-finite or mismatched q0/q1, duration <= 0.
    """

    def __init__(self, q0: Any, q1: Any, duration: float) -> None:
        self.q0 = as_array(q0, (None,), "q0").copy()
        q1v = as_array(q1, (None,), "q1")
        if q1v.shape != self.q0.shape:
            raise InvalidArgument(
                f"q1 must have the length of q0 ({self.q0.size}), got {q1v.size}",
                argument="q1",
            )
        self.d = q1v - self.q0
        self.duration = as_scalar(duration, "duration", positive=True)

    def sample(self, t: Any) -> tuple[Array, Array, Array]:
        """Return ``(q, q̇, q̈)``: (n,) each for scalar t [s], (m, n) for (m,) t."""
        T = self.duration
        s = np.clip(np.asarray(t, dtype=float) / T, 0.0, 1.0)[..., None]
        p = 10 * s**3 - 15 * s**4 + 6 * s**5
        v = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
        a = (60 * s - 180 * s**2 + 120 * s**3) / T**2
        return self.q0 + p * self.d, v * self.d, a * self.d
