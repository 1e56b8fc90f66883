"""Checks of configurations against a robot's joint position limits.

:func:`check_within_qlim` is the one test every planner entry point applies to
the configurations it is given (start, goal, waypoints): a configuration outside
``robot.qlim`` cannot be reached, so it is refused at the boundary with an error
that names the argument and the joint.
"""

from __future__ import annotations

import math
import operator
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument

Array = NDArray[np.float64]

_le = operator.le


def qlim_bounds(robot: Any) -> tuple[Array, Array] | None:
    """Return the (lower, upper) position limits (n,) each of ``robot``, or None.

    Read from the pinocchio model where there is one (no copy), else from
    ``robot.qlim`` (n, 2); None when the robot has no position limits.
    """
    model = getattr(robot, "model", None)
    lo = getattr(model, "lowerPositionLimit", None)
    if lo is not None:
        return lo, model.upperPositionLimit  # type: ignore[union-attr]
    ql = getattr(robot, "qlim", None)
    if ql is None:
        return None
    return ql[:, 0], ql[:, 1]


def check_within_qlim(
    q: Array, robot: Any, name: str, bounds: tuple[Array, Array] | None = None
) -> None:
    """Raise unless every joint of ``q`` lies within ``robot.qlim`` (ends included).

    Args:
        q: (n,) finite configuration [rad or m] (already validated for shape).
        robot: anything with a pinocchio ``model`` or a ``qlim`` (n, 2) array;
            a robot without position limits passes every ``q``.
        name: the argument name used in the message (e.g. ``"q_start"``).
        bounds: ``qlim_bounds(robot)`` when the caller already has them.

    Raises:
        InvalidArgument: ``"{name} must lie within robot.qlim; joint 2 (index
            1) is ..."``, with the 0-based ``index`` attribute.
    """
    if bounds is None:
        bounds = qlim_bounds(robot)
    if bounds is None:
        return
    lo, hi = bounds
    # list comparisons: ~4x cheaper than numpy on the 6-7 joints of an arm, and
    # this runs on every ptp call
    lq, ll, lh = q.tolist(), lo.tolist(), hi.tolist()
    if all(map(_le, ll, lq)) and all(map(_le, lq, lh)):
        return
    j = int(np.flatnonzero(~((q >= lo) & (q <= hi)))[0])
    raise InvalidArgument(
        f"{name} must lie within robot.qlim; joint {j + 1} (index {j}) is "
        f"{q[j]:.6g}, outside [{lo[j]:.6g}, {hi[j]:.6g}]",
        argument=name,
        index=j,
    )


def require_finite_acceleration(acc: Array, what: str) -> None:
    """Refuse a plan in which some joint has no acceleration limit.

    The time-optimal motion under an infinite acceleration limit steps in
    velocity (infinite torque): no robot can follow it.

    Args:
        acc: (n,) acceleration limits [rad/s² or m/s²].
        what: the kind of plan, for the message (``"ptp"``, ``"path"``).

    Raises:
        InvalidArgument: names the first such joint and what to pass (0-based
            ``index`` attribute).
    """
    if math.isfinite(acc.sum()) or np.isfinite(acc).all():  # sum: the fast test
        return
    j = int(np.flatnonzero(~np.isfinite(acc))[0])
    raise InvalidArgument(
        f"limits.acceleration must be finite for every joint of a {what} plan: "
        f"joint {j + 1} (index {j}) has no acceleration limit (inf), so the "
        "time-optimal motion would jump in velocity; pass "
        "Limits(acceleration=...) with the robot's rated values (rad/s², m/s²)",
        argument="limits",
        index=j,
    )
