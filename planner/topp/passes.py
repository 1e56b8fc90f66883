r"""TOPP-RA passes: backward controllable sets, then the greedy forward pass.

The backward pass computes the controllable sets ``K_i = [klo_i, khi_i]`` of
``x = ṡ²`` (from ``K_N = {0}``: at rest at the end), the forward pass takes on
each stage the largest ``u = s̈`` that keeps ``x_{i+1}`` in ``K_{i+1}`` (Pham &
Pham, IEEE T-RO 2018, Alg. 1). Both passes are warm-startable: a tightening
round that rebuilds a few stages only recomputes what can differ.
"""

from __future__ import annotations

from dataclasses import dataclass

from numpy.typing import NDArray

from .stages import Stages

Array = NDArray


@dataclass
class Solution:
    """One round's pass results, kept to warm-start the next round.

    Attributes:
        klo: (N+1,) lower ends of the controllable sets.
        khi: (N+1,) upper ends.
        x: (N+1,) ``ṡ²`` at the grid points.
        u: (N,) ``s̈`` on the intervals.
    """

    klo: list[float]
    khi: list[float]
    x: list[float]
    u: list[float]


@dataclass
class _Backward:
    """Where the backward pass changed the sets (for the forward warm start)."""

    kmin: int
    kmax: int


def _backward(
    st: Stages,
    klo: list[float],
    khi: list[float],
    old: Solution | None,
    top: int,
    imin: int,
) -> _Backward | int:
    """Fill ``klo``/``khi`` from stage ``top`` down; return the bad index if empty.

    Stage ``i``'s set is the x-interval that reaches ``K_{i+1} = [y_lo, y_hi]``:
    its own bounds ``[slo, shi]`` cut by the lines of the ``up``/``lw`` lists.
    """
    slo, shi, c2hi, c2lo, has_lw1 = st.slo, st.shi, st.c2hi, st.c2lo, st.has_lw1
    a1u, b1u, s1u = st.up1.a, st.up1.b, st.up1.start
    lw1 = up2 = lw2 = None  # built when first needed
    kmin, kmax = st.N + 1, -1
    y_hi, y_lo = khi[top + 1], klo[top + 1]
    reached0 = True
    for i in range(top, -1, -1):
        hi_i = shi[i]
        lo_i = slo[i]
        k0, k1 = s1u[i], s1u[i + 1]
        if k1 - k0 == 1:
            v = a1u[k0] * y_hi + b1u[k0]
        elif k1 - k0 == 2:
            v = a1u[k0] * y_hi + b1u[k0]
            w = a1u[k0 + 1] * y_hi + b1u[k0 + 1]
            if w < v:
                v = w
        else:
            v = min([a1u[k] * y_hi + b1u[k] for k in range(k0, k1)])
        if v < hi_i:
            hi_i = v
        if has_lw1[i]:
            if lw1 is None:
                lw1 = st.lines("lw1")
                a1l, b1l, s1l = lw1.a, lw1.b, lw1.start
            k0, k1 = s1l[i], s1l[i + 1]
            v = max([a1l[k] * y_hi + b1l[k] for k in range(k0, k1)])
            if v > lo_i:
                lo_i = v
        if y_lo == 0.0:
            if c2hi[i] < hi_i:
                hi_i = c2hi[i]
            if c2lo[i] > lo_i:
                lo_i = c2lo[i]
        else:
            if up2 is None or lw2 is None:
                up2, lw2 = st.lines("up2"), st.lines("lw2")
                a2u, b2u, s2u = up2.a, up2.b, up2.start
                a2l, b2l, s2l = lw2.a, lw2.b, lw2.start
            k0, k1 = s2u[i], s2u[i + 1]
            v = min([a2u[k] * y_lo + b2u[k] for k in range(k0, k1)])
            if v < hi_i:
                hi_i = v
            k0, k1 = s2l[i], s2l[i + 1]
            v = max([a2l[k] * y_lo + b2l[k] for k in range(k0, k1)])
            if v > lo_i:
                lo_i = v
        if not hi_i >= lo_i:  # (NaN included) empty unless within rounding
            if not hi_i >= lo_i - 1e-12 * max(1.0, abs(hi_i)):
                return i
            hi_i = lo_i
        if old is not None:
            if lo_i == old.klo[i] and hi_i == old.khi[i]:
                if i < imin:
                    # every set below an unchanged one is unchanged too
                    reached0 = False
                    break
            else:
                kmin = i
                if kmax < 0:
                    kmax = i
        klo[i] = lo_i
        khi[i] = hi_i
        y_hi, y_lo = hi_i, lo_i
    if reached0 and klo[0] > 1e-12:
        return 0
    return _Backward(kmin, kmax)


