r"""Continuous limit check of a TOPP solution, and the tightening of its stages.

On grid interval ``i``, with the fraction ``f ∈ [0, 1]``, ``x(f) = χ0 + χ1 f``
(``χ0 = x_i``, ``χ1 = 2 Δ_i u_i``), ``q′ = α0 + α1 f + α2 f²`` and ``q″ = β0 +
β1 f`` (the cubic path spline):

* ``q̈ = q′ u + q″ x`` is a quadratic in f: its maximum is exact (ends and
  vertex);
* ``q̇² = q′² x`` is a quintic whose interior critical points solve a
  quadratic: also exact;
* torque ``τ(f)`` is evaluated exactly at four points (f = 0, ¼, ¾, 1) and,
  near its limit, maximised by a 1-D search on the exact expression (see
  :class:`Checker`).

Intervals whose worst ratio ``|value| / limit`` exceeds ``1 + tol`` get their
stage limits scaled down (:class:`Scales`) and the problem is re-solved.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..spline import JointPath
from .dynamics import BatchDynamics
from .rows import row_max
from .stages import TorqueTerms

Array = NDArray[np.float64]


@dataclass(frozen=True)
class IntervalPolys:
    """``q′ = α0 + α1 f + α2 f²`` and ``q″ = β0 + β1 f`` per interval, (N, n) each."""

    a0: Array
    a1: Array
    a2: Array
    b0: Array
    b1: Array

    def rows(self, sel: Any) -> IntervalPolys:
        """The polynomials of the intervals ``sel``."""
        return IntervalPolys(
            self.a0[sel], self.a1[sel], self.a2[sel], self.b0[sel], self.b1[sel]
        )


@dataclass(frozen=True)
class Ratios:
    """Worst ``|value| / limit`` per interval, (N,) each (0 where unlimited)."""

    acceleration: Array
    velocity: Array
    torque: Array

    def worst(self) -> float:
        """The largest ratio of all."""
        return float(
            max(
                self.acceleration.max(initial=0.0),
                self.velocity.max(initial=0.0),
                self.torque.max(initial=0.0),
            )
        )

    def updated(self, idx: Array, new: Ratios) -> Ratios:
        """A copy with the intervals ``idx`` replaced by ``new``'s values."""
        out = []
        for old, part in zip(
            (self.acceleration, self.velocity, self.torque),
            (new.acceleration, new.velocity, new.torque),
            strict=True,
        ):
            arr = old.copy()
            arr[idx] = part
            out.append(arr)
        return Ratios(*out)


def interval_polys(
    path: JointPath, s: Array, piece: Array | None = None
) -> IntervalPolys:
    """q′ and q″ on each grid interval as polynomials in the fraction f ∈ [0, 1].

    ``piece``: the spline piece of each interval when already known.
    """
    if piece is None:
        piece = path.piece(0.5 * (s[:-1] + s[1:]))
    d0 = (s[:-1] - path.knots[piece])[:, None]
    return _polys(path.coeffs[piece], d0, np.diff(s)[:, None])


def _polys(c: Array, d0: Array, delta: Array) -> IntervalPolys:
    """:func:`interval_polys` from the pieces' coefficients and offsets, (N, 1)."""
    c1, c2, c3 = c[:, 1], c[:, 2], c[:, 3]
    a0 = c1 + d0 * (2 * c2 + 3 * c3 * d0)
    b0 = 2 * c2 + 6 * c3 * d0
    a1 = b0 * delta
    a2 = 3 * c3 * delta**2
    b1 = 6 * c3 * delta
    return IntervalPolys(a0, a1, a2, b0, b1)


def quad_absmax(k0: Array, k1: Array, k2: Array) -> Array:
    """Max over f ∈ [0, 1] of |k0 + k1 f + k2 f²| (elementwise)."""
    nz = k2 != 0
    with np.errstate(divide="ignore", invalid="ignore"):
        if nz.all():
            fv = -k1 / (2 * k2)
        else:
            fv = np.where(nz, -k1 / (2 * np.where(nz, k2, 1.0)), 0.0)
    fv = np.minimum(np.maximum(fv, 0.0), 1.0)
    return np.maximum.reduce(
        [np.abs(k0), np.abs(k0 + k1 + k2), np.abs(k0 + fv * (k1 + fv * k2))]
    )


