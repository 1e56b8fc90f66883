"""Inverse kinematics of a :class:`robots.Robot` (see :mod:`planner.ik.solve`).

Modules: :mod:`~planner.ik.solve` (:func:`ik`), :mod:`~planner.ik.seeds` (the
starts), :mod:`~planner.ik.attempt` (one damped Newton attempt, reference) and
:mod:`~planner.ik.kernel` (the same attempt, fast, for the default case),
:mod:`~planner.ik.damping` (the damping policies), :mod:`~planner.ik.problem`
(pose error and joint limits), :mod:`~planner.ik.analytic` and
:mod:`~planner.ik.nearest` (closed forms), :mod:`~planner.ik.result`
(:class:`IKResult`), :mod:`~planner.ik.differential` (:func:`ik_step`).
"""

from .damping import (
    AdaptiveDamping,
    ErrorDamping,
    FixedDamping,
    SelectiveDamping,
    adaptive_damping,
    dls_step,
    sdls_step,
)
from .differential import IKStepResult, QPStepFailure, ik_step
from .result import IKResult
from .solve import Damping, ik

__all__ = [
    "AdaptiveDamping",
    "Damping",
    "ErrorDamping",
    "FixedDamping",
    "IKResult",
    "IKStepResult",
    "QPStepFailure",
    "SelectiveDamping",
    "adaptive_damping",
    "dls_step",
    "ik",
    "ik_step",
    "sdls_step",
]
