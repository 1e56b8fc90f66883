"""Plain-Python evaluators of symbolic equations: :func:`compile_dynamics`."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import sympy as sp

from ..errors import InvalidArgument
from .equations import EquationsOfMotion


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
