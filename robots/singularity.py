"""Singularity measures of a manipulator Jacobian.

``σ_min`` (smallest singular value) measures *how near* a configuration is to a
singularity; the rank of J cannot (J keeps full rank arbitrarily close to one).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .structures import detect

if TYPE_CHECKING:
    from .robot import Robot

Array = NDArray[np.float64]

#: The one default σ_min threshold below which a configuration counts as singular
#: (``Robot.singularity``, ``planner.ik``, ``planner.lin``/``circ``, ``plan``):
#: dimensionless for revolute arms in metres and radians; keyword name
#: ``singular_threshold`` everywhere.
SINGULAR_THRESHOLD = 0.01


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
            of these is near (the nearest); None otherwise (and for unknown
            structures).
        kinds: every kind that is near, nearest first (several at a double
            singularity, e.g. the elbow arm folded with a2 = a3: elbow and
            shoulder at once); () when none.
        lost_directions: (k, 6) unit ``[linear; angular]`` twist directions of
            every singular value below ``threshold`` (smallest first); (1, 6)
            with ``lost_direction`` when none is below it.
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
    kinds: tuple[str, ...] = ()
    lost_directions: Array | None = None


def singular_values(J: Array) -> Array:
    """Return the singular values of J, descending."""
    return np.asarray(np.linalg.svd(J, compute_uv=False), dtype=np.float64)


def sigma_min(J: Array) -> float:
    """Return the smallest singular value of J among min(rows, cols) values."""
    return float(np.linalg.svd(J, compute_uv=False)[-1])


def manipulability(J: Array) -> float:
    """Return Yoshikawa's manipulability: the product of J's singular values.

    That is ``sqrt(det(J Jᵀ))`` when J has at least as many columns as rows,
    and ``sqrt(det(Jᵀ J))`` otherwise (an arm with fewer joints than task rows).
    """
    return float(np.prod(np.linalg.svd(J, compute_uv=False)))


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
    rows = list(robot.task_rows) if robot.task_rows is not None else slice(None)
    below = [k for k in range(s.size - 1, -1, -1) if s[k] < threshold] or [s.size - 1]
    lost_all = np.zeros((len(below), 6))
    for r, k in enumerate(below):
        lost_all[r, rows] = U[:, k]
    lost = lost_all[0].copy()
    sp = float(np.linalg.svd(J[:3], compute_uv=False)[-1])
    so = float(np.linalg.svd(J[3:], compute_uv=False)[-1])
    kinds = _kinds(robot, q, smin, threshold)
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
        kind=kinds[0] if kinds else None,
        kinds=kinds,
        lost_directions=lost_all,
    )


def singular_factors(robot: Robot, q: Array) -> dict[str, float] | None:
    r"""Return the signed normalized factors of det J whose zeros are the singularities.

    The structure is recognised from the robot's joint axes
    (:func:`robots.structures.detect`: UR type, elbow arm with spherical wrist,
    PUMA), not from its name, so DH and URDF arms are treated alike. See
    :mod:`robots.structures` for the factorizations (each verified against
    ``numpy.linalg.det`` of the Jacobian in the tests). The factors are
    dimensionless, in [−1, 1], and signed: their signs name the aspect.

    * ``wrist``: sine of the angle between the wrist axes (zero: two aligned);
    * ``elbow``: sine of the elbow angle (arm stretched or folded);
    * ``shoulder``: signed distance of the wrist point from the plane of the
      first two axes over the arm's reach (wrist point above the base axis).

    Args:
        robot: any Robot.
        q: configuration (n,) [rad].

    Returns:
        ``{"shoulder": f, "elbow": f, "wrist": f}``, or None for arms without a
        known structure.
    """
    structure = detect(robot)
    if structure is None:
        return None
    return structure.factors(robot, q)


def _kinds(robot: Robot, q: Array, smin: float, threshold: float) -> tuple[str, ...]:
    """Name the singularities near ``q`` for known structures, nearest first.

    Every factor of :func:`singular_factors` below ``threshold`` is named (two
    or three at a double or triple singularity); when σ_min is below the
    threshold but no factor is, the smallest factor is named (det J vanishes
    through it). Empty on regular configurations and for structures without a
    known factorization.
    """
    factors = singular_factors(robot, q)
    if factors is None:
        return ()
    order = sorted(factors, key=lambda k: abs(factors[k]))
    near = tuple(k for k in order if abs(factors[k]) < threshold)
    if not near and smin < threshold:
        near = (order[0],)
    return near
