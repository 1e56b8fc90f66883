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
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

Array = NDArray[np.float64]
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
        self, data: Any, gdata: Any, bounds: Array, floor: float, margin: float
    ) -> Clearance:
        """Return ``clearance(s, q) -> (t, d)`` for one straight joint segment.

        t is the free half-width around ``q = q(s)`` in units of the segment
        parameter; d the smallest exact distance computed there (inf if none)
        [m], below ``floor`` when the sample is blocked. The first call (the
        segment's start) computes every pair; the second (its end) keeps the
        values it computes as a second anchor of the lower bounds.

        Args:
            data: pinocchio Data of the model.
            gdata: GeometryData of the geometry model.
            bounds: (p,) per pair B_p, how fast the pair can approach per unit of
                the segment parameter [m].
            floor: pairs whose lower bound is below it are computed exactly [m].
            margin: subtracted from each distance (solver accuracy) [m].
        """
        if self.n_pairs == 0:
            return lambda s, q: (np.inf, np.inf)
        moving = bounds > 0
        inv = np.divide(1.0, bounds, out=np.zeros_like(bounds), where=moving)
        b_list = bounds.tolist()
        first: list[tuple[float, Array]] = []  # (s, every pair's distance) once
        second: list[tuple[float, Array]] = []  # (s, the pairs computed there)
        last_d = np.full(self.n_pairs, -np.inf)
        last_s = np.zeros(self.n_pairs)
        compute, gm, model = pin.computeDistance, self.gm, self.model

        def clearance(s: float, q: Array) -> tuple[float, float]:
            if not first:
                d = self._all(data, gdata, q)
                first.append((s, d))
                last_d[:], last_s[:] = d, s
                dmin = float(d.min())
                if dmin < floor:
                    return 0.0, dmin
                t = (d[moving] - margin) * inv[moving]
                return (float(t.min()) if len(t) else np.inf), dmin
            pin.updateGeometryPlacements(model, data, gm, gdata, q)
            s0, d0 = first[0]
            lower = np.maximum(
                last_d - bounds * abs(s - last_s), d0 - bounds * abs(s - s0)
            )
            if second:
                s1, d1 = second[0]
                lower = np.maximum(lower, d1 - bounds * abs(s - s1))
            else:
                second.append((s, np.full(self.n_pairs, -np.inf)))
            key = np.where(moving, (lower - margin) * inv, np.inf)
            key[lower < floor] = -np.inf
            order = np.argsort(key)
            best_t, dmin = np.inf, np.inf
            for k, kk in zip(order.tolist(), key[order].tolist(), strict=True):
                if kk >= best_t:
                    break
                d = compute(gm, gdata, k).min_distance
                last_d[k], last_s[k] = d, s
                if second[0][0] == s:
                    second[0][1][k] = d
                dmin = min(dmin, d)
                if d < floor:
                    return 0.0, d
                if b_list[k] > 0:
                    best_t = min(best_t, (d - margin) / b_list[k])
            return best_t, dmin

        return clearance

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
            t = (d[moving] - margin) / bounds[moving]
            return (float(t.min()) if len(t) else np.inf), dmin

        return clearance


__all__ = ["PairDistances", "Clearance"]
