"""Path shortening under the lazy checks, certifying only what the result keeps.

The certified shortcuts of :mod:`planner.plan.smoothing` certify every
shortcut they accept, also those a later shortcut replaces again. Here the
random shortcuts and the greedy pass accept segments on the search's lazy
checks (sampled collisions, scaled σ bound) and each accepted segment stays
*pending*, remembering the piece of path it replaced (its *fallback*, a path
from the same start to the same end whose segments are certified or pending in
turn). A pending segment is certified (:meth:`Validity.motion`, the certified
collision and σ_min checks) only when it is in the final path. Pieces of
certified segments are certified, pieces of pending ones would not be: a
shortcut whose random end falls on a pending segment starts (or ends) at that
segment's end vertex instead, so no piece of a pending segment is ever kept.

A pending segment the certified checks refute is replaced by its fallback,
whose pending segments are resolved the same way; the input path's segments
are certified, so this ends with every segment of the result certified (or a
piece of a certified segment), as valid as the input. :func:`planner.plan`
leaves the final path's pending segments for the verification of the spline
through it (which certifies the curve itself) and resolves only those next to
where that fails. Shortcuts that later
shortcuts replace entirely are never certified. Deterministic for a given
seed (the shortcut points come from a seeded generator).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .smoothing import SHORTCUT_TRIES, greedy_indices, random_points
from .validity import Validity

Array = NDArray[np.float64]


@dataclass
class PendingPath:
    """Vertices V (m, n); per segment None (certified) or its fallback path.

    A fallback is the PendingPath from the segment's start to its end that it
    replaced, with ``checks``: the certified checks of its leg.
    """

    V: Array
    pend: list[PendingPath | None]
    checks: Validity | None = None

    @classmethod
    def of(cls, W: Array) -> PendingPath:
        """A path whose segments are all certified."""
        return cls(np.array(W, dtype=float), [None] * (len(W) - 1))

    @classmethod
    def join(cls, parts: list[PendingPath]) -> PendingPath:
        """The parts one after the other (each joining segment certified)."""
        V = np.vstack([p.V for p in parts])
        pend: list[PendingPath | None] = []
        for k, p in enumerate(parts):
            pend += p.pend + ([None] if k < len(parts) - 1 else [])
        return cls(V, pend)

    def resolve(self, k: int) -> bool:
        """Certify pending segment k; where refuted splice in its fallback.

        Returns True when segment k is now certified (the path unchanged).
        """
        fb = self.pend[k]
        if fb is None:
            return True
        assert fb.checks is not None
        if fb.checks.motion(self.V[k], self.V[k + 1], precheck=False):
            self.pend[k] = None
            return True
        self.V = np.vstack([self.V[: k + 1], fb.V[1:-1], self.V[k + 1 :]])
        self.pend = self.pend[:k] + fb.pend + self.pend[k + 1 :]
        self.drop_zero()
        return False

    def drop_zero(self) -> None:
        """Remove zero-length segments (the next segment keeps its state)."""
        keep = np.linalg.norm(np.diff(self.V, axis=0), axis=1) > 1e-9
        if keep.all():
            return
        self.V = self.V[np.concatenate([[True], keep])]
        self.pend = [p for p, k in zip(self.pend, keep, strict=True) if k]

    def resolve_all(self) -> Array:
        """Certify (or replace) every pending segment, first to last; return V."""
        k = 0
        while k < len(self.pend):
            if self.resolve(k):
                k += 1
        return self.V


def _shortcut(
    P: PendingPath, lazy: Validity, certified: Validity, rng: np.random.Generator
) -> None:
    """One random shortcut attempt on P (lazy acceptance, see module docstring)."""
    V = P.V
    i, a, j, b = random_points(V, rng)
    if j <= i:
        return
    # only pieces of certified segments are kept: on a pending segment the
    # shortcut starts at its start (ends at its end) instead
    if P.pend[i] is not None:
        a = V[i]
    if P.pend[j] is not None:
        b = V[j + 1]
    if min(lazy.sigma(a), lazy.sigma(b)) < lazy.state_clearance:
        return
    if not lazy.motion(a, b):
        return
    fallback = PendingPath(
        np.vstack([a, V[i + 1 : j + 1], b]), P.pend[i : j + 1], certified
    )
    P.V = np.vstack([V[: i + 1], a[None], b[None], V[j + 1 :]])
    P.pend = [*P.pend[:i], None, fallback, None, *P.pend[j + 1 :]]
    P.drop_zero()


def deferred_smoothing(
    W: Array,
    lazy: Validity,
    certified: Validity,
    rng: np.random.Generator,
    tries: int = SHORTCUT_TRIES,
    deadline: float = np.inf,
) -> PendingPath:
    """Random shortcuts then the greedy pass, the new segments left pending.

    Args:
        W: (m, n) path whose segments ``certified`` accepts.
        lazy: the search's checks of the leg.
        certified: the leg's certified checks.
        rng: seeded generator of the shortcut points.
        tries: random shortcut attempts.
        deadline: ``time.perf_counter()`` value after which no more shortcuts
            are tried.

    Returns:
        the shortened path from ``W[0]`` to ``W[-1]``; its pending segments
        are certified (or replaced) by :meth:`PendingPath.resolve`.
    """
    P = PendingPath.of(W)
    P.drop_zero()
    for _ in range(tries):
        if P.V.shape[0] < 3 or time.perf_counter() > deadline:
            break
        _shortcut(P, lazy, certified, rng)
    keep = greedy_indices(P.V, lazy)
    pend: list[PendingPath | None] = []
    for i, j in zip(keep[:-1], keep[1:], strict=True):
        jump = PendingPath(P.V[i : j + 1], P.pend[i:j], certified)
        pend.append(P.pend[i] if j == i + 1 else jump)
    return PendingPath(P.V[keep], pend)
