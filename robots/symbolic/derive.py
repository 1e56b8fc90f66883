"""Symbolic dynamics of a Denavit–Hartenberg chain: :func:`derive`.

See :mod:`robots.symbolic` for the formulas (Spong et al., §7.4).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import sympy as sp

from ..christoffel import christoffel_from_derivatives
from ..dh import as_links
from ..errors import InvalidArgument, InvalidDHTable
from ..robot import Robot
from ..validation import as_transform, as_vector
from .equations import (
    EquationsOfMotion,
    _finish,
    _simplify_matrix,
    _state_symbols,
    _tidy,
)
from .ring import TrigRing, _is_short, _snap

if TYPE_CHECKING:
    from ..dh import DHLink

#: Above this many joints :func:`derive` skips trigonometric simplification by
#: default (it grows quickly with n; the numbers do not need it).
SIMPLIFY_MAX_DOF = 3


def derive(
    links_or_robot: Any,
    *,
    gravity: Any = None,
    convention: str | None = None,
    base: Any = None,
    simplify: bool | None = None,
) -> EquationsOfMotion:
    r"""Derive the Euler–Lagrange equations of a DH chain symbolically.

    The derivation runs in exact rational arithmetic on polynomials in
    ``cos q_i, sin q_i`` (revolute) and ``q_i`` (prismatic), reduced with
    ``sin² + cos² = 1``, so it stays fast for six joints. Numbers of the table
    become exact rationals (short ones such as 1/12 or 9.81 = 981/100 exactly;
    others at their float value); cosines and sines of twists within 1e-12 of 0 or
    ±1 are snapped to them. The joint variables are ``q1..qn`` (θ_i = q_i + offset
    + θ for revolute, d_i = q_i + offset + d for prismatic joints, see
    :mod:`robots.dh`).

    Args:
        links_or_robot: a sequence of :class:`~robots.dh.DHLink`, or a
            :class:`~robots.Robot` built from a DH table (its gravity, base pose and
            convention are used unless overridden).
        gravity: (3,) gravity vector in the world frame [m/s²]; default the robot's,
            or ``(0, 0, -9.81)`` for a bare table.
        convention: ``"standard"`` (Spong) or ``"modified"`` (Craig); default the
            robot's, or standard.
        base: 4x4 pose of DH frame 0 in the world frame (default the robot's, or I).
        simplify: trigonometric simplification of the printed forms (sums of
            angles); default True for n <= 3 joints whose table numbers are all
            short decimals or simple fractions (simplifying expressions with
            arbitrary binary fractions is slow and gains nothing). The numbers are
            the same either way.

    Returns:
        The :class:`EquationsOfMotion` (D includes the reflected motor inertias).

    Raises:
        InvalidArgument: a Robot without a DH table (URDF robot), a bad convention,
            gravity or base.
        InvalidDHTable: an element that is not a DHLink, or an empty table.
    """
    rows, convention, gravity, base = _table(links_or_robot, convention, gravity, base)
    gv = as_vector(gravity, 3, "gravity")
    T_base = np.eye(4) if base is None else as_transform(base, "base")
    n = len(rows)
    if simplify is None:
        simplify = n <= SIMPLIFY_MAX_DOF and _all_short(rows, gv)
    ring = TrigRing([L.is_revolute for L in rows])
    D, V = _chain_energy(ring, rows, convention, gv, T_base)
    # Christoffel symbols and g in the ring (exact, canonical), then to sympy.
    dD = [
        [[ring.diff(D[a][b], i) for b in range(n)] for a in range(n)] for i in range(n)
    ]
    half = ring.R(sp.Rational(1, 2))
    c = [
        [[ring.expr(e) for e in row] for row in plane]
        for plane in christoffel_from_derivatives(dD, half)
    ]
    g = [ring.expr(ring.diff(V, k)) for k in range(n)]
    Dm = sp.Matrix(n, n, lambda a, b: ring.expr(D[a][b]))
    Ve = ring.expr(V)
    if simplify:
        Dm = _simplify_matrix(Dm)
        Ve = _tidy(Ve)
        g = [_tidy(e) for e in g]
        c = [[[_tidy(e) for e in row] for row in plane] for plane in c]
    qs = ring.qs
    qds, qdds = _state_symbols(qs, None, None)
    return _finish(Dm, Ve, qs, qds, qdds, c, sp.Matrix(g))


def _table(
    links_or_robot: Any, convention: str | None, gravity: Any, base: Any
) -> tuple[list[DHLink], str, Any, Any]:
    """Return the DH rows, convention, gravity and base, defaults filled in."""
    if isinstance(links_or_robot, Robot):
        robot = links_or_robot
        if robot.links is None:
            raise InvalidArgument(
                "links_or_robot must be a DH table or a Robot built by from_dh; "
                f"{robot.name!r} has no DH table (convention {robot.convention!r})",
                argument="links_or_robot",
            )
        rows = list(robot.links)
        convention = robot.convention if convention is None else convention
        gravity = robot.gravity_vector if gravity is None else gravity
        base = robot.base if base is None else base
    else:
        try:
            rows = as_links(links_or_robot)
        except InvalidDHTable as err:
            raise InvalidDHTable(
                "links_or_robot must be a sequence of DHLink or a DH Robot: "
                + str(err),
                argument="links_or_robot",
            ) from err
        convention = "standard" if convention is None else convention
        gravity = (0.0, 0.0, -9.81) if gravity is None else gravity
    if convention not in ("standard", "modified"):
        raise InvalidArgument(
            f"convention must be 'standard' or 'modified', got {convention!r}",
            argument="convention",
        )
    return rows, convention, gravity, base


def _all_short(rows: list[DHLink], gv: Any) -> bool:
    """True when every number of the table is a short decimal or simple fraction."""
    return all(
        _is_short(float(v))
        for L in rows
        for v in (
            L.a,
            L.d,
            L.mass,
            L.motor_inertia * L.gear_ratio**2,
            *L.com,
            *np.ravel(L.inertia),
            *gv,
            *(
                f(x)
                for x in (L.alpha, L.theta + L.offset)
                for f in (math.cos, math.sin)
            ),
        )
    )


def _chain_energy(
    ring: TrigRing, rows: list[DHLink], convention: str, gv: Any, T_base: Any
) -> tuple[list[list[Any]], Any]:
    """Return D (n x n, ring elements) and V (ring element) of the DH chain."""
    n = len(rows)
    K = ring.const
    zero = ring.R.zero
    gvec = [K(v) for v in gv]
    T = [[K(_snap(v)) for v in row] for row in T_base]
    axes: list[tuple[list[Any], list[Any], bool]] = []  # (z, origin, revolute)
    D = [[zero] * n for _ in range(n)]
    V = zero
    for i, L in enumerate(rows):
        A = ring.dh(L, i, convention)
        if convention == "standard":
            axes.append(_axis(T, L.is_revolute))
            T = ring.matmul(T, A)
        else:
            T = ring.matmul(T, A)
            axes.append(_axis(T, L.is_revolute))
        Rm = [row[:3] for row in T[:3]]
        com = [K(v) for v in L.com]
        p_c = [
            ring.reduce(T[r][3] + sum((Rm[r][k] * com[k] for k in range(3)), zero))
            for r in range(3)
        ]
        Jv, Jw = _com_jacobian(ring, axes, p_c)
        if L.mass != 0.0:
            m = K(L.mass)
            _add_gram(ring, D, Jv, Jv, m)
            V -= m * sum((gvec[r] * p_c[r] for r in range(3)), zero)
        if np.any(L.inertia != 0.0):
            Ic = [[K(v) for v in row] for row in L.inertia]
            RT = [[Rm[c][r] for c in range(3)] for r in range(3)]
            Iw = ring.matmul(ring.matmul(Rm, Ic), RT)
            IJ = [  # Iw @ Jw[:, b]
                [
                    ring.reduce(sum((Iw[r][k] * Jw[b][k] for k in range(3)), zero))
                    for r in range(3)
                ]
                for b in range(i + 1)
            ]
            _add_gram(ring, D, Jw, IJ, ring.R.one)
        D[i][i] += K(L.motor_inertia * L.gear_ratio**2)
    for a in range(n):
        for b in range(a):
            D[a][b] = D[b][a]
    return D, ring.reduce(V)


def _axis(T: list[list[Any]], revolute: bool) -> tuple[list[Any], list[Any], bool]:
    return [T[r][2] for r in range(3)], [T[r][3] for r in range(3)], revolute


def _com_jacobian(
    ring: TrigRing, axes: list[tuple[list[Any], list[Any], bool]], p_c: list[Any]
) -> tuple[list[list[Any]], list[list[Any]]]:
    """Return the columns of J_vc and J_ω of a COM at ``p_c`` (joints so far)."""
    zero = ring.R.zero
    Jv: list[list[Any]] = []
    Jw: list[list[Any]] = []
    for z, oj, rev in axes:
        if rev:
            w = [p_c[r] - oj[r] for r in range(3)]
            Jv.append(
                [
                    ring.mul(z[1], w[2]) - ring.mul(z[2], w[1]),
                    ring.mul(z[2], w[0]) - ring.mul(z[0], w[2]),
                    ring.mul(z[0], w[1]) - ring.mul(z[1], w[0]),
                ]
            )
            Jw.append(z)
        else:
            Jv.append(z)
            Jw.append([zero, zero, zero])
    return Jv, Jw


def _add_gram(
    ring: TrigRing,
    D: list[list[Any]],
    A: list[list[Any]],
    B: list[list[Any]],
    scale: Any,
) -> None:
    """Add ``scale · A[a] · B[b]`` to the upper triangle of D (columns a, b)."""
    zero = ring.R.zero
    k = len(A)
    for a in range(k):
        for b in range(a, k):
            D[a][b] += scale * ring.reduce(
                sum((A[a][r] * B[b][r] for r in range(3)), zero)
            )
