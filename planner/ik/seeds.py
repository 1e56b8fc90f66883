r"""The starts of :func:`planner.ik`, in the order they are tried.

1. For a structure with a closed form (:mod:`planner.ik.analytic`): the branch
   nearest the reference (``q0``, else ``default_q``) chosen greedily
   (:func:`planner.ik.nearest.nearest_branch`) — exact, so usually the answer
   after one FK check.
2. ``q0`` as a *probe*: with a closed form it is an attempt only when its
   initial ``‖e‖²`` is below ``PROBE`` (a local start converges in a few steps,
   cheaper than all the branches); without one, always.
3. Every closed-form branch inside the limits, nearest the reference first;
   then ``q0`` again if its probe was rejected.
4. ``default_q`` when nothing else was tried.
5. ``restarts`` random starts: each the best of ``BEST_OF`` uniform samples of
   ``robot.sampling_bounds()`` by the initial error ``‖e_p‖² + BEST_W θ²``
   (one FK each; a start nearer the target is more often in the basin of a
   solution inside the limits), drawn in blocks of 16 restarts.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .analytic import analytic_seeds
from .nearest import nearest_branch
from .problem import Problem

Array = NDArray[np.float64]

#: ‖e‖² [m², rad²] below which q0 is tried before all closed-form branches
#: (about 0.2 m or 0.3 rad away: a local start)
PROBE = 0.5
BEST_OF = 6
BEST_W = 0.1
_BLOCK = 16
#: the structures with a closed form
ANALYTIC = ("elbow_spherical_wrist", "ur", "planar")


class Seed(NamedTuple):
    """One start (immutable).

    Attributes:
        q: (n,) start [rad or m].
        probe: reject the start when its initial ``‖e‖²`` exceeds this.
        exact: a closed-form branch already inside the limits (not projected).
        retry: q0 again after a probe; tried only if that probe was rejected.
    """

    q: Array
    probe: float = math.inf
    exact: bool = False
    retry: bool = False


def first_seed(
    robot: Any, P: Problem, q0: Array | None, analytic: bool, near: Any
) -> Seed | None:
    """Return the first start of :func:`seeds`: step 1, else step 2, else None.

    Args:
        robot: the Robot.
        P: the problem (target, joint data).
        q0: the caller's (n,) initial guess, or None.
        analytic: use the closed-form branches.
        near: the robot's :func:`planner.ik.nearest.near_constants`.
    """
    jn = P.joints
    if analytic and near is not None:
        ref = jn.default_q if q0 is None else q0
        b = nearest_branch(robot, P.T, ref.tolist(), jn.lo_l, jn.hi_l, near)
        if b is not None:
            return Seed(np.array(b), math.inf, True)
    if q0 is not None:
        return Seed(q0, PROBE if analytic else math.inf)
    return None


def seeds(
    robot: Any,
    P: Problem,
    q0: Array | None,
    restarts: int,
    rng_seed: Any,
    analytic: bool,
    first: Seed | None,
    skip_first: bool = False,
) -> Iterator[Seed]:
    """Yield the starts of one :func:`planner.ik` call (module docstring).

    Args:
        robot: the Robot.
        P: the problem (target, joint data; ``P.score`` ranks random samples).
        q0: the caller's (n,) initial guess, or None.
        restarts: number of random starts.
        rng_seed: seed or Generator of the random starts.
        analytic: use the closed-form branches.
        first: :func:`first_seed` of the same arguments.
        skip_first: do not yield ``first`` (the caller has run it).

    Yields:
        :class:`Seed` objects; the caller stops when satisfied.
    """
    jn = P.joints
    tried = first is not None
    if tried and not skip_first:
        yield first
    if tried and first.exact and q0 is not None:
        yield Seed(q0, PROBE)  # (step 2 after step 1: there is a closed form)
    if analytic:
        ref = jn.default_q if q0 is None else q0
        for q in analytic_seeds(robot, P.T, ref, jn.lo, jn.hi):
            tried = True
            yield Seed(q)
        if q0 is not None:
            yield Seed(q0, math.inf, False, True)
    if not tried:
        yield Seed(jn.default_q)
    if restarts:
        yield from _random_starts(P, restarts, np.random.default_rng(rng_seed))


def _random_starts(
    P: Problem, restarts: int, rng: np.random.Generator
) -> Iterator[Seed]:
    jn = P.joints
    for start in range(0, restarts, _BLOCK):
        k = min(_BLOCK, restarts - start)
        U = rng.random((k * BEST_OF, jn.n))
        U *= jn.s_span
        U += jn.s_lo
        for b in range(k):
            best, best_e = U[b * BEST_OF], math.inf
            for cq in U[b * BEST_OF : (b + 1) * BEST_OF]:
                e = P.score(cq, BEST_W)
                if e < best_e:
                    best, best_e = cq, e
            yield Seed(best)
