r"""Aspects: the regions of joint space that no singularity-free path leaves.

For a 6-joint arm ``det J`` vanishes exactly on the singularities, so along a
path with ``σ_min > 0`` no factor of det J can change sign. Where the structure
is known (:mod:`robots.structures`: UR type, elbow arm with spherical wrist,
PUMA) the factors are named — shoulder, elbow, wrist — and an aspect is a sign
vector of the three (for the UR5, ``det J = a2 a3 s3 s5 (a2 c2 + a3 c23 + d5
s234)``); for other 6-joint arms the aspect is the sign of det J alone (one
factor, ``"det"``); arms with n ≠ 6 have no aspects (σ_min alone constrains
their plans). Two configurations whose sign vectors differ cannot be joined
without crossing each differing singularity.

:func:`find_crossing` builds the short straight segment that a plan uses to go
from one aspect to another: a point ``x`` where all differing factors vanish
together (Newton's method on those factors, least-norm steps, from the start
and the goal themselves, points on the line between them, then seeded perturbed
line points and uniform random
ones; or, when no single point works, one factor at a time), and the segment
``x ± ε v`` along the least-norm direction ``v`` that moves every differing factor
toward its goal sign. ε grows until both ends clear twice the σ_min clearance. The
segment is accepted when, sampled densely, each differing factor changes sign
exactly once and no other factor changes sign.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.structures import detect, signed_factors

Array = NDArray[np.float64]

#: Samples of the crossing segment when counting sign changes.
CROSSING_SAMPLES = 60
#: The crossing segment's ends clear ``END_MARGIN × clearance`` (not just the
#: clearance), so the spline rounding the corners at its ends keeps the clearance.
END_MARGIN = 2.0


def sign_rows(values: Array) -> Array:
    """Return the signs of factor samples (m, k), a zero taking the sign before it.

    A sample exactly on a singularity (factor 0) is not a sign of its own: a
    factor that goes +, 0, − changes sign once, and +, 0, + not at all.
    """
    F = np.sign(values)
    for i in range(1, F.shape[0]):
        zero = F[i] == 0
        F[i, zero] = F[i - 1, zero]
    return F


@dataclass(frozen=True)
class Crossing:
    """A straight segment ``q_a → q_b`` that crosses singularities once each.

    Attributes:
        q_a: (n,) end in the start's aspect.
        q_b: (n,) end in the goal's aspect.
        point: (n,) configuration where the crossed factors vanish.
        kinds: the factors that change sign on the segment.
        sigma_min: smallest σ_min on the (densely sampled) segment.
    """

    q_a: Array
    q_b: Array
    point: Array
    kinds: tuple[str, ...]
    sigma_min: float


class Aspects:
    """The aspect map of one arm: its singular factors and their signs.

    Args:
        robot: a 6-joint :class:`robots.Robot`.

    Attributes:
        kinds: factor names (``("shoulder", "elbow", "wrist")`` or ``("det",)``).
        structure: the recognised structure's name, or None (det J sign only).
    """

    def __init__(self, robot: Any) -> None:
        self.robot = robot
        s = detect(robot)
        self.structure = None if s is None else s.name
        f = signed_factors(robot, np.asarray(robot.default_q, dtype=float))
        if f is None:
            raise ValueError("Aspects need a 6-joint arm")
        self.kinds: tuple[str, ...] = tuple(f)

    @classmethod
    def of(cls, robot: Any) -> Aspects | None:
        """Return the aspect map of ``robot``, or None when it has none (n ≠ 6)."""
        return cls(robot) if robot.n == 6 else None

    def factors(self, q: Array) -> Array:
        """Return the signed factors at ``q`` as an array (order of ``kinds``)."""
        f = signed_factors(self.robot, q)
        assert f is not None
        return np.array([f[k] for k in self.kinds])

    def signs(self, q: Array) -> tuple[float, ...]:
        """Return the sign vector (±1 per factor; 0 exactly on a singularity)."""
        return tuple(float(v) for v in np.sign(self.factors(q)))

    def differing(self, qa: Array, qb: Array) -> list[str]:
        """Return the kinds whose signs differ between ``qa`` and ``qb``."""
        sa, sb = self.signs(qa), self.signs(qb)
        return [k for k, a, b in zip(self.kinds, sa, sb, strict=True) if a != b]

    def sign_changes(self, Q: Array) -> dict[str, int]:
        """Count the sign changes of each factor along samples Q (m, n)."""
        F = sign_rows(np.array([self.factors(q) for q in Q]))
        changes = np.sum(F[1:] != F[:-1], axis=0)
        return {k: int(c) for k, c in zip(self.kinds, changes, strict=True)}

    def _gradient(
        self, q: Array, idx: list[int], h: float = 1e-7, f0: Array | None = None
    ) -> Array:
        """Forward-difference gradient of the factors ``idx`` (k, n).

        ``f0``: the factors ``idx`` at ``q`` when already known.
        """
        if f0 is None:
            f0 = self.factors(q)[idx]
        G = np.empty((len(idx), q.size))
        for j in range(q.size):
            e = np.zeros(q.size)
            e[j] = h
            G[:, j] = (self.factors(q + e)[idx] - f0) / h
        return G

    def _zero(self, x: Array, idx: list[int]) -> Array | None:
        """Newton (least-norm steps) to a point where the factors ``idx`` vanish."""
        for _ in range(30):
            f = self.factors(x)[idx]
            if np.max(np.abs(f)) < 1e-12:
                return x
            G = self._gradient(x, idx, f0=f)
            step = np.linalg.lstsq(G, -f, rcond=None)[0]
            if not np.all(np.isfinite(step)):
                return None
            x = x + np.clip(step, -0.5, 0.5)
        return x if np.max(np.abs(self.factors(x)[idx])) < 1e-9 else None

    def find_crossing(self, *args: Any, **kwargs: Any) -> Crossing | None:
        """Return the first of :meth:`crossings` (same arguments), or None."""
        return next(self.crossings(*args, **kwargs), None)

    def crossings(
        self,
        q_start: Array,
        q_goal: Array,
        sigma: Callable[[Array], float],
        accept: Callable[[Array, Array], bool],
        clearance: float,
        rng: np.random.Generator,
        tries: int = 40,
        kinds: list[str] | None = None,
    ) -> Iterator[Crossing]:
        """Yield crossing segments out of the start's aspect (seed order).

        Args:
            q_start: (n,) configuration in the start's aspect.
            q_goal: (n,) configuration in another aspect (the seeds lie on the
                line toward it).
            sigma: σ_min of a configuration.
            accept: collision (and limits) test of a candidate segment
                ``(q_a, q_b)``; True when it is free (the crossing point ``x``
                alone is tested first, as ``accept(x, x)``).
            clearance: σ_min both ends must clear.
            rng: seeded generator of the extra Newton seeds.
            tries: Newton seeds to try (line points first, then random).
            kinds: the factors to flip (default: all that differ from the
                goal's); the segment ends in the start's aspect with these
                signs flipped.
        """
        s_start = np.array(self.signs(q_start))
        s_goal = np.array(self.signs(q_goal))
        if kinds is None:
            kinds = [
                k for k, a, b in zip(self.kinds, s_start, s_goal, strict=True) if a != b
            ]
        idx = [self.kinds.index(k) for k in kinds]
        s_goal = s_start.copy()
        s_goal[idx] *= -1
        keep = [i for i in range(len(self.kinds)) if i not in idx]
        lo, hi = self.robot.sampling_bounds()
        # seeds stay a little inside the limits: a spline through a crossing
        # end sitting on a limit would overshoot it
        pad = 0.005 * (hi - lo)
        lo, hi = lo + pad, hi - pad
        # the ends themselves first (Newton then changes only the joints the
        # factors need: the nearest crossing), then points between them
        lams = [0.0, 1.0, 0.5, 0.3, 0.7, 0.15, 0.85]
        for k in range(tries):
            if k < len(lams):
                x0 = q_start + lams[k] * (q_goal - q_start)
            elif k % 2:  # a perturbed point between the ends: a nearby crossing
                x0 = q_start + rng.uniform() * (q_goal - q_start)
                x0 = np.clip(x0 + rng.normal(0.0, 0.7, x0.size), lo, hi)
            else:
                x0 = rng.uniform(lo, hi)
            x = self._zero(x0, idx)
            if x is None or np.any(x < lo) or np.any(x > hi):
                continue
            if not accept(x, x):  # every segment through x would be refused
                continue
            found = self._segment(x, idx, keep, s_start, s_goal, sigma, clearance)
            if found is not None and accept(found.q_a, found.q_b):
                yield found

    def _segment(
        self,
        x: Array,
        idx: list[int],
        keep: list[int],
        s_start: Array,
        s_goal: Array,
        sigma: Callable[[Array], float],
        clearance: float,
    ) -> Crossing | None:
        if np.any(np.sign(self.factors(x)[keep]) != s_start[keep]):
            return None
        G = self._gradient(x, idx)
        v = np.linalg.lstsq(G, s_goal[idx], rcond=None)[0]
        if not np.all(np.isfinite(v)) or np.linalg.norm(v) == 0:
            return None
        v = v / np.linalg.norm(v)
        for eps in np.geomspace(5e-3, 0.5, 25):
            qa, qb = x - eps * v, x + eps * v
            if (
                np.array_equal(np.array(self.signs(qa)), s_start)
                and np.array_equal(np.array(self.signs(qb)), s_goal)
                and sigma(qa) >= END_MARGIN * clearance
                and sigma(qb) >= END_MARGIN * clearance
            ):
                Q = qa + np.linspace(0, 1, CROSSING_SAMPLES)[:, None] * (qb - qa)
                changes = self.sign_changes(Q)
                want = {k: int(i in idx) for i, k in enumerate(self.kinds)}
                if changes != want:
                    return None
                smin = min(sigma(q) for q in Q)
                kinds = tuple(self.kinds[i] for i in idx)
                return Crossing(qa, qb, x, kinds, float(smin))
        return None
