"""Exact trigonometric polynomials for :func:`robots.symbolic.derive`.

Numbers of a DH table become exact rationals; products of cosines and sines are
reduced with ``sin² + cos² = 1`` after every multiplication, which keeps the
derivation canonical and fast.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction
from typing import TYPE_CHECKING, Any

import sympy as sp

if TYPE_CHECKING:
    from ..dh import DHLink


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


class TrigRing:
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
        """Return the number ``x`` as an exact ring constant (see _rational)."""
        fr = _rational(float(x))
        return self.R(sp.Rational(fr.numerator, fr.denominator))

    def reduce(self, p: Any) -> Any:
        """Return ``p`` with every ``s_i²`` replaced by ``1 − c_i²``."""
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
        """Return the reduced product ``a b``."""
        return self.reduce(a * b)

    def diff(self, p: Any, i: int) -> Any:
        """Return ``∂p/∂q_i`` (reduced)."""
        if self.revolute[i]:
            c, s = self.var[i]
            return self.reduce(-s * p.diff(c) + c * p.diff(s))
        return p.diff(self.var[i])

    def expr(self, p: Any) -> sp.Expr:
        """Return ``p`` as a sympy expression in ``q1..qn``."""
        return p.as_expr().xreplace(self._to_expr)

    def matmul(self, A: list[list[Any]], B: list[list[Any]]) -> list[list[Any]]:
        """Return the reduced matrix product ``A B`` of nested lists."""
        inner = range(len(B))
        return [
            [
                self.reduce(sum((A[r][k] * B[k][c] for k in inner), self.R.zero))
                for c in range(len(B[0]))
            ]
            for r in range(len(A))
        ]

    def dh(self, L: DHLink, i: int, convention: str) -> list[list[Any]]:
        """Return the 4x4 DH link transform of row ``L`` (joint ``i``) in the ring."""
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
