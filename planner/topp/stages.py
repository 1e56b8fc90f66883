r"""TOPP-RA stages in closed form: the lines ``u ≷ α + β x`` of every grid interval.

On interval ``i`` (length ``Δ_i``) the constraints are imposed at fractions of
the interval, where ``x(f) = x + 2 f Δ u`` (TOPP-RA's "interpolation"
discretisation): acceleration and torque at its ends (:data:`ACC_FRACS`; between
them ``q̈(f)`` departs from the chord of the end values only by its small ``f²``
term, ``15 c_3 Δ² u``, and torque by a term of the same order), velocity at the
grid points and at :data:`VFRACS`; the continuous check (:mod:`.check`)
decides what lies between.
Every constraint is a two-sided row ``lo ≤ A u + B x ≤ hi`` that gives one
lower and one upper line in the ``(x, u)`` plane. The stage's feasible ``x`` is
the set where the largest lower line lies below the smallest upper line: an
interval found in closed form from all (lower, upper) pairs. Because every
constraint (velocity, acceleration, torque) is 2-D linear, this is exact — no LP
solver tolerance can leak past the limits.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .rows import row_max, row_min

Array = NDArray[np.float64]

#: fractions of each interval where acceleration and torque are imposed
ACC_FRACS = (0.0, 1.0)
#: interior fractions where the velocity bound is imposed
VFRACS = np.array([0.25, 0.5, 0.75])

_INF = np.inf
#: relative slack of :func:`implied_rows`' chord test
IMPLIED_SLACK = 1e-12


@dataclass(frozen=True)
class StageRows:
    """Two-sided rows ``lo ≤ A u + B x ≤ hi`` of every stage, (N, r) each."""

    A: Array
    B: Array
    lo: Array
    hi: Array


@dataclass(frozen=True)
class TorqueTerms:
    """``τ = a u + b x + c`` along a path: a(s), b(s), c(s), (m, n) each [N·m]."""

    a: Array
    b: Array
    c: Array

    def rows(self, sel: Any) -> TorqueTerms:
        """The terms at the rows ``sel``."""
        return TorqueTerms(self.a[sel], self.b[sel], self.c[sel])


def stage_rows(
    pts: list[tuple[Array, Array]],
    delta: Array,
    acc: Array,
    acc_scale: Array,
    tau_pts: list[TorqueTerms] | None,
    tau: Array,
    tau_scale: Array,
    xvel_mid: Array,
) -> StageRows:
    """Two-sided rows ``lo ≤ A u + B x ≤ hi`` of every stage.

    Args:
        pts: ``(q′, q″)`` at each fraction of :data:`ACC_FRACS`, (N, n) each.
        delta: (N,) interval lengths.
        acc: (n,) acceleration limits.
        acc_scale: (N,) factor on ``acc`` per stage.
        tau_pts: the torque terms at each fraction (None: no torque limits).
        tau: (n,) torque limits.
        tau_scale: (N,) factor on ``tau`` per stage.
        xvel_mid: (N, k) velocity bound on ``x`` at interior fractions.
    """
    amax = acc[None, :] * acc_scale[:, None]
    As, Bs, los, his = [], [], [], []
    two_d = 2 * delta[:, None]
    for f, (dq, ddq) in zip(ACC_FRACS, pts, strict=True):
        As.append(dq + f * two_d * ddq)
        Bs.append(ddq)
        los.append(-amax)
        his.append(amax)
    if tau_pts is not None:
        tm = tau[None, :] * tau_scale[:, None]
        for f, terms in zip(ACC_FRACS, tau_pts, strict=True):
            As.append(terms.a + f * two_d * terms.b)
            Bs.append(terms.b)
            los.append(-tm - terms.c)
            his.append(tm - terms.c)
    # velocity inside the interval: x + 2 f Δ u <= xvel(f), the fractions
    # where some stage has a finite bound (an all-inf column cuts nothing)
    k = xvel_mid.shape[1]
    fr = np.arange(1, k + 1) / (k + 1)
    vcols = np.isfinite(xvel_mid).any(axis=0)
    if vcols.any():
        fr, vmid = fr[vcols], xvel_mid[:, vcols]
        As.append(2 * delta[:, None] * fr[None, :])
        Bs.append(np.ones(vmid.shape))
        los.append(np.full(vmid.shape, -np.inf))
        his.append(vmid)
    A = np.concatenate(As, axis=1)
    B = np.concatenate(Bs, axis=1)
    lo = np.concatenate(los, axis=1)
    hi = np.concatenate(his, axis=1)
    keep = np.isfinite(lo).any(axis=0) | np.isfinite(hi).any(axis=0)
    if keep.all():
        return StageRows(A, B, lo, hi)
    return StageRows(A[:, keep], B[:, keep], lo[:, keep], hi[:, keep])


def xvel_bound(dq: Array, vel: Array, scale: Array) -> Array:
    """Velocity bound on ``x = ṡ²``: ``min_j (v_j scale / |q′_j|)²``, (m,)."""
    with np.errstate(divide="ignore", over="ignore"):
        ratio = (vel[None, :] * scale[:, None]) / np.abs(dq)
        return row_min(ratio) ** 2


def followable(xvel: Array, xvel_mid: Array) -> Array:
    r"""Lower the grid-point velocity bound so that the bound can be followed.

    ``x`` is linear in ``s`` on an interval, while the velocity bound ``x ≤
    xvel(s)`` is imposed at interior fractions too (``xvel_mid``). Where
    ``xvel`` is convex the chord between two grid values lies above it: a
    motion that reaches ``xvel_i`` exactly must then leave it steeply to pass
    the interior points, lands far below ``xvel_{i+1}``, climbs back on the
    next interval, and so on — the greedy forward pass alternates between the
    two and ``s̈`` (hence ``q̈`` and the torques) zig-zags for as long as the
    motion rides the maximum-velocity curve. Scaling the grid values so that
    every chord between neighbours passes the interior points removes that
    (``x_i = xvel_i`` is then followed by ``x_{i+1} = xvel_{i+1}``); the cost
    is the chord excess, second order in the interval length. Intervals whose
    chord exceeds the bound by more than a factor 2 are left alone (see below).
    """
    k = xvel_mid.shape[1]
    fr = np.arange(1, k + 1) / (k + 1)
    x0 = xvel[:-1, None]
    x1 = xvel[1:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        chord = (1.0 - fr) * x0 + fr * x1
        c = row_min(np.where(np.isfinite(chord) & (chord > 0), xvel_mid / chord, 1.0))
    # where the bound varies by a large factor within one interval (next to
    # q′ = 0, e.g. at the path ends) the motion is far below it anyway: leave it
    c = np.where(c < 0.5, 1.0, np.minimum(c, 1.0))
    scale = np.ones_like(xvel)
    scale[:-1] = c
    scale[1:] = np.minimum(scale[1:], c)
    return xvel * scale


def implied_rows(xvel: Array, xvel_mid: Array) -> Array:
    r"""The interior velocity bounds, +inf where the grid-point bounds imply them.

    ``x`` is linear in f on an interval and every solution keeps ``x_i ≤
    xvel_i`` at the grid points (the controllable sets lie below ``xvel``), so
    ``x(f) ≤ (1 − f) xvel_i + f xvel_{i+1}`` (with ``x_0 = x_N = 0``: at rest at
    the ends). Where that chord lies at or below
    ``xvel_mid`` at every interior fraction (as :func:`followable` arranges), the
    interior rows ``x + 2 f Δ u ≤ xvel_mid(f)`` cut nothing: dropping them (an
    infinite bound) leaves the feasible set, hence the solution, unchanged and
    shortens the stages' line lists.
    """
    k = xvel_mid.shape[1]
    fr = np.arange(1, k + 1) / (k + 1)
    top = xvel.copy()
    top[[0, -1]] = 0.0  # at rest at both ends: x_0 = x_N = 0
    with np.errstate(invalid="ignore"):
        chord = (1.0 - fr) * top[:-1, None] + fr * top[1:, None]
        # the slack absorbs the rounding of followable's scaling (an ulp; the
        # continuous check measures the velocity exactly, far below tol)
        ok = chord <= xvel_mid * (1.0 + IMPLIED_SLACK)
        implied = np.asfortranarray(ok).all(axis=1)
    return np.where(implied[:, None], _INF, xvel_mid)


class LineSet:
    """Per-stage lists of lines ``(a, b)`` stored flat, for the Python passes.

    Stage ``i`` owns ``a[start[i]:start[i + 1]]`` and the same slice of ``b``;
    every stage has at least one line (a neutral one when it has none). Flat
    lists of floats keep the garbage collector out of the passes: a list of
    tuples per stage allocated thousands of tracked objects per solve.
    """

    __slots__ = ("a", "b", "start", "_a", "_b", "_mask", "_fill")

    def __init__(self, mask: Array, a: Array, b: Array, fill: tuple[float, float]):
        self._fill = fill
        self._a, self._b, self._mask = self._padded(mask, a, b)
        self._flatten()

    def _padded(self, mask: Array, a: Array, b: Array) -> tuple[Array, Array, Array]:
        fa, fb = self._fill
        if a.shape[1] == 0:
            m = a.shape[0]
            return np.full((m, 1), fa), np.full((m, 1), fb), np.ones((m, 1), bool)
        empty = np.flatnonzero(np.asfortranarray(mask).sum(axis=1) == 0)
        if empty.size:
            a = np.where(mask, a, fa)
            b = np.where(mask, b, fb)
            mask = mask.copy()
            mask[empty, 0] = True
        return a, b, mask

    def _flatten(self) -> None:
        mask = self._mask
        self.a = self._a[mask].tolist()
        self.b = self._b[mask].tolist()
        count = np.asfortranarray(mask).sum(axis=1)
        self.start = [0, *np.cumsum(count).tolist()]

    def replace(self, idx: Array, mask: Array, a: Array, b: Array) -> None:
        """Replace the lines of stages ``idx``."""
        a, b, mask = self._padded(mask, a, b)
        w = max(self._a.shape[1], a.shape[1])
        fa, fb = self._fill
        grow = [(0, 0), (0, w - self._a.shape[1])]
        self._a = np.pad(self._a, grow, constant_values=fa)
        self._b = np.pad(self._b, grow, constant_values=fb)
        self._mask = np.pad(self._mask, grow, constant_values=False)
        cols = slice(0, a.shape[1])
        self._a[idx], self._b[idx], self._mask[idx] = fa, fb, False
        self._a[idx, cols], self._b[idx, cols], self._mask[idx, cols] = a, b, mask
        self._flatten()


def _pareto_keep(v0: Array, v1: Array, finite: Array, bounded: Array) -> Array:
    """Lines not dominated by another single line (see :func:`prune`), (m, r).

    Sorted by the value at x0 only: lines tied there may both be kept (a
    superset of the non-dominated set is still exact for the passes).
    """
    order = np.argsort(-v0, axis=1)
    rows = np.arange(v0.shape[0])[:, None]
    v1s = v1[rows, order]
    before = np.empty_like(v1s)
    before[:, 0] = -np.inf
    np.maximum.accumulate(v1s[:, :-1], axis=1, out=before[:, 1:])
    dominated = np.empty(v1s.shape, dtype=bool)
    dominated[rows, order] = before >= v1s
    return finite & ~(dominated & bounded[:, None])


def _compact(
    keep: Array, icpt: Array, sl: Array, neutral: float
) -> tuple[Array, Array]:
    """Kept lines of each row first (in index order), padded with neutral lines."""
    m = keep.shape[0]
    count = np.asfortranarray(keep).sum(axis=1)
    width = max(int(count.max(initial=0)), 1)
    rows, cols = np.nonzero(keep)
    # place of each kept line in its row: its rank among the row's kept lines
    first = np.cumsum(count) - count
    pos = np.arange(rows.size) - np.repeat(first, count)
    out_i = np.full((m, width), neutral)
    out_s = np.zeros((m, width))
    out_i[rows, pos] = icpt[rows, cols]
    out_s[rows, pos] = sl[rows, cols]
    return out_i, out_s


def prune(
    icpt: Array, slope: Array, x0: Array, x1: Array, *, lower: bool
) -> tuple[Array, Array]:
    """Keep the lines of each row not dominated by another one on [x0, x1].

    ``lower``: lines bound u from below (the max matters); else from above (the
    min matters). Line m dominates line k when it is at least as binding at both
    ends, strictly at one of them (or, for identical lines, m comes first). Where
    one line is the most binding at both ends (the usual case) it is the only
    one kept; other rows are sorted by the value at x0, and a line is dominated
    when the running maximum of the x1 values before it reaches its own: O(r
    log r) per row instead of all r² pairs. Dropping a dominated line never
    changes the envelope on [x0, x1], where every controllable x lies. Rows are
    compacted to the widest kept count; padding is a neutral line (intercept
    ∓inf, slope 0).
    """
    finite = np.isfinite(icpt)
    sl = np.where(finite, slope, 0.0)
    m, r = icpt.shape
    if r == 0 or m == 0:
        return icpt, sl
    bounded = np.isfinite(x1)
    x1b = np.where(bounded, x1, x0)
    sign = 1.0 if lower else -1.0
    v0 = np.where(finite, sign * (icpt + sl * x0[:, None]), -np.inf)
    v1 = np.where(finite, sign * (icpt + sl * x1b[:, None]), -np.inf)
    m0 = np.argmax(v0, axis=1)
    ar = np.arange(m)
    # one line best at both ends dominates all others (ties: the first index,
    # as the sort below would keep)
    single = (m0 == np.argmax(v1, axis=1)) & bounded & finite[ar, m0]
    keep = np.zeros((m, r), dtype=bool)
    keep[ar[single], m0[single]] = True
    hard = ~single
    if hard.any():
        keep[hard] = _pareto_keep(v0[hard], v1[hard], finite[hard], bounded[hard])
    return _compact(keep, icpt, sl, -np.inf if lower else np.inf)


def _pair_bounds(
    il: Array, sl: Array, iu: Array, su: Array, xlo: Array, xhi: Array
) -> tuple[Array, Array]:
    """Stage-only feasible ``x`` from all (lower k, upper m) pairs.

    Each pair needs ``(sl_k − su_m) x ≤ iu_m − il_k``: an upper bound on x where
    ``sl_k > su_m``, a lower one where ``sl_k < su_m``, nothing (or, when
    ``iu_m < il_k``, no x at all) where they are equal. NaN quotients (none
    arise from finite slopes and neutral ∓inf intercepts) are ignored.
    """
    m = il.shape[0]
    d = sl[:, :, None] - su[:, None, :]
    r = iu[:, None, :] - il[:, :, None]
    q = r / d
    ub = np.where(d > 0, q, _INF)
    np.copyto(ub, -_INF, where=(d == 0) & (r < 0))
    lb = np.where(d < 0, q, -_INF)
    top = np.fmin.reduce(np.asfortranarray(ub.reshape(m, -1)), axis=1)
    bot = np.fmax.reduce(np.asfortranarray(lb.reshape(m, -1)), axis=1)
    sxlo = np.maximum(np.fmax(bot, -_INF), xlo)
    sxhi = np.minimum(np.fmin(top, _INF), xhi)
    return sxlo, sxhi


#: the line sets of :class:`Stages` built on first use
_LAZY = ("lw1", "up2", "lw2")


class Stages:
    """Stage lines ``u ≥ il + sl x`` (lower) and ``u ≤ iu + su x`` (upper).

    Built from two-sided rows ``lo ≤ A u + B x ≤ hi`` (arrays (N, r)); also holds
    the stage-only feasible interval ``[slo, shi]`` of x (all lower/upper pairs,
    ``0 ≤ x ≤ xvel``) and the per-stage lines of the backward and forward
    passes (:class:`LineSet`: only the lines that matter on that stage).

    ``A`` and ``B`` do not change between tightening rounds (only the bounds do):
    everything that depends on them alone is computed once here, and
    :meth:`update` rebuilds the lines of the given stages only.
    """

    def __init__(self, A: Array, B: Array, s: Array) -> None:
        self.N = N = A.shape[0]
        eps = 1e-12 * max(1.0, float(np.abs(A).max(initial=0.0)))
        pos = A > eps
        neg = A < -eps
        zer = ~(pos | neg)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            Ainv = np.where(zer, 0.0, 1.0 / np.where(zer, 1.0, A))
            slope = np.where(zer, 0.0, -B * Ainv)
        self._pos, self._zer, self._Ainv, self._slope = pos, zer, Ainv, slope
        # stages with x-only rows (A = 0): their bounds on x (none on most paths)
        self._xrows = zer.any(axis=1)
        self._any_x = bool(self._xrows.any())
        if self._any_x:
            bp = zer & (B > 0)
            bn = zer & (B < 0)
            self._bp, self._bn, self._b0 = bp, bn, zer & (B == 0)
            self._Bs = np.where(bp | bn, B, 1.0)
        self._h = (0.5 / np.diff(s))[:, None]
        self.h = self._h[:, 0].tolist()
        self.slo, self.shi = [0.0] * N, [0.0] * N
        self.c2hi, self.c2lo = [0.0] * N, [0.0] * N
        self.has_lw1 = [False] * N
        self.up1: LineSet
        self.upper: LineSet
        self.lower: LineSet
        # built on first use (the backward pass needs them on few stages, often
        # on none): name -> LineSet, or the (mask, a, b, fill) to build it from
        self._lazy: dict[str, Any] = {}

    def lines(self, name: str) -> LineSet:
        """The line set ``"lw1"``, ``"up2"`` or ``"lw2"`` (built on first use)."""
        got = self._lazy.get(name)
        if got is None:  # built eagerly
            return getattr(self, name)
        if not isinstance(got, LineSet):
            got = self._lazy[name] = LineSet(*got)
        return got

    def _lines(
        self, sel: Any, lo: Array, hi: Array
    ) -> tuple[Array, Array, Array, Array]:
        """Intercepts of the u-lines and the x-only bounds of the stages ``sel``.

        A row with ``A > 0`` bounds u from below by ``lo / A`` and from above by
        ``hi / A`` (swapped for ``A < 0``); a row with ``A = 0`` gives a neutral
        line (``∓inf``) and bounds x alone.
        """
        pos, zer, Ainv = self._pos[sel], self._zer[sel], self._Ainv[sel]
        iu = np.where(pos, hi, lo)
        iu *= Ainv
        il = np.where(pos, lo, hi)
        il *= Ainv
        m = il.shape[0]
        xlo, xhi = np.full(m, -_INF), np.full(m, _INF)
        xr = np.flatnonzero(self._xrows[sel]) if self._any_x else np.empty(0, int)
        if xr.size == 0:
            return il, iu, xlo, xhi
        np.copyto(iu, _INF, where=zer)
        np.copyto(il, -_INF, where=zer)
        # x-only rows lo <= B x <= hi, on the stages that have any
        g = xr if isinstance(sel, slice) else sel[xr]
        bp, bn, b0, Bs = self._bp[g], self._bn[g], self._b0[g], self._Bs[g]
        lo, hi = lo[xr], hi[xr]
        xl = np.where(bp, lo / Bs, np.where(bn, hi / Bs, -_INF))
        xh = np.where(bp, hi / Bs, np.where(bn, lo / Bs, _INF))
        xh = np.where(b0 & ((lo > 0) | (hi < 0)), -_INF, xh)
        xlo[xr] = row_max(np.where(np.isnan(xl), -_INF, xl))
        xhi[xr] = row_min(np.where(np.isnan(xh), _INF, xh))
        return il, iu, xlo, xhi

    def update(self, lo: Array, hi: Array, xvel: Array, idx: Array | None) -> None:
        """(Re)build the stages ``idx`` (all when None) from bounds (N, r)."""
        sel: Any = slice(None) if idx is None else idx
        slope, h, xv = self._slope[sel], self._h[sel], xvel[:-1][sel]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            il, iu, xlo, xhi = self._lines(sel, lo[sel], hi[sel])
            # drop lines that another single line dominates on [0, xvel] (sound:
            # every controllable x lies there); keeps the Python passes short
            x0 = np.maximum(xlo, 0.0)
            x1 = np.minimum(xhi, xv)
            x1 = np.where(x1 < x0, x0, x1)
            il, sl = prune(il, slope, x0, x1, lower=True)
            iu, su = prune(iu, slope, x0, x1, lower=False)
            sxlo, sxhi = _pair_bounds(il, sl, iu, su, xlo, xhi)
            # backward: new upper line u <= (y_hi - x) h against the lower lines
            d1 = sl + h
            fin_l = np.isfinite(il)
            a1, b1 = h / d1, -il / d1
            up1, lw1 = fin_l & (d1 > 0), fin_l & (d1 < 0)
            # backward: new lower line u >= (y_lo - x) h against the upper lines
            d2 = -h - su
            fin_u = np.isfinite(iu)
            a2, b2 = -h / d2, iu / d2
            up2, lw2 = fin_u & (d2 > 0), fin_u & (d2 < 0)
            c2hi = row_min(np.where(up2, b2, _INF), _INF)
            c2lo = row_max(np.where(lw2, b2, -_INF), -_INF)
        new = {
            "slo": np.maximum(sxlo, 0.0).tolist(),
            "shi": np.minimum(sxhi, xv).tolist(),
            "c2hi": c2hi.tolist(),
            "c2lo": c2lo.tolist(),
            "has_lw1": np.asfortranarray(lw1).any(axis=1).tolist(),
        }
        lines = {
            "up1": (up1, a1, b1, (0.0, _INF)),
            "lw1": (lw1, a1, b1, (0.0, -_INF)),
            "up2": (up2, a2, b2, (0.0, _INF)),
            "lw2": (lw2, a2, b2, (0.0, -_INF)),
            "upper": (fin_u, iu, su, (_INF, 0.0)),
            "lower": (fin_l, il, sl, (-_INF, 0.0)),
        }
        if idx is None:
            for k, v in new.items():
                setattr(self, k, v)
            for k, (mask, a, b, fill) in lines.items():
                if k in _LAZY:
                    self._lazy[k] = (mask, a, b, fill)
                else:
                    setattr(self, k, LineSet(mask, a, b, fill))
            return
        rows = idx.tolist()
        for k, v in new.items():
            dst = getattr(self, k)
            for j, i in enumerate(rows):
                dst[i] = v[j]
        for k, (mask, a, b, _) in lines.items():
            ls = self.lines(k) if k in _LAZY else getattr(self, k)
            ls.replace(idx, mask, a, b)
