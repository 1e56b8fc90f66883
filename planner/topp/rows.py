r"""Row reductions of short (m, k) arrays: :func:`row_max` and :func:`row_min`.

The stages and checks reduce (N, k) arrays with k ≤ 30 (joints, rows of a
stage, fractions of an interval) over their last axis. numpy reduces a short
contiguous row one element at a time per row; on a column-major copy it
combines whole columns instead, which on (323, 12) arrays is 4-8 times faster
even with the copy. Max and min are exact, so the values (NaN propagation
included) are those of ``a.max(axis=1)`` / ``a.min(axis=1)``; the plain
reference is that call (``tests/planner/test_topp_rows.py`` checks the two agree).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def _row_reduce(a: Array, op: np.ufunc, initial: float | None) -> Array:
    if initial is None:
        return op.reduce(np.asfortranarray(a), axis=1)
    if a.shape[1] == 0:
        return np.full(a.shape[0], initial)
    return op(op.reduce(np.asfortranarray(a), axis=1), initial)


def row_max(a: Array, initial: float | None = None) -> Array:
    """``a.max(axis=1)`` (with ``initial`` when given) of a 2-D array, (m,)."""
    return _row_reduce(a, np.maximum, initial)


def row_min(a: Array, initial: float | None = None) -> Array:
    """``a.min(axis=1)`` (with ``initial`` when given) of a 2-D array, (m,)."""
    return _row_reduce(a, np.minimum, initial)
