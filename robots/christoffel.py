r"""The Christoffel symbols of the first kind from the derivatives of D(q).

.. math::
    c_{ijk} = \tfrac12\Big(\frac{\partial d_{kj}}{\partial q_i}
              + \frac{\partial d_{ki}}{\partial q_j}
              - \frac{\partial d_{ij}}{\partial q_k}\Big),\qquad
    C_{kj} = \sum_i c_{ijk}\,\dot q_i

(Spong, Hutchinson & Vidyasagar, *Robot Modeling and Control*, §7.1), so that
``Ḋ − 2C`` is skew-symmetric. This is the one place the formula is written: the
symbolic derivations (:mod:`robots.symbolic`, on sympy expressions or on exact
trigonometric polynomials) call it; :class:`~robots.Robot` evaluates the same
symbols from pinocchio's Coriolis matrix instead (``c_ijk = C(q, e_i)[k, j]``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


def christoffel_from_derivatives(
    dD: Sequence[Sequence[Sequence[Any]]], half: Any
) -> list[list[list[Any]]]:
    """Return the Christoffel symbols ``c[i][j][k]`` from ``dD[i][a][b] = ∂d_ab/∂q_i``.

    The element type is the caller's (sympy expressions, ring polynomials or
    floats): only ``+``, ``-`` and ``*`` are used.

    Args:
        dD: (n, n, n) nested sequences, ``dD[i][a][b]`` the derivative of D's
            entry ``(a, b)`` with respect to ``q_i``.
        half: the element ``1/2`` in the caller's number type.

    Returns:
        (n, n, n) nested lists; ``c[i][j][k] == c[j][i][k]`` (computed once).
    """
    n = len(dD)
    c: list[list[list[Any]]] = [[[None] * n for _ in range(n)] for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            for k in range(n):
                e = half * (dD[i][k][j] + dD[j][k][i] - dD[k][i][j])
                c[i][j][k] = c[j][i][k] = e
    return c
