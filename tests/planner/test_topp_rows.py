"""planner.topp.rows: the column-major row reductions equal numpy's own.

Oracle: ``a.max(axis=1)`` / ``a.min(axis=1)`` (with ``initial``) on the same
arrays — C- and F-ordered, strided views, ±inf, NaN and empty shapes. Max and
min are exact, so the comparison is bitwise (NaN in the same places).
"""

from __future__ import annotations

import numpy as np
import pytest

from planner.topp.rows import row_max, row_min

FUNCS = [(row_max, np.max), (row_min, np.min)]


def _arrays():
    rng = np.random.default_rng(7)
    for m, k in [(1, 1), (5, 3), (323, 12), (969, 6), (40, 30)]:
        a = rng.normal(size=(m, k))
        a[rng.random((m, k)) < 0.1] = np.inf
        a[rng.random((m, k)) < 0.1] = -np.inf
        yield a
        yield np.asfortranarray(a)
        yield a[::2, ::-1]  # a strided view
        b = a.copy()
        b[rng.random((m, k)) < 0.05] = np.nan
        yield b


@pytest.mark.parametrize(("ours", "ref"), FUNCS)
def test_row_reductions_equal_numpy_bitwise(ours, ref) -> None:
    for a in _arrays():
        np.testing.assert_array_equal(ours(a), ref(a, axis=1))
        for initial in (0.0, -np.inf, np.inf, 0.5):
            np.testing.assert_array_equal(
                ours(a, initial), ref(a, axis=1, initial=initial)
            )


@pytest.mark.parametrize(("ours", "ref"), FUNCS)
def test_row_reductions_of_empty_shapes(ours, ref) -> None:
    z = np.zeros((4, 0))
    np.testing.assert_array_equal(ours(z, 1.5), ref(z, axis=1, initial=1.5))
    assert ours(np.zeros((0, 3))).shape == (0,)
    with pytest.raises(ValueError):
        ours(z)  # no initial value for an empty row, as numpy
