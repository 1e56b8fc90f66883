"""Planner exceptions (all :class:`robots.ArmtrackError`, hence ``ValueError``)."""

from __future__ import annotations

from robots.errors import ArmtrackError, InvalidArgument


class PlanningError(ArmtrackError):
    """A motion could not be planned (names the stage or segment where it failed)."""


class InfeasibleTrajectory(PlanningError):
    """The limits admit no trajectory (e.g. a torque limit below gravity).

    Attributes (when known): ``s`` path parameter, ``index`` waypoint or grid index,
    ``joint``, ``time``.
    """


class SingularPath(PlanningError):
    """A Cartesian path comes closer to a singularity than the threshold allows.

    Attributes: ``s`` path parameter in [0, 1], ``pose`` (4x4) there, ``sigma_min``,
    ``threshold``, ``kind`` (singularity kind or None).
    """


class IKFailure(PlanningError):
    """IK failed where the caller needed a solution (e.g. a pick-and-place stage)."""


class SingularityWarning(UserWarning):
    """A joint-space motion passes near a singularity (σ_min below threshold).

    Joint-space stages are not forced to avoid singular configurations (the
    joints can move through them), but armtrack never lets one pass unnoticed.
    """


class WorkLimitExceeded(InvalidArgument):
    """A request would need more work than a documented bound allows.

    Raised before the work starts (e.g. ``lin(step=1e-9)``: ``length / step``
    IK samples beyond ``planner.cartesian.MAX_SAMPLES``); names the argument and
    the bound.
    """


class EndpointInCollision(PlanningError):
    """The start or goal configuration of :func:`planner.plan` is in collision.

    Attributes: ``which`` ("start" or "goal"), ``pairs`` (list of colliding body
    name pairs), ``q`` (the configuration).
    """


class EndpointNearSingularity(PlanningError):
    """The start or goal of :func:`planner.plan` has σ_min below the clearance.

    Attributes: ``which``, ``sigma_min``, ``clearance``, ``kind`` (singularity
    kind or None), ``q``.
    """


class AspectCrossingRefused(PlanningError):
    """Start and goal lie in different aspects and ``cross="refuse"`` was given.

    Attributes: ``kinds`` (the factors whose signs differ, e.g. ``["wrist"]``).
    """


class NoPathFound(PlanningError):
    """No path was found within the time budget (says what was tried).

    Attributes: ``tried`` (list of str: planner, legs, crossings attempted),
    ``time_budget`` [s].
    """


class GoalUnreachable(PlanningError):
    """A pose goal has no collision-free IK solution clear of singularities.

    The message says how many solutions were rejected and why.

    Attributes: ``rejected`` (dict reason -> count).
    """


class PathInCollision(PlanningError):
    """A planned motion (a lin/circ path, a task stage) is not collision-free.

    Attributes: ``s`` (Cartesian path parameter in [0, 1] of the first blocking
    configuration), ``time`` [s] of the motion there, ``pairs`` (list of the
    colliding body-name pairs there), ``q`` (the configuration), ``distance``
    (signed scene distance there [m]), ``stage`` (the motion's label).
    """
