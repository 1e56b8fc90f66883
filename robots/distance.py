"""Per-pair distances along a joint segment, computed lazily.

The certified check (:mod:`robots.motion_check`) needs at each sample ``q(s)`` of a
segment the clearance ``t = min_p (d_p − ε) / B_p``: pair p (distance ``d_p``,
approach bound ``B_p`` per unit of the segment parameter) cannot close before
``|s' − s| = (d_p − ε) / B_p``. Along one segment the distance of pair p is at
least ``d_p(s_last) − B_p |s − s_last|`` for any earlier exact value, so
:meth:`PairDistances.segment_clearance` computes every pair (one
``pin.computeDistances``) at the segment's start only; at later samples (its end
first) it visits the pairs in order of that lower bound's clearance and computes
coal's exact distance (``pin.computeDistance``) only while the bound is below the
smallest clearance found. A pair whose bound is below the floor is always
computed, so contact is never missed. The clearance equals the all-pairs
computation's (:meth:`PairDistances.segment_clearance_all_pairs`, the plain
reference; up to the distance solver's tolerance), usually after one to three
exact distances per sample instead of all of them.

Along a polyline of many short segments (a sampled spline),
:meth:`PairDistances.certify_polyline` carries the per-pair lower bounds from
vertex to vertex (each segment lowers pair p's by ``B_p``), starting from
bounding volumes (spheres around moving geometry, boxes for fixed geometry) at
the first vertex, and computes a pair exactly only where its bound no longer
covers the next segment.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .motion_check import MotionReport, certify_segment

Array = NDArray[np.float64]
#: Distances are used as ``d · SHRINK − margin``: coal's GJK stops at a relative
#: tolerance of 1e-6, so a distance may read up to 1e-6·d too large.
SHRINK = 1.0 - 1e-5
#: Accuracy [m] of the smallest vertex distance :meth:`PairDistances.certify_polyline`
#: reports: a pair whose lower bound falls more than it below the smallest
#: distance computed so far is computed again.
REPORT_TOL = 5e-4
Clearance = Callable[[float, Array], tuple[float, float]]


class PairDistances:
    """Signed distances over the collision pairs of a GeometryModel.

    Args:
        model: the pinocchio Model the geometry is attached to.
        gm: the GeometryModel with its collision pairs (all active).
    """

    def __init__(self, model: pin.Model, gm: Any) -> None:
        self.model = model
        self.gm = gm
        self.n_pairs = len(gm.collisionPairs)
        self._boxes()

    def minimum(self, data: Any, gdata: Any, q: Array) -> tuple[float, int]:
        """Return (smallest signed distance [m], its pair index) at ``q``."""
        if self.n_pairs == 0:
            return np.inf, -1
        k = pin.computeDistances(self.model, data, self.gm, gdata, q)
        return gdata.distanceResults[k].min_distance, int(k)

    def _all(self, data: Any, gdata: Any, q: Array) -> Array:
        pin.computeDistances(self.model, data, self.gm, gdata, q)
        return np.array([r.min_distance for r in gdata.distanceResults])

    def segment_clearance(
        self,
        data: Any,
        gdata: Any,
        bounds: Array,
        floor: float,
        margin: float,
        start: Array | None = None,
    ) -> Clearance:
        """Return ``clearance(s, q) -> (t, d)`` for one straight joint segment.

        t is the free half-width around ``q = q(s)`` in units of the segment
        parameter; d the smallest exact distance computed there (inf if none)
        [m], below ``floor`` when the sample is blocked. The calls must come in
        the order of :func:`robots.motion_check.certify_segment`: the start
        (every pair is computed), the end, then increasing s from the start.

        Args:
            data: pinocchio Data of the model.
            gdata: GeometryData of the geometry model.
            bounds: (p,) per pair B_p, how fast the pair can approach per unit of
                the segment parameter [m].
            floor: pairs whose lower bound is below it are computed exactly [m].
            margin: subtracted from each distance (solver accuracy) [m]; the
                distance is also shrunk by the relative tolerance ``SHRINK``.
            start: (p,) lower bounds of the pair distances at the segment's
                start [m], used instead of computing them there (exact for every
                pair below ``floor``); None: computed.
        """
        if self.n_pairs == 0:
            return lambda s, q: (np.inf, np.inf)
        with np.errstate(divide="ignore", over="ignore"):
            inv = 1.0 / bounds  # inf for a pair that does not move: never closes
        inv_list = inv.tolist()
        c = SHRINK
        # key_p(s) = (lower_p(s) · SHRINK − margin) / B_p, the clearance the lower
        # bound gives; an exact T at s_k gives T − c |s − s_k|, i.e. fwd − c s
        # after s_k (the samples stepping from the start) and bwd + c s before
        # it (the end sample)
        k_floor = (floor * SHRINK - margin) * inv  # key below it: lower < floor
        fwd = np.full(self.n_pairs, -np.inf)
        bwd = np.full(self.n_pairs, -np.inf)
        calls = [0]
        compute, gm, model = pin.computeDistance, self.gm, self.model

        def clearance(s: float, q: Array) -> tuple[float, float]:
            calls[0] += 1
            if calls[0] == 1:
                d = self._all(data, gdata, q) if start is None else start
                dmin = float(d.min())
                if dmin < floor:
                    return 0.0, dmin
                T = (d * SHRINK - margin) * inv
                fwd[:] = T + c * s
                return float(T.min()), dmin
            at_end = calls[0] == 2
            pin.updateGeometryPlacements(model, data, gm, gdata, q)
            key = np.maximum(fwd - c * s, bwd + c * s)
            k0 = int(key.argmin())
            if key[k0] == np.inf:
                return np.inf, np.inf
            best_t, dmin = np.inf, np.inf
            first = np.array([k0])
            for batch in (first, None):
                if batch is None:  # every pair whose bound is not enough
                    batch = np.flatnonzero(key < np.maximum(best_t, k_floor))
                    batch = batch[np.argsort(key[batch])]
                for k, kk, kf in zip(
                    batch.tolist(),
                    key[batch].tolist(),
                    k_floor[batch].tolist(),
                    strict=True,
                ):
                    if kk >= best_t and kk >= kf:
                        continue
                    d = compute(gm, gdata, k).min_distance
                    dmin = min(dmin, d)
                    if d < floor:
                        return 0.0, d
                    T = (d * SHRINK - margin) * inv_list[k]
                    if at_end:
                        bwd[k] = max(bwd[k], T - c * s)
                    else:
                        fwd[k] = max(fwd[k], T + c * s)
                    key[k] = T
                    best_t = min(best_t, T)
            return best_t, dmin

        return clearance

    def _boxes(self) -> None:
        """Bounding spheres (moving geometry) and boxes (fixed geometry) per object."""
        objs = list(self.gm.geometryObjects)
        centre, radius, half, rot = [], [], [], []
        for g in objs:
            geo = g.geometry
            geo.computeLocalAABB()
            lo, hi = np.asarray(geo.aabb_local.min_), np.asarray(geo.aabb_local.max_)
            c = 0.5 * (lo + hi)
            centre.append(g.placement.act(c))  # in the joint's frame
            radius.append(float(np.linalg.norm(hi - c)))
            half.append(0.5 * (hi - lo))
            rot.append(g.placement.rotation)
        joint = np.array([g.parentJoint for g in objs], dtype=int)
        pairs = self.gm.collisionPairs
        first = np.array([cp.first for cp in pairs], dtype=int)
        second = np.array([cp.second for cp in pairs], dtype=int)
        fixed_b = joint[second] == 0
        # a fixed body listed first: swap so the fixed one is always "b"
        swap = (joint[first] == 0) & ~fixed_b
        a = np.where(swap, second, first)
        b = np.where(swap, first, second)
        self._a, self._b = a, b
        self._fixed = joint[b] == 0
        self._joint = joint
        self._centre = np.array(centre, dtype=float).reshape(-1, 3)
        self._radius = np.array(radius, dtype=float)
        self._half = np.array(half, dtype=float).reshape(-1, 3)
        self._rot = np.array(rot, dtype=float).reshape(-1, 3, 3)
        finite = np.isfinite(self._radius) & np.isfinite(self._half).all(axis=1)
        self._finite = finite[a] & finite[b]

    def lower_bounds(self, data: Any) -> Array:
        """Return (p,) lower bounds of the pair distances at the kinematics in ``data``.

        Each moving object is inside the sphere around the centre of its local
        AABB, each fixed one inside its local AABB (a box at a constant pose):
        moving–moving pairs are bounded by the signed distance of the spheres,
        moving–fixed pairs by the signed distance of the sphere's centre from
        the box less the radius (penetration of the contained objects is at
        most that of their bounding volumes). ``data`` holds the forward
        kinematics (``oMi``).
        """
        nj = self.model.njoints
        R = np.array([data.oMi[j].rotation for j in range(nj)])
        t = np.array([data.oMi[j].translation for j in range(nj)])
        j = self._joint
        world = np.einsum("kij,kj->ki", R[j], self._centre) + t[j]  # (g, 3)
        a, b = self._a, self._b
        ca, cb = world[a], world[b]
        out = np.linalg.norm(ca - cb, axis=1) - self._radius[a] - self._radius[b]
        f = self._fixed
        if f.any():  # sphere centre against the fixed box (in the box's frame)
            bf = b[f]
            local = np.einsum("kji,kj->ki", self._rot[bf], ca[f] - world[bf])
            e = np.abs(local) - self._half[bf]  # signed distance of the centre
            sd = np.linalg.norm(np.maximum(e, 0.0), axis=1) + np.minimum(e.max(1), 0)
            out[f] = sd - self._radius[a[f]]
        out[~self._finite] = -np.inf
        return out

    def certify_polyline(
        self,
        data: Any,
        gdata: Any,
        Q: Array,
        M: Array,
        floor: float,
        margin: float,
    ) -> MotionReport:
        """Certify the joint polyline through the rows of ``Q`` (m ≥ 2, n).

        Lower bounds of the pair distances are carried from vertex to vertex
        (``low_p −= B_p`` over each segment, ``B_p = M_p · |Δq|``), starting from
        the bounding volumes of :meth:`lower_bounds` at the first vertex. A
        segment is free for pair p when ``low_p − B_p > floor`` at its start; at
        each vertex coal's exact distance is computed only for the pairs whose
        bound does not cover the next segment, or is more than ``REPORT_TOL``
        below the smallest distance so far (so the reported distance is the
        smallest vertex distance to that accuracy). A segment the bounds cannot cover is
        stepped as in :func:`certify_segment`, from the bounds made exact where
        they limit its first step (the steps of the all-pairs reference).

        Args:
            data: pinocchio Data of the model.
            gdata: GeometryData of the geometry model.
            Q: (m, n) polyline vertices.
            M: (p, n) per-pair approach rates per joint [m/rad].
            floor: distance below which a vertex is not certified [m].
            margin: subtracted from each distance before it clears [m].
        """
        if self.n_pairs == 0:
            return MotionReport(True, None, None, np.inf, 0)
        B = np.abs(np.diff(Q, axis=0)) @ M.T  # (m - 1, p)
        compute, gm, model = pin.computeDistance, self.gm, self.model
        if len(Q) == 2:  # one segment: its stepping needs every pair anyway
            d = self._all(data, gdata, Q[0])
            low, fresh, dmin = d * SHRINK, np.ones(self.n_pairs, bool), float(d.min())
        else:
            pin.updateGeometryPlacements(model, data, gm, gdata, Q[0])
            low = self.lower_bounds(data)
            fresh = np.zeros(self.n_pairs, dtype=bool)
            p0 = int(low.argmin())  # the likely nearest pair, exactly
            dmin = float(compute(gm, gdata, p0).min_distance)
            low[p0], fresh[p0] = dmin * SHRINK, True
        if dmin < floor:
            return MotionReport(False, 0, 0.0, dmin, 1)
        checks, placed = 1, True
        for k in range(len(Q) - 1):
            short = low - B[k] <= floor
            cand = np.flatnonzero((short | (low < dmin - REPORT_TOL)) & ~fresh)
            if cand.size and not placed:
                pin.updateGeometryPlacements(model, data, gm, gdata, Q[k])
                checks, placed = checks + 1, True
            if 3 * cand.size > self.n_pairs:  # many: one batched computation
                d = self._all(data, gdata, Q[k])
                low[:], fresh[:] = d * SHRINK, True
                dmin = min(dmin, float(d.min()))
                if d.min() < floor:
                    return MotionReport(False, k, 0.0, float(d.min()), checks)
                cand = cand[:0]
            for p in cand[np.argsort(low[cand])].tolist():
                if not short[p] and low[p] >= dmin - REPORT_TOL:
                    continue
                dp = compute(gm, gdata, p).min_distance
                if dp < floor:
                    return MotionReport(False, k, 0.0, dp, checks)
                dmin = min(dmin, dp)
                low[p], fresh[p] = dp * SHRINK, True
            short = low - B[k] <= floor
            if short.any():  # step along this segment from exact first bounds
                if not placed:
                    pin.updateGeometryPlacements(model, data, gm, gdata, Q[k])
                self._tighten(gdata, low, fresh, B[k], margin)
                clear = self.segment_clearance(
                    data, gdata, B[k], floor, margin, start=low / SHRINK
                )
                free, s, dk, c = certify_segment(clear, Q[k], Q[k + 1], floor=floor)
                checks += c - 1
                dmin = min(dmin, dk)
                if not free:
                    return MotionReport(False, k, s, dk, checks)
            low -= B[k]
            fresh[:], placed = False, False
        return MotionReport(True, None, None, dmin, checks)

    def _tighten(
        self, gdata: Any, low: Array, fresh: Array, bounds: Array, margin: float
    ) -> None:
        """Make exact the bounds that limit the first step (placements in gdata)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            T = np.where(bounds > 0, (low - margin) / bounds, np.inf)
        best = np.inf
        for p in np.argsort(T).tolist():
            if T[p] >= best:
                break
            if not fresh[p]:
                d = pin.computeDistance(self.gm, gdata, p).min_distance
                low[p], fresh[p] = d * SHRINK, True
                T[p] = (low[p] - margin) / bounds[p] if bounds[p] > 0 else np.inf
            best = min(best, T[p])

    def segment_clearance_all_pairs(
        self, data: Any, gdata: Any, bounds: Array, floor: float, margin: float
    ) -> Clearance:
        """Reference for :meth:`segment_clearance`: every pair at every sample."""
        if self.n_pairs == 0:
            return lambda s, q: (np.inf, np.inf)
        moving = bounds > 0

        def clearance(s: float, q: Array) -> tuple[float, float]:
            d = self._all(data, gdata, q)
            dmin = float(d.min())
            if dmin < floor:
                return 0.0, dmin
            t = (d[moving] * SHRINK - margin) / bounds[moving]
            return (float(t.min()) if len(t) else np.inf), dmin

        return clearance


__all__ = ["REPORT_TOL", "PairDistances", "Clearance"]
