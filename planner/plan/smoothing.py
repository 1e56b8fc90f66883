"""Path shortening pieces: the greedy vertex shortcut and random shortcut points.

The greedy shortcut keeps only waypoints joined by a straight joint segment
that the leg's motion check (:meth:`planner.plan.validity.Validity.motion`)
accepts. The random shortcuts (Geraerts & Overmars 2007's "partial" shortcuts
without the per-joint variant, :mod:`planner.plan.deferred`) join two random
points of the path (:func:`random_points`); their generator is seeded from the
plan's seed, so a plan stays deterministic.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .validity import Validity

Array = NDArray[np.float64]

#: Random shortcut attempts per leg (after the greedy pass).
SHORTCUT_TRIES = 12


def greedy_indices(W: Array, validity: Validity) -> list[int]:
    """Return the indices of the waypoints the greedy shortcut of ``W`` keeps.

    From each kept waypoint it jumps to the farthest later one joined to it by
    a valid straight segment (the next one when none is); the ends stay.
    """
    out = [0]
    i, m = 0, W.shape[0]
    while i < m - 1:
        j = m - 1
        while j > i + 1 and not validity.motion(W[i], W[j]):
            j -= 1
        out.append(j)
        i = j
    return out


def _point(W: Array, cum: Array, x: float) -> tuple[int, Array]:
    k = int(np.clip(np.searchsorted(cum, x, side="right") - 1, 0, W.shape[0] - 2))
    seg = cum[k + 1] - cum[k]
    u = 0.0 if seg == 0 else (x - cum[k]) / seg
    return k, W[k] + u * (W[k + 1] - W[k])


def random_points(W: Array, rng: np.random.Generator) -> tuple[int, Array, int, Array]:
    """Draw two points of the path ``W`` (m, n), uniform in joint-space arc length.

    Returns:
        ``(i, a, j, b)``: ``a`` lies on segment ``i`` (``W[i] → W[i + 1]``) and
        ``b`` on segment ``j``, with ``a`` first along the path (``j >= i``).
    """
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])
    x, y = np.sort(rng.uniform(0.0, cum[-1], 2))
    i, a = _point(W, cum, x)
    j, b = _point(W, cum, y)
    return i, a, j, b