def _velocity_sq_max(p: IntervalPolys, chi0: Array, chi1: Array) -> Array:
    """Max over f of ``q′(f)² x(f)`` (exact: ends and the quadratic's roots)."""
    a0, a1, a2 = p.a0, p.a1, p.a2
    # critical points: 5 α2 χ1 f² + (3 α1 χ1 + 4 α2 χ0) f + (2 α1 χ0 + α0 χ1) = 0
    A = 5 * a2 * chi1
    B = 3 * a1 * chi1 + 4 * a2 * chi0
    C = 2 * a1 * chi0 + a0 * chi1
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = np.sqrt(np.maximum(B * B - 4 * A * C, 0.0))
        lin = np.abs(A) <= 1e-14 * (np.abs(B) + np.abs(C) + 1e-300)
        if lin.any():  # a (near-)linear equation somewhere: its root there
            r_lin = np.where(B != 0, -C / np.where(B != 0, B, 1.0), 0.0)
            den = np.where(lin, 1.0, 2 * A)
            r1 = np.where(lin, r_lin, (-B + disc) / den)
            r2 = np.where(lin, r_lin, (-B - disc) / den)
        else:
            den = 2 * A
            r1 = (-B + disc) / den
            r2 = (-B - disc) / den

    def g(f: Array) -> Array:
        qp = a0 + f * (a1 + f * a2)
        return qp * qp * np.maximum(chi0 + chi1 * f, 0.0)

    q1 = a0 + (a1 + a2)  # q′ at f = 1 (g(0) and g(1) written out)
    return np.maximum.reduce(
        [
            a0 * a0 * np.maximum(chi0, 0.0),
            q1 * q1 * np.maximum(chi0 + chi1, 0.0),
            g(np.minimum(np.maximum(r1, 0.0), 1.0)),
            g(np.minimum(np.maximum(r2, 0.0), 1.0)),
        ]
    )


#: fractions of an interval where torque is evaluated before the refinement
TORQUE_FRACS = np.array([0.0, 0.25, 0.75, 1.0])
#: (interval, joint) pairs whose sampled torque comes within this fraction of
#: the limit get their maximum located by the 1-D search
REFINE_BAND = 1e-2
#: successive parabolic interpolation steps of that search
REFINE_STEPS = 4


def _parabola_vertex(f: Array, g: Array) -> Array:
    """Abscissa of the vertex of the parabola through (f, g), (P, 3) each.

    Clamped to ``[f[:, 0], f[:, 2]]``; the middle point where degenerate.
    """
    a, b, c = f[:, 0], f[:, 1], f[:, 2]
    ga, gb, gc = g[:, 0], g[:, 1], g[:, 2]
    p = (b - a) * (gb - gc)
    q = (b - c) * (gb - ga)
    num = (b - a) * p - (b - c) * q
    den = p - q
    with np.errstate(divide="ignore", invalid="ignore"):
        v = b - 0.5 * num / den
    v = np.where(np.isfinite(v), v, b)
    return np.minimum(np.maximum(v, a), c)


def _bracket(f: Array, g: Array) -> tuple[Array, Array]:
    """The 3 consecutive points (by f) centred on the best of (P, k) points."""
    order = np.argsort(f, axis=1, kind="stable")
    f = np.take_along_axis(f, order, axis=1)
    g = np.take_along_axis(g, order, axis=1)
    centre = np.minimum(np.maximum(np.argmax(g, axis=1), 1), f.shape[1] - 2)
    idx = centre[:, None] + np.arange(-1, 2)[None, :]
    return np.take_along_axis(f, idx, axis=1), np.take_along_axis(g, idx, axis=1)


def _sorted_bracket(f: Array, g: Array) -> tuple[Array, Array]:
    """:func:`_bracket` of (P, k) points already sorted by f (no sort)."""
    rows = np.arange(f.shape[0])[:, None]
    centre = np.minimum(np.maximum(np.argmax(g, axis=1), 1), f.shape[1] - 2)
    idx = centre[:, None] + np.arange(-1, 2)[None, :]
    return f[rows, idx], g[rows, idx]


