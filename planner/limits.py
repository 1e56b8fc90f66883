"""Per-joint kinematic and torque limits for planning: :class:`Limits`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.validation import as_limit_vector

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Limits:
    """Joint limits for a plan; ``None`` fields fall back to the robot's own.

    Each field is a scalar (all joints) or an (n,) vector; values must be > 0
    (``inf`` = unlimited). Units: rad/s, rad/s², rad/s³, N·m (m/s... N for
    prismatic joints).

    Attributes:
        velocity: |q̇| limit.
        acceleration: |q̈| limit.
        jerk: |q⃛| limit.
        torque: |τ| limit (uses the robot's dynamics D, C, g).
    """

    velocity: Any = None
    acceleration: Any = None
    jerk: Any = None
    torque: Any = None

    def resolve(self, robot: Any) -> ResolvedLimits:
        """Return the per-joint arrays for ``robot`` (validated).

        Raises:
            robots.errors.InvalidArgument: wrong length, NaN, or a value <= 0.
        """
        n = robot.n

        def pick(value: Any, default: Any, name: str) -> Array:
            src = default if value is None else value
            return as_limit_vector(src, n, f"limits.{name}")

        return ResolvedLimits(
            velocity=pick(self.velocity, getattr(robot, "vlim", np.inf), "velocity"),
            acceleration=pick(
                self.acceleration, getattr(robot, "alim", np.inf), "acceleration"
            ),
            jerk=pick(self.jerk, getattr(robot, "jlim", np.inf), "jerk"),
            torque=pick(self.torque, getattr(robot, "tau_lim", np.inf), "torque"),
        )


@dataclass(frozen=True)
class ResolvedLimits:
    """Per-joint limit arrays (n,) each; ``inf`` where unlimited."""

    velocity: Array
    acceleration: Array
    jerk: Array
    torque: Array


def resolve(limits: Limits | None, robot: Any) -> ResolvedLimits:
    """Resolve ``limits`` (or the robot's own when None) to per-joint arrays."""
    if limits is None:
        limits = Limits()
    if not isinstance(limits, Limits):
        from robots.errors import InvalidArgument

        raise InvalidArgument(
            f"limits must be a planner.Limits or None, got {type(limits).__name__}",
            argument="limits",
        )
    return limits.resolve(robot)
