"""The record of a closed-loop simulation: SimResult and SimulationDiverged."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robots.errors import ArmtrackError

Array = NDArray[np.float64]

__all__ = ["SimResult", "SimulationDiverged"]


class SimulationDiverged(ArmtrackError):
    """The closed loop blew up (non-finite state).

    Attributes:
        t: the first time [s] with a non-finite state.
        index: 0-based index of the joint the explicit step is least stable on
            (None when the instability is not the step's).
        stable_dt: a step [s] at which the explicit integrator is stable on every
            joint at the last finite state (None when unknown).
    """


@dataclass(frozen=True)
class SimResult:
    """The record of one closed-loop simulation (arrays are read-only).

    Attributes:
        t: (m,) sample times [s], ``t[k] = k dt``.
        q, qd: (m, n) plant positions [rad or m] and velocities at ``t``.
        tau: (m, n) torque applied over ``[t_k, t_k + dt)`` (after saturation).
        tau_command: (m, n) controller torque before saturation.
        q_ref, qd_ref, qdd_ref: (m, n) reference sampled at ``t``.
        error: (m, n) ``q_ref - q``; ``qd_error``: ``qd_ref - qd``.
        rms_error, max_error: RMS and max |e| over all joints and samples.
        rms_error_joint, max_error_joint: (n,) the same per joint.
        saturated_fraction: (n,) fraction of samples at which each joint's
            command exceeded the torque limit (zeros without a limit).
        tau_limit: (n,) limit used, or None.
        tool_error: (m,) distance [m] between the tool positions at ``q_ref``
            and at ``q`` for plants with forward kinematics, else None.
        tool_rms_error, tool_max_error: its RMS and maximum [m], or None.
        dt: step [s]; ``integrator``: ``"semi-implicit"``, ``"rk4"`` or
            ``"implicit"``.
    """

    t: Array
    q: Array
    qd: Array
    tau: Array
    tau_command: Array
    q_ref: Array
    qd_ref: Array
    qdd_ref: Array
    error: Array
    qd_error: Array
    rms_error: float
    max_error: float
    rms_error_joint: Array
    max_error_joint: Array
    saturated_fraction: Array
    tau_limit: Array | None
    tool_error: Array | None
    tool_rms_error: float | None
    tool_max_error: float | None
    dt: float
    integrator: str

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])

    @property
    def final_error(self) -> Array:
        """(n,) error at the last sample."""
        return self.error[-1]
