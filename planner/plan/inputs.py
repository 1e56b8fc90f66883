"""Checks of :func:`planner.plan`'s arguments and of the ends of a plan.

Everything is checked once here, at the public boundary; the phases of the plan
get checked values.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.validation import as_scalar, as_transform, as_vector

from ..errors import EndpointInCollision, EndpointNearSingularity
from ..limits import Limits
from .search import check_planner
from .validity import Validity

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PlanOptions:
    """:func:`planner.plan`'s keywords, checked (:func:`plan_options`).

    Attributes:
        planner: the OMPL planner's name.
        time_budget: the call's wall-time budget [s] (> 0).
        clearance: the σ_min clearance (≥ 0).
        cross: ``"allow"`` or ``"refuse"`` (aspect crossings).
        seed: integer seed of the random choices, or None.
        limits: the timing limits (``planner.Limits``) or None.
    """

    planner: str
    time_budget: float
    clearance: float
    cross: str
    seed: int | None
    limits: Limits | None


def plan_options(
    planner: Any, time_budget: Any, clearance: Any, cross: Any, seed: Any, limits: Any
) -> PlanOptions:
    """Check :func:`planner.plan`'s keywords (same order) into a :class:`PlanOptions`.

    Raises:
        InvalidArgument: the first bad keyword, named.
    """
    check_planner(planner)
    budget = as_scalar(time_budget, "time_budget", positive=True)
    clear = as_scalar(clearance, "clearance", nonnegative=True)
    if cross not in ("allow", "refuse"):
        raise InvalidArgument(
            f"cross must be 'allow' or 'refuse', got {cross!r}", argument="cross"
        )
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
        raise InvalidArgument(
            f"seed must be an integer or None, got {seed!r}", argument="seed"
        )
    if limits is not None and not isinstance(limits, Limits):
        raise InvalidArgument(
            f"limits must be a planner.Limits or None, got {limits!r}",
            argument="limits",
        )
    return PlanOptions(planner, budget, clear, cross, seed, limits)


def check_inputs(
    robot: Any, q_start: Any, goal: Any, scene: Any
) -> tuple[Array, Array, bool]:
    """The checked ``(q_start, goal, goal is a pose)``.

    Raises:
        InvalidArgument: the first bad argument, named.
    """
    n = robot.n
    if getattr(scene, "base_robot", None) is not robot:
        raise InvalidArgument(
            "scene: must be a robots.Scene built for this robot (Scene(robot))",
            argument="scene",
        )
    for attr in ("in_collision", "check_motion", "distance", "collisions"):
        if not callable(getattr(scene, attr, None)):
            raise InvalidArgument(
                f"scene must be a robots.Scene (no {attr}()), got "
                f"{type(scene).__name__}",
                argument="scene",
            )
    qs = as_vector(q_start, n, "q_start")
    g = np.asarray(goal, dtype=float) if not isinstance(goal, str) else None
    if g is not None and g.shape == (4, 4):
        return qs, as_transform(goal, "goal"), True
    if g is not None and g.shape == (n,):
        return qs, as_vector(goal, n, "goal"), False
    raise InvalidArgument(
        f"goal must be a configuration of shape ({n},) or a 4x4 tool pose, got "
        f"{goal!r:.60}",
        argument="goal",
    )


def check_end(robot: Any, q: Array, which: str, validity: Validity) -> None:
    """Refuse an end (``which``: "start" or "goal") the plan cannot use.

    Raises:
        InvalidArgument: ``q`` outside ``robot.qlim``.
        EndpointInCollision: ``q`` in collision (the pairs named).
        EndpointNearSingularity: σ_min(q) below the clearance (the kind named).
    """
    if not robot.within_limits(q):
        raise InvalidArgument(
            f"{'q_start' if which == 'start' else 'goal'} is outside robot.qlim: {q}",
            argument="q_start" if which == "start" else "goal",
        )
    pairs = validity.scene.collisions(q)
    if pairs:
        named = ", ".join(f"{a} - {b}" for a, b in pairs)
        raise EndpointInCollision(
            f"{which} configuration is in collision: {named}",
            which=which,
            pairs=list(pairs),
            q=q,
        )
    sigma = validity.sigma(q)
    if sigma < validity.clearance:
        kind = robot.singularity(q, threshold=max(validity.clearance, 1e-12)).kind
        raise EndpointNearSingularity(
            f"{which} configuration has sigma_min {sigma:.3g} < clearance "
            f"{validity.clearance:g} (kind: {kind or 'unknown'})",
            which=which,
            sigma_min=sigma,
            clearance=validity.clearance,
            kind=kind,
            q=q,
        )