def _insert_bracket(fb: Array, gb: Array, v: Array, gv: Array) -> tuple[Array, Array]:
    """``_bracket`` of a sorted bracket (P, 3) and one more point each (P,).

    The same result as sorting the four points (stably: ``v`` after points
    with the same f) and taking the three around the best, without a sort:
    ``v ∈ [fb[:, 0], fb[:, 2]]`` (the parabola vertex is clamped there).
    """
    pos = (fb <= v[:, None]).sum(axis=1)  # v's place among the four (1, 2 or 3)
    p1, p2, p3 = pos == 1, pos == 2, pos == 3

    def four(x: Array, new: Array) -> Array:
        a, b, c = x[:, 0], x[:, 1], x[:, 2]
        return np.stack(
            [
                a,
                np.where(p1, new, b),
                np.where(p1, b, np.where(p2, new, c)),
                np.where(p3, new, c),
            ],
            axis=1,
        )

    f4, g4 = four(fb, v), four(gb, gv)
    first = (
        np.minimum(np.maximum(np.argmax(g4, axis=1), 1), 2) == 1
    )  # window starts at 0
    return (
        np.where(first[:, None], f4[:, :3], f4[:, 1:]),
        np.where(first[:, None], g4[:, :3], g4[:, 1:]),
    )


