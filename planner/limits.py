"""Per-joint kinematic and torque limits for planning: :class:`Limits`.

Naming: ``Limits.torque`` is the planner's torque bound. It defaults to the robot's
``Robot.tau_lim`` (the actuator limits from the DH table or URDF ``effort``); the
controllers call their saturation ``tau_limit`` (``PD(..., tau_limit=)``,
``simulate(..., tau_limit=)``), and ``tau_limit=True`` there means "the model's
``tau_lim``". Same quantity, three documented names (API.md keeps all three).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.validation import as_limit_vector

Array = NDArray[np.float64]

_FIELDS = ("velocity", "acceleration", "jerk", "torque")


def _as_field(value: Any, name: str) -> float | Array | None:
    """Validate one limit at construction: None, a number or a vector, all > 0."""
    if value is None:
        return None
    form = f"limits.{name} must be a number > 0 or a vector of numbers > 0 (inf = "
    form += "unlimited)"
    raw = np.asarray(value) if not isinstance(value, (bool, str, bytes)) else None
    if raw is None or raw.dtype.kind not in "iuf":
        got = "an int too large for a float" if isinstance(value, int) else ""
        raise InvalidArgument(
            f"{form}, got {got or repr(value)[:80]}", argument=f"limits.{name}"
        )
    if raw.ndim > 1 or raw.size == 0:
        raise InvalidArgument(
            f"{form}, got an array of shape {raw.shape}", argument=f"limits.{name}"
        )
    v = np.array(raw, dtype=np.float64)  # a copy: later edits of `value` do not leak
    if np.isnan(v).any():
        raise InvalidArgument(
            f"limits.{name} must not contain NaN, got {value!r:.80}",
            argument=f"limits.{name}",
        )
    bad = np.flatnonzero(~(v.reshape(-1) > 0))
    if bad.size:
        i = int(bad[0])
        where = "" if v.ndim == 0 else f"; joint {i + 1} (index {i}) has {v[i]:g}"
        raise InvalidArgument(
            f"limits.{name} must be > 0 for every joint{where}"
            + (f", got {float(v):g}" if v.ndim == 0 else ""),
            argument=f"limits.{name}",
            index=None if v.ndim == 0 else i,
        )
    if v.ndim == 0:
        return float(v)
    v.setflags(write=False)
    return v


@dataclass(frozen=True)
class Limits:
    """Joint limits for a plan; ``None`` fields fall back to the robot's own.

    Each field is a scalar (all joints) or an (n,) vector; values must be > 0
    (``inf`` = unlimited). The values are validated and copied at construction
    (vectors become read-only float64 arrays), so editing the array a ``Limits``
    was built from changes nothing; the joint count is checked when a planner
    resolves them for a robot. Units: rad/s, rad/s², rad/s³, N·m (m/s... N for
    prismatic joints).

    Attributes:
        velocity: |q̇| limit.
        acceleration: |q̈| limit.
        jerk: |q⃛| limit.
        torque: |τ| limit (uses the robot's dynamics D, C, g); defaults to the
            robot's ``tau_lim`` (called ``tau_limit`` in controllers).

    Raises:
        robots.errors.InvalidArgument: a value that is not a number > 0 or a
            1-D vector of them (bool, str, NaN, 0, a negative value, an int too
            large for a float), naming the field and the joint.
    """

    velocity: Any = None
    acceleration: Any = None
    jerk: Any = None
    torque: Any = None

    def __post_init__(self) -> None:
        for name in _FIELDS:
            object.__setattr__(self, name, _as_field(getattr(self, name), name))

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
        raise InvalidArgument(
            f"limits must be a planner.Limits or None, got {type(limits).__name__}",
            argument="limits",
        )
    return limits.resolve(robot)