def _forward(
    st: Stages,
    klo: list[float],
    khi: list[float],
    x: list[float],
    u: list[float],
    start: int,
    last: int,
    old_x: list[float] | None,
) -> None:
    """Greedy largest ``u`` from stage ``start``; stop past ``last`` where x agrees."""
    au, bu, su = st.upper.a, st.upper.b, st.upper.start
    al, bl, sl = st.lower.a, st.lower.b, st.lower.start
    hs = st.h
    N = st.N
    xi = x[start]
    for i in range(start, N):
        if old_x is not None and i > last and xi == old_x[i]:
            break
        hh = hs[i]
        kh, kl = khi[i + 1], klo[i + 1]
        umax = (kh - xi) * hh
        k0, k1 = su[i], su[i + 1]
        if k1 - k0 == 1:
            v = au[k0] + bu[k0] * xi
        elif k1 - k0 == 2:  # the two-line case without a list (same value)
            v = au[k0] + bu[k0] * xi
            w = au[k0 + 1] + bu[k0 + 1] * xi
            if w < v:
                v = w
        else:
            v = min([au[k] + bu[k] * xi for k in range(k0, k1)])
        if v < umax:
            umax = v
        umin = (kl - xi) * hh
        k0, k1 = sl[i], sl[i + 1]
        if k1 - k0 == 1:
            v = al[k0] + bl[k0] * xi
        elif k1 - k0 == 2:
            v = al[k0] + bl[k0] * xi
            w = al[k0 + 1] + bl[k0 + 1] * xi
            if w > v:
                v = w
        else:
            v = max([al[k] + bl[k] * xi for k in range(k0, k1)])
        if v > umin:
            umin = v
        ui = umax if umax >= umin else umin
        xn = xi + ui / hh
        if xn < kl:
            xn = kl
        elif xn > kh:
            xn = kh
        if i == N - 1:
            xn = 0.0
        u[i] = (xn - xi) * hh
        x[i + 1] = xn
        xi = xn


def solve(
    st: Stages, prev: Solution | None = None, changed: Array | None = None
) -> tuple[Solution | None, int]:
    """Backward controllable sets then greedy forward pass.

    With ``prev`` (the previous round's solution) and ``changed`` (sorted indices
    of the stages rebuilt since), only what can differ is recomputed: the
    backward pass starts at the last changed stage and stops, below the first
    one, where a controllable set equals the previous one (every set below it is
    then equal too); the forward pass starts at the first stage whose data or
    next set changed and stops, past the last one, where ``x`` equals the
    previous round's. The result is identical to a full solve.

    Returns:
        ``(solution, bad)`` with ``bad = -1`` on success, otherwise the index of
        the grid point whose controllable set is empty (solution None).
    """
    N = st.N
    if prev is None or changed is None:
        klo = [0.0] * (N + 1)
        khi = [0.0] * (N + 1)  # K_N = {0}: at rest at the end
        back = _backward(st, klo, khi, None, N - 1, 0)
        if isinstance(back, int):
            return None, back
        x, u = [0.0] * (N + 1), [0.0] * N
        _forward(st, klo, khi, x, u, 0, N, None)
        return Solution(klo, khi, x, u), -1
    if changed.size == 0:
        return prev, -1
    klo, khi = list(prev.klo), list(prev.khi)
    imin, top = int(changed[0]), int(changed[-1])
    back = _backward(st, klo, khi, prev, top, imin)
    if isinstance(back, int):
        return None, back
    x, u = list(prev.x), list(prev.u)
    start = max(min(imin, back.kmin - 1), 0)
    last = max(top, back.kmax - 1)
    _forward(st, klo, khi, x, u, start, last, prev.x)
    return Solution(klo, khi, x, u), -1
