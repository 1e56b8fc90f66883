"""Singularity measures of a manipulator Jacobian.

``σ_min`` (smallest singular value) measures *how near* a configuration is to a
singularity; the rank of J cannot (J keeps full rank arbitrarily close to one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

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


def singular_factors(robot: Robot, q: Array) -> dict[str, float] | None:
    r"""Return the normalized factors of det J whose zeros are the singularities.

    For a 6-DOF arm, J is singular exactly where ``det J = 0``. Moving the
    reference point of J multiplies it by a unit-determinant block matrix, so
    det J may be taken at the wrist centre, where the structure factors it:

    * ``"elbow_spherical_wrist"`` (Spong's elbow arm): J at the wrist centre is
      block lower-triangular, ``det J = det J11 · det J22`` with
      ``det J22 = det[z3 z4 z5] = s5`` and ``det J11 = a2 a3 s3 (a2 c2 + a3 c23)``:
      ``det J = a2 a3 s3 s5 (a2 c2 + a3 c23)``.
    * ``"puma"``: the wrist centre in frame 1 is
      ``X x1 + Y y1 + d3 z1`` with ``X = a2 c2 + a3 c23 − d4 s23``; the d3 offset
      drops out of ``det J11 = −X · a2 (a3 s3 + d4 c3)``, and ``det J22 = ±s5``.
    * ``"ur"``: ``det J = a2 a3 s3 s5 (a2 c2 + a3 c23 + d5 s234)``.

    (each verified against ``numpy.linalg.det`` of the Jacobian in the tests).
    Factors, normalized to [0, 1] and dimensionless:

    * ``wrist = |s5|`` (axes z3 and z5 aligned);
    * ``elbow = |s3|`` (arm stretched or folded; PUMA:
      ``|a3 s3 + d4 c3| / √(a3² + d4²)``);
    * ``shoulder`` = distance of the wrist centre (UR: of the term
      ``a2 c2 + a3 c23 + d5 s234``) from the first joint axis over the arm's
      length — the wrist centre on z0 (PUMA: on the shoulder-offset cylinder).

    Args:
        robot: a Robot whose ``structure`` is one of the above, with a DH table.
        q: configuration (n,) [rad].

    Returns:
        ``{"wrist": f, "elbow": f, "shoulder": f}`` or None for other structures.
    """
    links = getattr(robot, "links", None)
    structure = getattr(robot, "structure", None)
    if links is None or len(links) != 6 or structure not in ("elbow_spherical_wrist",
                                                              "puma", "ur"):
        return None
    t = [float(q[i]) + links[i].theta + links[i].offset for i in range(6)]
    s3, c3 = math.sin(t[2]), math.cos(t[2])
    c2, c23, s23 = math.cos(t[1]), math.cos(t[1] + t[2]), math.sin(t[1] + t[2])
    a2, a3 = links[1].a, links[2].a
    wrist = abs(math.sin(t[4]))
    if structure == "elbow_spherical_wrist":
        elbow = abs(s3)
        shoulder = abs(a2 * c2 + a3 * c23) / (abs(a2) + abs(a3))
    elif structure == "puma":
        d4 = links[3].d
        arm = math.hypot(a3, d4)
        elbow = abs(a3 * s3 + d4 * c3) / arm
        shoulder = abs(a2 * c2 + a3 * c23 - d4 * s23) / (abs(a2) + arm)
    else:
        d5 = links[4].d
        s234 = math.sin(t[1] + t[2] + t[3])
        elbow = abs(s3)
        shoulder = abs(a2 * c2 + a3 * c23 + d5 * s234) / (abs(a2) + abs(a3) + abs(d5))
    return {"wrist": wrist, "elbow": elbow, "shoulder": shoulder}


def _kind(robot: Robot, q: Array, J: Array, threshold: float) -> Any:
    """Name the singularity for known structures, else None.

    The kind is the smallest factor of :func:`singular_factors`, reported when
    that factor is below ``threshold`` or σ_min is (the configuration is
    singular, and det J vanishes through that factor); None on regular
    configurations and for structures without a known factorization.
    """
    factors = singular_factors(robot, q)
    if factors is None:
        return None
    name = min(factors, key=factors.__getitem__)
    smin = float(np.linalg.svd(J, compute_uv=False)[-1])
    if factors[name] < threshold or smin < threshold:
        return name
    return None
