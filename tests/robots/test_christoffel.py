"""The one Christoffel formula (robots.christoffel) against Spong's 2R closed form."""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from robots.christoffel import christoffel_from_derivatives


def _two_r_dD(q2, m2=1.3, l1=0.7, lc2=0.4):
    # D = [[a + 2b cos q2, c + b cos q2], [c + b cos q2, c]] with b = m2 l1 lc2, so
    # dD/dq1 = 0 and dD/dq2 = -b sin q2 [[2, 1], [1, 0]]
    b = m2 * l1 * lc2
    s = math.sin(q2)
    return [np.zeros((2, 2)), -b * s * np.array([[2.0, 1.0], [1.0, 0.0]])], b * s


def test_two_r_symbols_match_spong_example_7_4():
    for q2 in (-2.0, 0.3, 1.1):
        dD, bs = _two_r_dD(q2)
        c = np.array(christoffel_from_derivatives(dD, 0.5))
        h = -bs  # Spong: h = -m2 l1 lc2 sin q2
        expected = np.zeros((2, 2, 2))
        expected[0, 1, 0] = expected[1, 0, 0] = h  # c_121 = c_211 = h
        expected[1, 1, 0] = h  # c_221 = h
        expected[0, 0, 1] = -h  # c_112 = -h
        np.testing.assert_allclose(c, expected, atol=1e-15)


def test_symbolic_elements_give_the_same_symbols():
    q2 = sp.Symbol("q2", real=True)
    b = sp.Symbol("b", positive=True)
    D = sp.Matrix(
        [[3 + 2 * b * sp.cos(q2), 1 + b * sp.cos(q2)], [1 + b * sp.cos(q2), 1]]
    )
    dD = [D.diff(sp.Symbol("q1", real=True)).tolist(), D.diff(q2).tolist()]
    c = christoffel_from_derivatives(dD, sp.Rational(1, 2))
    h = -b * sp.sin(q2)
    assert sp.simplify(c[0][1][0] - h) == 0 and sp.simplify(c[1][0][0] - h) == 0
    assert sp.simplify(c[1][1][0] - h) == 0 and sp.simplify(c[0][0][1] + h) == 0
    assert all(c[i][j][1] == 0 for i, j in ((0, 1), (1, 0), (1, 1)))