class Checker:
    """Per-interval worst ratio |value| / limit on the continuous motion.

    Torque on interval i is a known function of the fraction f: ``τ(f) =
    rnea(q(s), q′(s) ṡ, q′(s) u + q″(s) x)`` with ``x(f) = χ0 + χ1 f``. It is
    evaluated exactly at :data:`TORQUE_FRACS` (the ends from the stage terms,
    the interior points by RNEA); wherever a joint comes within
    :data:`REFINE_BAND` of its limit, the maximum of ``|τ_j(f)|`` near the best
    sample is located by successive parabolic interpolation on the exact
    expression (one RNEA per step), and the largest value seen is the ratio.

    The grid does not change between tightening rounds: the path polynomials of
    every interval are computed once, and :meth:`ratios` evaluates any subset of
    intervals.

    Args:
        path: the path.
        s: (N+1,) grid.
        vel: (n,) velocity limits; ``acc`` and ``tau`` likewise (inf: none).
        dynamics: the robot's batch dynamics for torque limits (None: no
            torque check).
        terms: torque terms at the grid points (N+1 rows), as computed for the
            stages.
    """

    def __init__(
        self,
        path: JointPath,
        s: Array,
        vel: Array,
        acc: Array,
        tau: Array,
        dynamics: BatchDynamics | None,
        terms: TorqueTerms | None = None,
    ) -> None:
        self.path, self.s = path, s
        self.vel, self.acc, self.tau, self.dynamics = vel, acc, tau, dynamics
        self.delta = np.diff(s)[:, None]
        self._piece = path.piece(0.5 * (s[:-1] + s[1:]))
        self._d0 = s[:-1] - path.knots[self._piece]
        self._coeffs = path.coeffs[self._piece]
        self.polys = _polys(self._coeffs, self._d0[:, None], self.delta)
        self.acc_fin = np.isfinite(acc)
        self.vel_fin = np.isfinite(vel)
        self.terms = terms
        self._inner: tuple[Array, Array, Array] | None = None

    def _path_at(self, idx: Array, f: Array) -> tuple[Array, Array, Array]:
        """q, q′, q″ (m, n) at fraction ``f`` of intervals ``idx`` (m,) each.

        Evaluated on the interval's own spline piece (as the trajectory is).
        """
        c = self.path.coeffs[self._piece[idx]]
        d = (self._d0[idx] + f * self.delta[idx, 0])[:, None]
        c1, c2, c3 = c[:, 1], c[:, 2], c[:, 3]
        q = c[:, 0] + d * (c1 + d * (c2 + d * c3))
        return q, c1 + d * (2 * c2 + 3 * d * c3), 2 * c2 + 6 * d * c3

    def path_at_fractions(
        self, fracs: Array, with_q: bool = True
    ) -> tuple[Array, Array, Array]:
        """q, q′, q″ (N, k, n) at the fractions ``fracs`` (k,) of every interval.

        ``with_q=False``: q is not computed (an empty array in its place).
        """
        c = self._coeffs  # (N, 4, n), broadcast over the fractions
        d = (self._d0[:, None] + fracs[None, :] * self.delta)[:, :, None]
        c0, c1, c2, c3 = (c[:, None, j] for j in range(4))
        out = (
            c0 + d * (c1 + d * (c2 + d * c3)) if with_q else np.empty((0, 0, 0)),
            c1 + d * (2 * c2 + 3 * d * c3),
            2 * c2 + 6 * d * c3,
        )
        if with_q:
            inner = [np.flatnonzero(fracs == f) for f in TORQUE_FRACS[1:-1]]
            if all(w.size for w in inner):
                # kept for the torque check's interior points (the same values)
                cols = [int(w[0]) for w in inner]
                self._inner = tuple(v[:, cols] for v in out)
        return out  # type: ignore[return-value]

    def _inner_path(self, idx: Array) -> tuple[Array, Array, Array]:
        """q, q′, q″ (k m, n) at the interior :data:`TORQUE_FRACS` of ``idx``.

        Rows: every interval at the first interior fraction, then the second, ...
        """
        k = TORQUE_FRACS.size - 2
        if self._inner is None:
            rows = np.tile(idx, k)
            return self._path_at(rows, np.repeat(TORQUE_FRACS[1:-1], idx.size))
        return tuple(  # type: ignore[return-value]
            np.concatenate([v[idx, j] for j in range(k)]) for v in self._inner
        )

    def _torque_at(
        self,
        idx: Array,
        f: Array,
        x: Array,
        u: Array,
        path: tuple[Array, Array, Array] | None = None,
    ) -> Array:
        """Exact τ (m, n) at fraction ``f`` of intervals ``idx``.

        ``path``: q, q′, q″ (m, n) there when already known.
        """
        assert self.dynamics is not None
        q, dq, ddq = self._path_at(idx, f) if path is None else path
        xi = np.maximum(x[idx] + 2.0 * u[idx] * self.delta[idx, 0] * f, 0.0)
        return self.dynamics.rnea(
            q, dq * np.sqrt(xi)[:, None], dq * u[idx, None] + ddq * xi[:, None]
        )

    def _torque_samples(self, idx: Array, x: Array, u: Array) -> Array:
        """|τ| / τ_max at :data:`TORQUE_FRACS` of intervals ``idx``, (m, k, n)."""
        assert self.terms is not None
        grid = self.terms
        uu = u[idx, None]
        x0 = x[idx, None]
        x1 = x[idx + 1, None]
        t0 = grid.a[idx] * uu + grid.b[idx] * x0 + grid.c[idx]
        t1 = grid.a[idx + 1] * uu + grid.b[idx + 1] * x1 + grid.c[idx + 1]
        k = TORQUE_FRACS.size - 2
        rows = np.tile(idx, k)
        fq = np.repeat(TORQUE_FRACS[1:-1], idx.size)
        tq = self._torque_at(rows, fq, x, u, self._inner_path(idx))
        tq = tq.reshape(k, idx.size, -1)
        return np.stack([t0, *tq, t1], axis=1) / self.tau

    def _torque_ratio(self, idx: Array, x: Array, u: Array) -> Array:
        """Worst |τ_j| / τ_max,j per interval of ``idx`` (refined near limits)."""
        r = self._torque_samples(idx, x, u)  # signed ratios, (m, k, n)
        best = np.abs(r).max(axis=(1, 2))
        top = np.abs(r).max(axis=1)  # (m, n)
        ii, jj = np.nonzero(top >= 1.0 - REFINE_BAND)
        if ii.size == 0:
            return best
        # maximise g = sign(τ_j) τ_j / τ_max,j around the best sample of each pair
        rs = r[ii, :, jj]
        k = np.argmax(np.abs(rs), axis=1)
        sign = np.sign(rs[np.arange(ii.size), k])
        f = np.broadcast_to(TORQUE_FRACS, rs.shape)
        fb, gb = _sorted_bracket(f, sign[:, None] * rs)
        seen = gb.max(axis=1)
        for _ in range(REFINE_STEPS):
            v = _parabola_vertex(fb, gb)
            tv = self._torque_at(idx[ii], v, x, u)[np.arange(ii.size), jj]
            gv = sign * tv / self.tau[jj]
            seen = np.maximum(seen, gv)
            fb, gb = _insert_bracket(fb, gb, v, gv)
        np.maximum.at(best, ii, seen)
        return best

    def ratios(self, x: Array, u: Array, idx: Array | None = None) -> Ratios:
        """(acceleration, velocity, torque) worst ratios on intervals ``idx``."""
        sel: Any = slice(None) if idx is None else idx
        p = self.polys.rows(sel)
        xs, us = x[:-1][sel], u[sel]
        chi0 = np.maximum(xs, 0.0)[:, None]
        chi1 = (2 * us)[:, None] * self.delta[sel]
        uu = us[:, None]
        amax = quad_absmax(
            p.a0 * uu + p.b0 * chi0,
            p.a1 * uu + p.b1 * chi0 + p.b0 * chi1,
            p.a2 * uu + p.b1 * chi1,
        )
        vmax2 = _velocity_sq_max(p, chi0, chi1)
        with np.errstate(divide="ignore", invalid="ignore"):
            ra = row_max(np.where(self.acc_fin, amax / self.acc, 0.0), 0.0)
            rv = row_max(np.where(self.vel_fin, np.sqrt(vmax2) / self.vel, 0.0), 0.0)
        rt = np.zeros(us.shape[0])
        if self.dynamics is not None and us.shape[0]:
            ids = np.arange(u.size) if idx is None else np.asarray(idx)
            with np.errstate(divide="ignore", invalid="ignore"):
                rt = self._torque_ratio(ids, x, u)
        return Ratios(ra, rv, rt)


