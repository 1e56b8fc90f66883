r"""Symbolic Euler–Lagrange equations of motion (the only armtrack importer of sympy).

Two entry points return the same :class:`EquationsOfMotion`:

* :func:`derive` — from a Denavit–Hartenberg table (or a DH :class:`~robots.Robot`):
  forward kinematics by sympy DH products, centre-of-mass Jacobians ``J_vc_i`` and
  angular Jacobians ``J_ω_i`` (Spong, Hutchinson & Vidyasagar, *Robot Modeling and
  Control*, §7.4)

  .. math::
      D(q) = \sum_i m_i J_{vc_i}^T J_{vc_i} + J_{\omega_i}^T R_i I_i R_i^T J_{\omega_i}
             + \operatorname{diag}(J_{m,i} r_i^2),
      \qquad V(q) = -\sum_i m_i\, g^T p_{c_i}(q),

  where ``J_m r²`` is the reflected motor inertia, exactly as :class:`~robots.Robot`
  (pinocchio's armature) includes it;
* :func:`lagrangian` — from a given inertia matrix ``D(q)`` and potential ``V(q)``
  (for systems that are not serial DH chains: belt drives, closed linkages).

Both then form the Christoffel symbols of the first kind, the Coriolis matrix and
the gravity vector from their definitions,

.. math::
    c_{ijk} = \tfrac12\Big(\frac{\partial d_{kj}}{\partial q_i}
              + \frac{\partial d_{ki}}{\partial q_j}
              - \frac{\partial d_{ij}}{\partial q_k}\Big),\qquad
    C_{kj} = \sum_i c_{ijk}\,\dot q_i,\qquad
    g_k = \frac{\partial V}{\partial q_k},

and ``τ = D q̈ + C q̇ + g``. :func:`compile_dynamics` turns the result into plain
Python functions (``sympy.lambdify`` on the ``math`` module with common
sub-expression elimination) that :class:`~robots.lagrangian.LagrangianModel` calls
without any sympy at call time.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Any

import numpy as np
import sympy as sp

from .errors import InvalidArgument, InvalidDHTable

if TYPE_CHECKING:
    from .dh import DHLink
    from .lagrangian import LagrangianModel

__all__ = [
    "CompiledDynamics",
    "bodies_energy",
    "EquationsOfMotion",
    "compile_dynamics",
    "derive",
    "lagrangian",
]

#: Above this many joints :func:`derive` skips trigonometric simplification by
#: default (it grows quickly with n; the numbers do not need it).
SIMPLIFY_MAX_DOF = 3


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

    def numeric(
        self, params: Mapping[Any, float] | None = None, **kwargs: Any
    ) -> LagrangianModel:
        """Return a fast numeric :class:`~robots.lagrangian.LagrangianModel`.

        Args:
            params: values of every symbol in :attr:`params` (symbol or name -> value).
            **kwargs: passed to :class:`~robots.lagrangian.LagrangianModel`
                (``name``, ``gravity_vector``, limits...).
        """
        from .lagrangian import LagrangianModel

        return LagrangianModel.from_equations(self, params=params, **kwargs)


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
    return _assemble(Dm, Ve, qs, qds, qdds, simplify=simplify)


def _assemble(
    Dm: sp.Matrix,
    Ve: sp.Expr,
    qs: tuple[sp.Symbol, ...],
    qds: tuple[sp.Symbol, ...],
    qdds: tuple[sp.Symbol, ...],
    *,
    simplify: bool,
) -> EquationsOfMotion:
    n = len(qs)
    dD = [Dm.diff(qs[i]) for i in range(n)]  # dD[i][a, b] = ∂d_ab/∂q_i
    c = [[[sp.Integer(0)] * n for _ in range(n)] for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            for k in range(n):
                e = sp.Rational(1, 2) * (dD[i][k, j] + dD[j][k, i] - dD[k][i, j])
                if simplify:
                    e = _tidy(e)
                c[i][j][k] = c[j][i][k] = e
    g = sp.Matrix([Ve.diff(s) for s in qs])
    if simplify:
        g = _simplify_matrix(g)
    return _finish(Dm, Ve, qs, qds, qdds, c, g)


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


# ------------------------------------------------------------------------- derive
def _rational(x: float) -> Fraction:
    """Return ``x`` as a Fraction: a short rational when within 1e-15·|x| of one.

    So ``cos(π/3)`` computed as 0.5000000000000001 becomes exactly 1/2 and 9.81
    becomes 981/100; anything else is the float's exact binary value.
    """
    if x == 0.0:
        return Fraction(0)
    fr = Fraction(x).limit_denominator(10**6)
    if abs(float(fr) - x) <= 1e-15 * abs(x):
        return fr
    return Fraction(x)


def _is_short(x: float) -> bool:
    """True when :func:`_rational` gives a short rational (denominator <= 1e6)."""
    return _rational(x).denominator <= 10**6


class _TrigRing:
    """Polynomials in ``c_i = cos q_i``, ``s_i = sin q_i`` (revolute) and ``q_i``.

    Products are reduced with ``s_i² = 1 − c_i²`` after every multiplication, which
    keeps expressions canonical (so ``s²+c²`` cancels exactly) and small; the
    derivative is ``∂/∂q_i = −s_i ∂/∂c_i + c_i ∂/∂s_i``.
    """

    def __init__(self, revolute: Sequence[bool]) -> None:
        names: list[str] = []
        for i, rev in enumerate(revolute):
            names += [f"c{i + 1}", f"s{i + 1}"] if rev else [f"q{i + 1}"]
        self.R, *gens = sp.ring(names, sp.QQ)
        self.gens = gens
        self.var: list[Any] = []  # per joint: (c, s) or q
        self.pairs: list[tuple[int, int]] = []
        k = 0
        for rev in revolute:
            if rev:
                self.var.append((gens[k], gens[k + 1]))
                self.pairs.append((k, k + 1))
                k += 2
            else:
                self.var.append(gens[k])
                k += 1
        self.revolute = list(revolute)
        self.qs = tuple(sp.Symbol(f"q{i + 1}", real=True) for i in range(len(revolute)))
        self._to_expr: dict[sp.Symbol, sp.Expr] = {}
        for i, rev in enumerate(revolute):
            if rev:
                self._to_expr[sp.Symbol(f"c{i + 1}")] = sp.cos(self.qs[i])
                self._to_expr[sp.Symbol(f"s{i + 1}")] = sp.sin(self.qs[i])
            else:
                self._to_expr[sp.Symbol(f"q{i + 1}")] = self.qs[i]

    def const(self, x: float) -> Any:
        fr = _rational(float(x))
        return self.R(sp.Rational(fr.numerator, fr.denominator))

    def reduce(self, p: Any) -> Any:
        pairs = self.pairs
        if not any(m[si] >= 2 for m in p.keys() for _, si in pairs):
            return p
        out: dict[tuple[int, ...], Any] = {}
        stack = list(p.items())
        while stack:
            m, c = stack.pop()
            for ci, si in pairs:
                if m[si] >= 2:
                    m1 = list(m)
                    m1[si] -= 2
                    m2 = list(m1)
                    m2[ci] += 2
                    stack.append((tuple(m1), c))
                    stack.append((tuple(m2), -c))
                    break
            else:
                out[m] = out.get(m, 0) + c
        return self.R.from_dict({m: c for m, c in out.items() if c})

    def mul(self, a: Any, b: Any) -> Any:
        return self.reduce(a * b)

    def diff(self, p: Any, i: int) -> Any:
        if self.revolute[i]:
            c, s = self.var[i]
            return self.reduce(-s * p.diff(c) + c * p.diff(s))
        return p.diff(self.var[i])

    def expr(self, p: Any) -> sp.Expr:
        return p.as_expr().xreplace(self._to_expr)

    def matmul(self, A: list[list[Any]], B: list[list[Any]]) -> list[list[Any]]:
        inner = range(len(B))
        return [
            [
                self.reduce(sum((A[r][k] * B[k][c] for k in inner), self.R.zero))
                for c in range(len(B[0]))
            ]
            for r in range(len(A))
        ]

    def dh(self, L: DHLink, i: int, convention: str) -> list[list[Any]]:
        R = self.R
        ca, sa = (self.const(_snap(f(L.alpha))) for f in (math.cos, math.sin))
        a = self.const(L.a)
        if L.is_revolute:
            th0 = L.theta + L.offset
            c0, s0 = self.const(_snap(math.cos(th0))), self.const(_snap(math.sin(th0)))
            ci, si = self.var[i]
            ct, st = ci * c0 - si * s0, si * c0 + ci * s0
            d = self.const(L.d)
        else:
            ct = self.const(_snap(math.cos(L.theta)))
            st = self.const(_snap(math.sin(L.theta)))
            d = self.var[i] + self.const(L.d + L.offset)
        one, zero = R.one, R.zero
        if convention == "standard":
            return [
                [ct, -st * ca, st * sa, a * ct],
                [st, ct * ca, -ct * sa, a * st],
                [zero, sa, ca, d],
                [zero, zero, zero, one],
            ]
        return [
            [ct, -st, zero, a],
            [st * ca, ct * ca, -sa, -d * sa],
            [st * sa, ct * sa, ca, d * ca],
            [zero, zero, zero, one],
        ]


def _snap(x: float) -> float:
    """Snap cos/sin values within 1e-12 of 0 or ±1 to them (cos(π/2) -> 0)."""
    r = round(x)
    return float(r) if abs(x - r) < 1e-12 else x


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
    from .dh import as_links
    from .robot import Robot
    from .validation import as_transform, as_vector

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
    gv = as_vector(gravity, 3, "gravity")
    T_base = np.eye(4) if base is None else as_transform(base, "base")
    n = len(rows)
    if simplify is None:
        simplify = n <= SIMPLIFY_MAX_DOF and all(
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
    ring = _TrigRing([L.is_revolute for L in rows])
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
            axes.append(
                (
                    [T[r][2] for r in range(3)],
                    [T[r][3] for r in range(3)],
                    L.is_revolute,
                )
            )
            T = ring.matmul(T, A)
        else:
            T = ring.matmul(T, A)
            axes.append(
                (
                    [T[r][2] for r in range(3)],
                    [T[r][3] for r in range(3)],
                    L.is_revolute,
                )
            )
        Rm = [row[:3] for row in T[:3]]
        com = [K(v) for v in L.com]
        p_c = [
            ring.reduce(T[r][3] + sum((Rm[r][k] * com[k] for k in range(3)), zero))
            for r in range(3)
        ]
        Jv: list[list[Any]] = []  # columns
        Jw: list[list[Any]] = []
        for j in range(i + 1):
            z, oj, rev = axes[j]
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
        m = K(L.mass)
        if L.mass != 0.0:
            for a in range(i + 1):
                for b in range(a, i + 1):
                    D[a][b] += m * ring.reduce(
                        sum((Jv[a][r] * Jv[b][r] for r in range(3)), zero)
                    )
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
            for a in range(i + 1):
                for b in range(a, i + 1):
                    D[a][b] += ring.reduce(
                        sum((Jw[a][r] * IJ[b][r] for r in range(3)), zero)
                    )
        D[i][i] += K(L.motor_inertia * L.gear_ratio**2)
    for a in range(n):
        for b in range(a):
            D[a][b] = D[b][a]
    V = ring.reduce(V)
    # Christoffel symbols and g in the ring (exact, canonical), then to sympy.
    dD = [
        [[ring.diff(D[a][b], i) for b in range(n)] for a in range(n)] for i in range(n)
    ]
    c = [[[sp.Integer(0)] * n for _ in range(n)] for _ in range(n)]
    half = ring.R(sp.Rational(1, 2))
    for i in range(n):
        for j in range(i, n):
            for k in range(n):
                e = ring.expr(half * (dD[i][k][j] + dD[j][k][i] - dD[k][i][j]))
                c[i][j][k] = c[j][i][k] = e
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


# ------------------------------------------------------------------------ compile
@dataclass(frozen=True)
class CompiledDynamics:
    """Plain-Python evaluators of an :class:`EquationsOfMotion` (no sympy inside).

    Every function takes ``(q, p)`` or ``(q, qd, p)`` or ``(q, qd, qdd, p)`` where
    ``q, qd, qdd`` are sequences of n floats and ``p`` the parameter values in the
    order of :attr:`params`, and returns a flat tuple of floats (row-major).

    Attributes:
        n: number of coordinates.
        params: parameter symbols, the order of ``p``.
        D: ``(q, p) -> n*n`` floats of D(q).
        C: ``(q, qd, p) -> n*n`` floats of C(q, q̇).
        christoffel: ``(q, p) -> n**3`` floats, ``[i, j, k]`` row-major.
        g: ``(q, p) -> n`` floats.
        tau: ``(q, qd, qdd, p) -> n`` floats.
        V: ``(q, p) -> float``; K: ``(q, qd, p) -> float``.
    """

    n: int
    params: tuple[sp.Symbol, ...]
    D: Callable[..., tuple[float, ...]]
    C: Callable[..., tuple[float, ...]]
    christoffel: Callable[..., tuple[float, ...]]
    g: Callable[..., tuple[float, ...]]
    tau: Callable[..., tuple[float, ...]]
    V: Callable[..., float]
    K: Callable[..., float]


def _lambdify(args: list[Any], exprs: Any, scalar: bool = False) -> Callable:
    if scalar:
        return sp.lambdify(args, exprs, modules="math", cse=True)
    return sp.lambdify(args, tuple(exprs), modules="math", cse=True)


def compile_dynamics(
    eom: EquationsOfMotion, params: Sequence[sp.Symbol] | None = None
) -> CompiledDynamics:
    """Lambdify D, C, the Christoffel symbols, g, τ, V and K of ``eom``.

    Args:
        eom: the equations.
        params: parameter symbols, in the order the functions will take their values
            (default :attr:`EquationsOfMotion.params`); must cover every free
            parameter symbol.

    Raises:
        InvalidArgument: a free parameter of ``eom`` missing from ``params``.
    """
    ps = tuple(eom.params if params is None else params)
    missing = set(eom.params) - set(ps)
    if missing:
        raise InvalidArgument(
            f"params must list every free parameter; missing "
            f"{sorted(s.name for s in missing)}",
            argument="params",
        )
    q, qd, qdd, p = list(eom.q), list(eom.qd), list(eom.qdd), list(ps)
    ch = sp.flatten(eom.christoffel.tolist())
    return CompiledDynamics(
        n=eom.n,
        params=ps,
        D=_lambdify([q, p], list(eom.D)),
        C=_lambdify([q, qd, p], list(eom.C)),
        christoffel=_lambdify([q, p], ch),
        g=_lambdify([q, p], list(eom.g)),
        tau=_lambdify([q, qd, qdd, p], list(eom.tau)),
        V=_lambdify([q, p], eom.V, scalar=True),
        K=_lambdify([q, qd, p], eom.K, scalar=True),
    )
