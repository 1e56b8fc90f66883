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
#: Distances are used as ``d · SHRINK − margin``: coal's GJK stops at a relative
#: tolerance of 1e-6, so a distance may read up to 1e-6·d too large.
SHRINK = 1.0 - 1e-5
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
                d = self._all(data, gdata, q)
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


__all__ = ["PairDistances", "Clearance"]