#: first-solve acceleration margin per unit of :func:`curvature_feature`
#: (imposed at the interval ends, the first-round overshoot of the benchmark
#: paths stayed below 1.98 times the feature on grids of 150-400 intervals)
ACC_CURVATURE_GAIN = 2.0
#: the same for torque (also imposed at the ends)
TAU_CURVATURE_GAIN = 2.0
#: largest first-solve acceleration margin from the curvature term
MAX_MARGIN = 5e-3
#: largest first-solve torque margin from the curvature term (smaller: on
#: coarse grids a large margin that the check accepts would keep the motion
#: that far below its torque limits)
MAX_TAU_MARGIN = 1e-3


def curvature_feature(polys: IntervalPolys, speed: float) -> Array:
    r"""Scale of the relative in-interval overshoot of the first solve, (N,).

    Between the imposed fractions the acceleration (and torque) of an interval
    is a polynomial in f whose curvature term is ``15 c_3 Δ² u`` (``c_3`` the
    path's cubic coefficient): its excess over the imposed samples is of order
    ``|c_3| Δ² / ‖q′‖``, i.e. ``|α2| / (3 ‖q′‖)`` with ``α2 = 3 c_3 Δ²``.
    ``speed`` is a typical ``‖q′‖`` of the path (1 in the chord-length
    parameter). Only a margin for the first solve: the continuous check decides.
    """
    return row_max(np.abs(polys.a2), 0.0) / (3.0 * speed)


class Scales:
    """Per-stage factors on the limits, lowered where the check finds overshoot.

    The first solve uses ``1 − margin``, and on acceleration and torque ``1 −
    max(margin, gain · feature)`` (``feature`` per stage, see
    :func:`curvature_feature`; at most :data:`MAX_MARGIN` and
    :data:`MAX_TAU_MARGIN`), so that one solve usually passes on coarse grids
    too.
    """

    def __init__(self, N: int, margin: float, feature: Array | None = None) -> None:
        f = np.zeros(N) if feature is None else feature

        def first(gain: float, cap: float) -> Array:
            return 1.0 - np.maximum(np.minimum(gain * f, cap), margin)

        self.acc = first(ACC_CURVATURE_GAIN, MAX_MARGIN)
        self.vel = np.full(N + 1, 1.0 - margin)
        self.vel_mid = np.full(N, 1.0 - margin)
        self.tau = first(TAU_CURVATURE_GAIN, MAX_TAU_MARGIN)

    def tighten(self, r: Ratios, tol: float) -> None:
        """Scale the offending intervals' limits by about twice their overshoot.

        One round usually suffices; the duration cost is ~ the overshoot.
        """
        shrink = 1.0 / (1.0 + 2 * tol)
        ia = r.acceleration > 1.0 + tol
        self.acc[ia] *= shrink / r.acceleration[ia] ** 2
        it = r.torque > 1.0 + tol
        self.tau[it] *= shrink / r.torque[it] ** 2
        iv = np.flatnonzero(r.velocity > 1.0 + tol)
        f = shrink / r.velocity[iv] ** 2
        self.vel[iv] *= f
        self.vel[iv + 1] *= f
        self.vel_mid[iv] *= f
