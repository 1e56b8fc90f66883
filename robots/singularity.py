"""Singularity measures of a manipulator Jacobian.

``σ_min`` (smallest singular value) measures *how near* a configuration is to a
singularity; the rank of J cannot (J keeps full rank arbitrarily close to one).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from .robot import Robot

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SingularityReport:
    """Singularity measures of the 6xn tool Jacobian at one configuration.

    Attributes:
        sigma_min: smallest singular value of J (of its min(6, n) values).
        sigma_min_position: smallest singular value of the 3xn linear block.
        sigma_min_orientation: smallest singular value of the 3xn angular block.
        manipulability: Yoshikawa's ``sqrt(det(J Jᵀ))`` (product of the singular
            values; 0 at a singularity).
        condition: ``σ_max / σ_min`` (inf at a singularity).
        singular_values: all singular values, descending.
        lost_direction: (6,) unit left singular vector of σ_min: the
            ``[linear; angular]`` tool twist direction that is lost.
        threshold: the σ_min threshold used.
        is_singular: ``sigma_min < threshold``.
        kind: "wrist", "elbow" or "shoulder" where the structure is known and one
            of these is near; None otherwise (and for unknown structures).
    """

    sigma_min: float
    sigma_min_position: float
    sigma_min_orientation: float
    manipulability: float
    condition: float
    singular_values: Array
    lost_direction: Array
    threshold: float
    is_singular: bool
    kind: str | None = None


def singular_values(J: Array) -> Array:
    """Return the singular values of J, descending."""
    return np.linalg.svd(J, compute_uv=False)


def sigma_min(J: Array) -> float:
    """Return the smallest singular value of J among min(rows, cols) values."""
    return float(np.linalg.svd(J, compute_uv=False)[-1])


def manipulability(J: Array) -> float:
    """Return Yoshikawa's manipulability ``sqrt(det(J Jᵀ))``."""
    s = np.linalg.svd(J, compute_uv=False)
    if J.shape[0] > J.shape[1]:
        return 0.0 if J.shape[0] > s.size else float(np.prod(s))
    return float(np.prod(s))


def singularity_report(
    robot: Robot, q: Array, J: Array, threshold: float
) -> SingularityReport:
    """Compute a :class:`SingularityReport` from the tool Jacobian ``J`` at ``q``.

    The measures use the rows of J listed in ``robot.task_rows`` (all six for
    spatial arms; e.g. x, y for a planar 2R arm whose tool orientation is not a
    task). With ``k`` rows and ``n`` joints there are ``min(k, n)`` singular values;
    ``manipulability`` is their product (= ``sqrt(det(J Jᵀ))`` when ``n >= k``).
    """
    Jt = J[list(robot.task_rows)] if robot.task_rows is not None else J
    U, s, _ = np.linalg.svd(Jt)
    smin = float(s[-1])
    smax = float(s[0])
    manip = float(np.prod(s))
    cond = smax / smin if smin > 0 else float("inf")
    lost_t = U[:, s.size - 1]
    lost = np.zeros(6)
    lost[list(robot.task_rows) if robot.task_rows is not None else slice(None)] = lost_t
    sp = float(np.linalg.svd(J[:3], compute_uv=False)[-1])
    so = float(np.linalg.svd(J[3:], compute_uv=False)[-1])
    kind = _kind(robot, q, J, threshold) if robot.structure else None
    return SingularityReport(
        sigma_min=smin,
        sigma_min_position=sp,
        sigma_min_orientation=so,
        manipulability=manip,
        condition=cond,
        singular_values=s,
        lost_direction=lost,
        threshold=threshold,
        is_singular=smin < threshold,
        kind=kind,
    )


def _kind(robot: Robot, q: Array, J: Array, threshold: float) -> Any:
    """Name the singularity for known structures (filled in by the IK work)."""
    return None
