"""Joint-space search on OMPL with our validity checks, and a certified shortcut.

OMPL (its Python bindings, ``ompl`` on PyPI) supplies the planners; we supply
the state validity checker (scene collision + σ_min clearance + aspect) and the
motion validator (the scene's certified ``check_motion`` + the certified σ
walk, :mod:`planner.plan.validity`), so every edge OMPL keeps is certified, not
sampled. The state space is ``ℝⁿ`` bounded by ``robot.sampling_bounds()``.

Determinism: OMPL draws from one process-wide seeded generator;
:func:`search` seeds it (``ompl.util.RNG.setSeed``) before building the
planner, so a given seed gives the same path (as long as the search ends
before its time budget). Seeding is process-global: concurrent plans in
threads of one process are not reproducible (processes are).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from robots.errors import InvalidArgument

from .validity import Validity

Array = NDArray[np.float64]

#: OMPL geometric planners selectable by name.
PLANNERS = tuple(
    name
    for name in (
        "RRTConnect",
        "RRT",
        "RRTstar",
        "InformedRRTstar",
        "SORRTstar",
        "BITstar",
        "AORRTC",
        "PRM",
        "PRMstar",
        "KPIECE1",
        "BKPIECE1",
        "LBKPIECE1",
        "FMT",
        "BFMT",
    )
    if hasattr(og, name)
)

#: Fraction of each joint range the search keeps away from the limits.
LIMIT_MARGIN = 0.005
#: Longest motion [rad, Euclidean in joint space] a planner adds in one step
#: (``setRange``, where the planner has one). OMPL's default, a fifth of the
#: space's extent, is about 3 rad on a six-joint ±π box: such long edges cost
#: many pre-check samples and are refuted more often by the certified checks.
SEARCH_RANGE = 1.0

ou.setLogLevel(ou.LOG_NONE)


def check_planner(name: Any) -> str:
    """Return ``name`` if it is an OMPL geometric planner we can run.

    Raises:
        InvalidArgument: unknown name (the message lists the valid ones).
    """
    if not isinstance(name, str) or name not in PLANNERS:
        raise InvalidArgument(
            f"planner must be the name of an OMPL geometric planner, one of "
            f"{', '.join(PLANNERS)}; got {name!r}",
            argument="planner",
        )
    return name


def seed_ompl(seed: int) -> None:
    """Seed OMPL's process-wide random generator (silently)."""
    ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)


@dataclass
class SearchResult:
    """Outcome of one :func:`search`.

    Attributes:
        waypoints: (m, n) path, start first, goal last (None when not found).
        direct: the straight segment was valid (no search ran).
        time: wall time [s].
        status: OMPL's status string (or "direct").
    """

    waypoints: Array | None
    direct: bool
    time: float
    status: str
    tried: list[str] = field(default_factory=list)


class _Motion(ob.MotionValidator):
    def __init__(self, si: Any, validity: Validity, n: int) -> None:
        super().__init__(si)
        self.validity = validity
        self.n = n

    def checkMotion(self, a: Any, b: Any) -> bool:  # noqa: N802 - OMPL's name
        n = self.n
        qa = np.fromiter((a[i] for i in range(n)), float, n)
        qb = np.fromiter((b[i] for i in range(n)), float, n)
        return self.validity.motion(qa, qb)


def search_bounds(robot: Any, q_a: Array, q_b: Array) -> tuple[Array, Array]:
    """Return the search box: the ends' bounding box widened by π, within limits.

    Wide joint ranges (the UR5's ±2π) let a sampling planner wander a full turn
    away; no useful path needs a joint more than half a turn beyond both ends.
    The box stays ``LIMIT_MARGIN`` of each range inside the limits (but contains
    both ends): the C² spline through waypoints sitting on a limit would
    overshoot it.
    """
    lo, hi = robot.sampling_bounds()
    pad = LIMIT_MARGIN * (hi - lo)
    lo = np.minimum(lo + pad, np.minimum(q_a, q_b))
    hi = np.maximum(hi - pad, np.maximum(q_a, q_b))
    widen = np.where(np.array(robot.joint_types) == "revolute", np.pi, 0.5)
    return (
        np.maximum(lo, np.minimum(q_a, q_b) - widen),
        np.minimum(hi, np.maximum(q_a, q_b) + widen),
    )


def _vec(state: Any, n: int) -> Array:
    return np.fromiter((state[i] for i in range(n)), float, n)


def search(
    validity: Validity,
    q_a: Array,
    q_b: Array,
    planner: str,
    budget: float,
    seed: int | None,
) -> SearchResult:
    """Find a valid path ``q_a → q_b``: the direct segment, else an OMPL search.

    Args:
        validity: the leg's checks (both ends must be valid).
        q_a: (n,) start of the leg.
        q_b: (n,) end of the leg.
        planner: an OMPL geometric planner name (:data:`PLANNERS`).
        budget: wall-time budget of the search [s].
        seed: OMPL seed (None: not reseeded).

    Returns:
        :class:`SearchResult` (``waypoints`` None when nothing was found).
    """
    t0 = time.perf_counter()
    if validity.motion(q_a, q_b):
        return SearchResult(
            np.array([q_a, q_b]), True, time.perf_counter() - t0, "direct"
        )
    robot = validity.robot
    n = robot.n
    if seed is not None:
        seed_ompl(seed)
    space = ob.RealVectorStateSpace(n)
    lo, hi = search_bounds(robot, q_a, q_b)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(hi[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: validity.state(_vec(s, n)))
    motion = _Motion(si, validity, n)
    si.setMotionValidator(motion)
    si.setup()
    ss = og.SimpleSetup(si)
    start, goal = space.allocState(), space.allocState()
    for i in range(n):
        start[i] = float(q_a[i])
        goal[i] = float(q_b[i])
    ss.setStartAndGoalStates(start, goal)
    algorithm = getattr(og, planner)(si)
    if hasattr(algorithm, "setRange"):
        algorithm.setRange(SEARCH_RANGE)
    ss.setPlanner(algorithm)
    remaining = max(budget - (time.perf_counter() - t0), 1e-3)
    status = ss.solve(remaining)
    text = status.asString()
    if not ss.haveExactSolutionPath():
        return SearchResult(None, False, time.perf_counter() - t0, text)
    path = ss.getSolutionPath()
    W = np.array([_vec(path.getState(i), n) for i in range(path.getStateCount())])
    W[0], W[-1] = q_a, q_b
    return SearchResult(W, False, time.perf_counter() - t0, text)
