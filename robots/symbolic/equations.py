r"""The equations-of-motion result and :func:`lagrangian`: D(q), V(q) -> D, c, C, g.

The Christoffel symbols come from
:func:`robots.christoffel.christoffel_from_derivatives`; see :mod:`robots.symbolic`
for the formulas.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import sympy as sp

from ..christoffel import christoffel_from_derivatives
from ..errors import InvalidArgument


# --------------------------------------------------------------------------- result
@dataclass(frozen=True)
class EquationsOfMotion:
    r"""Euler–Lagrange equations ``D(q) q̈ + C(q, q̇) q̇ + g(q) = τ`` in sympy.

    Attributes:
        n: number of generalized coordinates.
        q, qd, qdd: tuples of the n coordinate, velocity and acceleration symbols
            (``q1..qn``, ``qd1..qdn``, ``qdd1..qddn`` unless given).
        D: ``(n, n)`` sympy Matrix, the inertia matrix D(q) [kg·m² / kg].
        christoffel: ``(n, n, n)`` sympy Array, ``christoffel[i, j, k] = c_ijk(q)``.
        C: ``(n, n)`` Matrix C(q, q̇) with ``C_kj = Σ_i c_ijk q̇_i``.
        g: ``(n, 1)`` Matrix, the gravity vector ``∂V/∂q`` [N·m or N].
        tau: ``(n, 1)`` Matrix ``D q̈ + C q̇ + g``.
        V: potential energy V(q) [J].
        K: kinetic energy ``½ q̇ᵀ D q̇`` [J].
        params: the free symbols other than q, q̇, q̈ (model parameters), sorted by name.
    """

    n: int
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    qdd: tuple[sp.Symbol, ...]
    D: sp.Matrix
    christoffel: sp.Array
    C: sp.Matrix
    g: sp.Matrix
    tau: sp.Matrix
    V: sp.Expr
    K: sp.Expr
    params: tuple[sp.Symbol, ...]

    def c(self, i: int, j: int, k: int) -> sp.Expr:
        """Return the Christoffel symbol ``c_ijk`` with 1-based indices as in Spong."""
        return self.christoffel[i - 1, j - 1, k - 1]

    def symbol_names(self) -> dict[sp.Symbol, str]:
        r"""Return LaTeX names: ``\dot{q}_{1}`` for rates, ``l_{c1}`` for ``lc1``."""
        names: dict[sp.Symbol, str] = {}
        for group, fmt in (
            (self.q, "{}_{{{}}}"),
            (self.qd, r"\dot{{{}}}_{{{}}}"),
            (self.qdd, r"\ddot{{{}}}_{{{}}}"),
        ):
            for s, base in zip(group, self.q, strict=True):
                m = re.fullmatch(r"([A-Za-z]+?)_?(\d+)", base.name)
                if m:
                    names[s] = fmt.format(m.group(1), m.group(2))
        for p in self.params:
            m = re.fullmatch(r"lc_?(\d+)", p.name)
            if m:
                names[p] = f"l_{{c{m.group(1)}}}"
        return names

    def latex(self, *, christoffel: bool = True) -> str:
        """Return LaTeX for D(q), the nonzero Christoffel symbols, C(q, q̇) and g(q).

        Args:
            christoffel: also list the nonzero ``c_ijk`` (one per line).

        Returns:
            A multi-line string of ``align``-ready equations.
        """
        names = self.symbol_names()

        def tex(e: Any) -> str:
            return sp.latex(e, symbol_names=names)

        lines = [rf"D(q) = {tex(self.D)}"]
        if christoffel:
            n = self.n
            for i in range(n):
                for j in range(i, n):
                    for k in range(n):
                        e = self.christoffel[i, j, k]
                        if e != 0:
                            pair = "" if i == j else f" = c_{{{j + 1}{i + 1}{k + 1}}}"
                            lines.append(
                                rf"c_{{{i + 1}{j + 1}{k + 1}}}{pair} = {tex(e)}"
                            )
        lines.append(rf"C(q, \dot{{q}}) = {tex(self.C)}")
        lines.append(rf"g(q) = {tex(self.g)}")
        return "\n".join(lines)

    def subs(self, values: Mapping[Any, float]) -> EquationsOfMotion:
        """Return the equations with parameters replaced by numbers.

        Args:
            values: parameter symbol (or its name) -> value.

        Raises:
            InvalidArgument: a key that is not one of :attr:`params`.
        """
        rep = _param_map(self.params, values)

        def s(e: Any) -> Any:
            return e.xreplace(rep)

        return EquationsOfMotion(
            n=self.n,
            q=self.q,
            qd=self.qd,
            qdd=self.qdd,
            D=s(self.D),
            christoffel=sp.Array([s(e) for e in self.christoffel]).reshape(
                *self.christoffel.shape
            ),
            C=s(self.C),
            g=s(self.g),
            tau=s(self.tau),
            V=s(self.V),
            K=s(self.K),
            params=tuple(p for p in self.params if p not in rep),
        )


def _param_map(params: Sequence[sp.Symbol], values: Mapping[Any, Any]) -> dict:
    by_name = {p.name: p for p in params}
    rep = {}
    for key, val in values.items():
        name = key.name if isinstance(key, sp.Symbol) else str(key)
        if name not in by_name:
            raise InvalidArgument(
                f"params has unknown parameter {name!r}; the parameters are "
                f"{sorted(by_name)}",
                argument="params",
            )
        rep[by_name[name]] = val
    return rep


# ------------------------------------------------------------------ simplification
def _tidy(e: sp.Expr) -> sp.Expr:
    """Trigonometric simplification (sums of angles), skipped for numbers."""
    if e.is_number:
        return e
    return sp.trigsimp(e)


def _simplify_matrix(M: sp.Matrix) -> sp.Matrix:
    return M.applyfunc(_tidy)


# --------------------------------------------------------------------- lagrangian
def _as_symbols(q: Any, name: str) -> tuple[sp.Symbol, ...]:
    if isinstance(q, (sp.Symbol, str)):
        q = [q]
    try:
        seq = list(q)
    except TypeError as err:
        raise InvalidArgument(
            f"{name} must be a sequence of sympy Symbols, got {type(q).__name__}",
            argument=name,
        ) from err
    out = []
    for s in seq:
        if isinstance(s, str):
            s = sp.Symbol(s, real=True)
        if not isinstance(s, sp.Symbol):
            raise InvalidArgument(
                f"{name} must be a sequence of sympy Symbols, got an element "
                f"{s!r} of type {type(s).__name__}",
                argument=name,
            )
        out.append(s)
    if not out:
        raise InvalidArgument(f"{name} must contain at least one symbol", argument=name)
    if len(set(out)) != len(out):
        raise InvalidArgument(
            f"{name} must be distinct symbols, got {out}", argument=name
        )
    return tuple(out)


def _state_symbols(
    q: tuple[sp.Symbol, ...], qd: Any, qdd: Any
) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    n = len(q)
    if qd is None:
        qd = tuple(sp.Symbol(f"qd{i + 1}", real=True) for i in range(n))
    else:
        qd = _as_symbols(qd, "qd")
    if qdd is None:
        qdd = tuple(sp.Symbol(f"qdd{i + 1}", real=True) for i in range(n))
    else:
        qdd = _as_symbols(qdd, "qdd")
    if len(qd) != n or len(qdd) != n:
        raise InvalidArgument(
            f"qd and qdd must have {n} symbols each (one per coordinate), got "
            f"{len(qd)} and {len(qdd)}",
            argument="qd",
        )
    if set(qd) & set(q) or set(qdd) & (set(q) | set(qd)):
        raise InvalidArgument(
            "qd and qdd symbols must differ from q and from each other",
            argument="qd",
        )
    return qd, qdd


def lagrangian(
    D: Any,
    V: Any,
    q: Any,
    *,
    qd: Any = None,
    qdd: Any = None,
    simplify: bool = True,
) -> EquationsOfMotion:
    r"""Return the Euler–Lagrange equations of ``L = ½ q̇ᵀ D(q) q̇ − V(q)``.

    Args:
        D: ``(n, n)`` symmetric inertia matrix as a sympy Matrix (or nested list of
            expressions) in the symbols ``q`` and any parameters.
        V: potential energy V(q) [J], a sympy expression.
        q: the n generalized-coordinate symbols (or their names).
        qd: optional velocity symbols (default ``qd1..qdn``).
        qdd: optional acceleration symbols (default ``qdd1..qddn``).
        simplify: tidy D, the Christoffel symbols and g trigonometrically
            (cheap for the small systems this is meant for).

    Returns:
        The :class:`EquationsOfMotion`.

    Raises:
        InvalidArgument: q not distinct symbols; D not n×n or not symmetric; V not a
            scalar expression; D or V depending on the velocity symbols.
    """
    qs = _as_symbols(q, "q")
    n = len(qs)
    try:
        Dm = sp.Matrix(D)
    except (TypeError, ValueError, sp.SympifyError) as err:
        raise InvalidArgument(
            f"D must be an {n}x{n} matrix of sympy expressions, got {type(D).__name__}",
            argument="D",
        ) from err
    if Dm.shape != (n, n):
        raise InvalidArgument(
            f"D must be an {n}x{n} matrix (n = len(q) = {n}), got shape {Dm.shape}",
            argument="D",
        )
    if any(sp.expand(Dm[i, j] - Dm[j, i]) != 0 for i in range(n) for j in range(i)):
        raise InvalidArgument(
            "D must be symmetric (d_ij == d_ji), got\n" + sp.pretty(Dm), argument="D"
        )
    if isinstance(V, (list, tuple, sp.MatrixBase)):
        raise InvalidArgument(
            f"V must be a scalar expression, got {type(V).__name__}", argument="V"
        )
    try:
        Ve = sp.sympify(V)
    except sp.SympifyError as err:
        raise InvalidArgument(
            f"V must be a scalar sympy expression, got {V!r}", argument="V"
        ) from err
    if not isinstance(Ve, sp.Expr):
        raise InvalidArgument(
            f"V must be a scalar sympy expression, got {type(Ve).__name__}",
            argument="V",
        )
    qds, qdds = _state_symbols(qs, qd, qdd)
    state_rates = set(qds) | set(qdds)
    if (Dm.free_symbols | Ve.free_symbols) & state_rates:
        raise InvalidArgument(
            "D and V must depend on q and parameters only, not on qd or qdd",
            argument="D",
        )
    if simplify:
        Dm = _simplify_matrix(Dm)
        Ve = _tidy(Ve)
    c, g = _christoffel_and_gravity(Dm, Ve, qs, simplify=simplify)
    return _finish(Dm, Ve, qs, qds, qdds, c, g)


def _christoffel_and_gravity(
    Dm: sp.Matrix, Ve: sp.Expr, qs: tuple[sp.Symbol, ...], *, simplify: bool
) -> tuple[list[list[list[sp.Expr]]], sp.Matrix]:
    """Return ``c[i][j][k]`` (of D, in q) and ``g = ∂V/∂q``, tidied if asked."""
    n = len(qs)
    dD = [Dm.diff(qs[i]).tolist() for i in range(n)]  # dD[i][a][b] = ∂d_ab/∂q_i
    c = christoffel_from_derivatives(dD, sp.Rational(1, 2))
    if simplify:
        c = [[[_tidy(e) for e in row] for row in plane] for plane in c]
    g = sp.Matrix([Ve.diff(s) for s in qs])
    if simplify:
        g = _simplify_matrix(g)
    return c, g


def _finish(
    Dm: sp.Matrix,
    Ve: sp.Expr,
    qs: tuple[sp.Symbol, ...],
    qds: tuple[sp.Symbol, ...],
    qdds: tuple[sp.Symbol, ...],
    c: list[list[list[sp.Expr]]],
    g: sp.Matrix,
) -> EquationsOfMotion:
    n = len(qs)
    C = sp.Matrix(n, n, lambda k, j: sum(c[i][j][k] * qds[i] for i in range(n)))
    qd_v = sp.Matrix(qds)
    tau = Dm * sp.Matrix(qdds) + C * qd_v + g
    K = sp.Rational(1, 2) * (qd_v.T * Dm * qd_v)[0, 0]
    params = tuple(
        sorted((Dm.free_symbols | Ve.free_symbols) - set(qs), key=lambda s: s.name)
    )
    return EquationsOfMotion(
        n=n,
        q=qs,
        qd=qds,
        qdd=qdds,
        D=Dm,
        christoffel=sp.Array(c),
        C=C,
        g=g,
        tau=tau,
        V=Ve,
        K=K,
        params=params,
    )


def bodies_energy(
    q: Sequence[sp.Symbol],
    bodies: Sequence[tuple[Any, Sequence[Any], Any, Sequence[Any]]],
    gravity: Sequence[Any],
) -> tuple[sp.Matrix, sp.Expr]:
    r"""Return ``(D, V)`` of rigid bodies given by their COM positions in q.

    For body ``(m, p_c, I, J_ω)``: translational velocity ``v = (∂p_c/∂q) q̇``,
    angular velocity ``ω = J_ω q̇`` (a scalar about the plane normal for planar
    mechanisms, or a 3-vector per column as a ``(3, n)`` nested sequence), so

    .. math::
        D = \sum m\, J_v^T J_v + J_\omega^T I J_\omega, \qquad
        V = -\sum m\, g^T p_c .

    Args:
        q: the n coordinate symbols.
        bodies: ``(mass, com_position (2 or 3 expressions), inertia (scalar about
            the normal, or 3x3 in the base frame), J_ω (n coefficients, or 3 rows
            of n))``.
        gravity: gravity vector of the same length as the positions [m/s²].

    Returns:
        D (n, n) sympy Matrix and V (scalar expression).
    """
    qv = sp.Matrix(list(q))
    n = len(qv)
    D = sp.zeros(n, n)
    V = sp.Integer(0)
    gv = sp.Matrix(list(gravity))
    for m, p_c, inertia, Jw in bodies:
        p = sp.Matrix(list(p_c))
        if p.shape[0] != gv.shape[0]:
            raise InvalidArgument(
                f"bodies: a COM position has {p.shape[0]} components but gravity "
                f"has {gv.shape[0]}",
                argument="bodies",
            )
        Jv = p.jacobian(qv)
        Jw_m = sp.Matrix(Jw)
        if Jw_m.shape == (n, 1):
            Jw_m = Jw_m.T
        I_m = sp.Matrix(inertia) if not isinstance(inertia, sp.Expr) else inertia
        if isinstance(I_m, sp.MatrixBase):
            D += m * Jv.T * Jv + Jw_m.T * I_m * Jw_m
        else:
            D += m * Jv.T * Jv + I_m * Jw_m.T * Jw_m
        V += -m * (gv.T * p)[0, 0]
    return D.applyfunc(_tidy), _tidy(V)
