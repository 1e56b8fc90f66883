r"""Known kinematic structures of 6R arms and the signed factors of their det J.

A 6-joint arm is singular exactly where ``det J = 0``. For some structures det J
factors into a few named terms, each vanishing on one kind of singularity; the
signs of those factors split the joint space into *aspects* (regions that no
singularity-free path leaves). This module recognises such structures from the
robot's kinematics — the joint axes as lines in space, not its name or its
``structure`` tag — so a URDF arm gets the same factors as its DH twin.

**Axes.** At a configuration q, pinocchio's world-frame joint Jacobian gives each
revolute joint's unit axis ``ω_i`` (angular part) and the linear part
``v_i = p_i × ω_i`` for any point ``p_i`` on the axis; ``p_i = ω_i × v_i`` is the
point of the axis nearest the world origin. Joints are 0-based below (joint 2
of the DH tables is index 1).

**Elbow arm with spherical wrist** (Spong's elbow arm, the PUMA with its offsets):
``ω0 ⟂ ω1``, ``ω1 ∥ ω2`` and axes 3, 4, 5 meet in the wrist centre ``c``. Taking J
at ``c`` makes it block lower-triangular (the wrist columns have no linear part),
so ``det J = det J11 · det J22`` with ``J11 = [ω_i × (c − p_i)]_{i<3}`` and
``J22 = [ω3 ω4 ω5]``. Because ``ω1 ∥ ω2``, ``(ω1 × r1) × (ω2 × r2) =
ω1 (ω1 · (r1 × r2))`` and ``r1 × r2 = (p2 − p1) × (c − p2)``, hence

.. math::
    \det J = \underbrace{(c - p_0)\cdot(\omega_1\times\omega_0)}_{\text{shoulder}}
    \;\underbrace{\omega_1\cdot\big((p_2-p_1)\times(c-p_2)\big)}_{\text{elbow}}
    \;\underbrace{\det[\omega_3\,\omega_4\,\omega_5]}_{\text{wrist}} .

The shoulder term is the signed distance of the wrist centre from the plane
through axis 0 spanned by ``ω0`` and ``ω1`` (Spong: the wrist centre on z0; PUMA:
``a2 c2 + a3 c23 − d4 s23``); the elbow term is the sine of the elbow angle
(``s3``; PUMA ``a3 s3 + d4 c3``); the wrist term is ``±s5``. Moving J's reference
point multiplies it by a unit-determinant block matrix, so this is det J at the
tool too. ``"puma"`` is the same family with a shoulder offset (the wrist centre
off the plane through axis 0 normal to ``ω1``).

**UR type** (UR3/5/10 and their e-series): ``ω0 ⟂ ω1``, ``ω1 ∥ ω2 ∥ ω3``,
``ω4 ⟂ ω3`` and ``ω5 ⟂ ω4``, axes 4 and 5 meet in ``w``, no spherical wrist. With
the UR DH table ``det J = a2 a3 s3 s5 (a2 c2 + a3 c23 + d5 s234)`` (checked
against ``numpy.linalg.det`` in the tests); the same three factors, written with
the axes, are: shoulder = signed distance of ``w`` from the plane through axis 0
spanned by ``ω0`` and ``ω1``; elbow = ``ω1 · ((p2 − p1) × (p3 − p2))`` (sine of
the angle between the upper arm and the forearm); wrist = ``(ω3 × ω5) · ω4``
(``sin θ5``: axes 3 and 5 aligned).

Factors are normalized to [−1, 1] (lengths divided by the arm's reach, sines
as they are) and signed: the product of a structure's factors has the sign of
``det J`` times a constant of the arm (+1 or −1), and each factor changes sign
exactly where its singularity is crossed.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

if TYPE_CHECKING:
    from .robot import Robot

Array = NDArray[np.float64]

#: Tolerance of the axis tests: |cos| of "perpendicular", |sin| of "parallel" and
#: distances [m] relative to the arm's reach of "the axes meet".
AXIS_TOL = 1e-6

FactorFn = Callable[
    ["Structure", list[list[float]], list[list[float]]], dict[str, float]
]


@dataclass(frozen=True)
class Structure:
    """A recognised kinematic structure and what its singular factors need.

    Attributes:
        name: ``"ur"``, ``"elbow_spherical_wrist"`` or ``"puma"``.
        kinds: the factor names, ``("shoulder", "elbow", "wrist")``.
        reach: normalization length [m] of the shoulder factor (the sum of the
            arm's link lengths between the axes it spans).
        upper: length [m] of the upper arm (axis 1 to axis 2, normal to ω1).
        fore: length [m] of the forearm (axis 2 to the wrist point, normal to ω1).
        sign: +1 or −1: ``sign(det J) = sign * Π sign(factor)``.
    """

    name: str
    kinds: tuple[str, ...]
    reach: float
    upper: float
    fore: float
    sign: float

    def factors(self, robot: Robot, q: Array) -> dict[str, float]:
        """Return the signed normalized factors of det J at ``q`` (n,) [rad].

        Args:
            robot: the robot this structure was detected on.
            q: configuration (6,).

        Returns:
            ``{"shoulder": f, "elbow": f, "wrist": f}``, each in [−1, 1].
        """
        J = pin.computeJointJacobians(robot.model, robot.data, q).T.tolist()
        w = [c[3:] for c in J]
        p = [_c(c[3:], c[:3]) for c in J]
        return _FACTORS[self.name](self, w, p)


def joint_axes(robot: Robot, q: Array) -> tuple[Array, Array]:
    """Return the joints' unit axes and nearest-to-origin axis points at ``q``.

    Args:
        robot: a robot with revolute joints (prismatic columns give ω = 0).
        q: configuration (n,).

    Returns:
        ``(omega, points)``, each (n, 3), in the world frame [-, m].
    """
    J = pin.computeJointJacobians(robot.model, robot.data, q)
    v, w = J[:3].T, J[3:].T
    return w, _cross(w, v)


def _cross(a: Array, b: Array) -> Array:
    """Cross product over the last axis (cheaper than ``numpy.cross`` for 3-vectors)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _perp(x: Array, axis: Array) -> Array:
    return x - (x @ axis) * axis


def _wrist_centre(w: Array, p: Array, idx: tuple[int, ...]) -> tuple[Array, float]:
    """Least-squares common point of the axes ``idx`` and its largest residual."""
    A = np.zeros((3, 3))
    b = np.zeros(3)
    for i in idx:
        P = np.eye(3) - np.outer(w[i], w[i])
        A += P
        b += P @ p[i]
    c = np.asarray(np.linalg.lstsq(A, b, rcond=None)[0], dtype=np.float64)
    res = max(float(np.linalg.norm(_perp(c - p[i], w[i]))) for i in idx)
    return c, res


V3 = list[float]


def _c(a: V3, b: V3) -> V3:
    return [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]


def _d(a: V3, b: V3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _s(a: V3, b: V3) -> V3:
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def _meet(w: list[V3], p: list[V3], i: int, j: int) -> V3:
    """Return the point of line i nearest line j (their meeting point if they meet)."""
    a, b, r = w[i], w[j], _s(p[j], p[i])
    ab = _d(a, b)
    t = (_d(a, r) - ab * _d(b, r)) / (1.0 - ab * ab)
    return [p[i][0] + t * a[0], p[i][1] + t * a[1], p[i][2] + t * a[2]]


def _arm(
    s: Structure, w: list[V3], p: list[V3], c: V3, elbow_point: V3
) -> tuple[float, float]:
    shoulder = _d(_s(c, p[0]), _c(w[1], w[0])) / s.reach
    e = _d(w[1], _c(_s(p[2], p[1]), _s(elbow_point, p[2])))
    return shoulder, e / (s.upper * s.fore)


def _elbow_factors(s: Structure, w: list[V3], p: list[V3]) -> dict[str, float]:
    c = _meet(w, p, 3, 4)
    shoulder, elbow = _arm(s, w, p, c, c)
    return {"shoulder": shoulder, "elbow": elbow, "wrist": _d(_c(w[3], w[4]), w[5])}


def _ur_factors(s: Structure, w: list[V3], p: list[V3]) -> dict[str, float]:
    c = _meet(w, p, 4, 5)
    # a point of axis 3 in the plane of the arm (axes 1, 2, 3 are parallel)
    shoulder, elbow = _arm(s, w, p, c, p[3])
    return {"shoulder": shoulder, "elbow": elbow, "wrist": _d(_c(w[3], w[5]), w[4])}


_FACTORS: dict[str, FactorFn] = {
    "elbow_spherical_wrist": _elbow_factors,
    "puma": _elbow_factors,
    "ur": _ur_factors,
}


def _parallel(a: Array, b: Array) -> bool:
    return float(np.linalg.norm(_cross(a, b))) < AXIS_TOL


def _perpendicular(a: Array, b: Array) -> bool:
    return abs(float(a @ b)) < AXIS_TOL


def _classify(robot: Robot, q: Array) -> Structure | None:
    """Return the structure seen at one configuration, or None."""
    w, p = joint_axes(robot, q)
    if np.any(np.abs(np.linalg.norm(w, axis=1) - 1.0) > 1e-9):
        return None  # a prismatic (or odd) joint
    if not (_perpendicular(w[0], w[1]) and _parallel(w[1], w[2])):
        return None
    upper = float(np.linalg.norm(_perp(p[2] - p[1], w[1])))
    span = float(np.linalg.norm(np.ptp(p, axis=0))) + 1.0
    c, res = _wrist_centre(w, p, (3, 4, 5))
    if res < AXIS_TOL * span:
        fore = float(np.linalg.norm(_perp(c - p[2], w[1])))
        offset = abs(float((c - p[0]) @ w[1]))
        name = "puma" if offset > AXIS_TOL * span else "elbow_spherical_wrist"
        return _finish(robot, q, name, upper + fore, upper, fore)
    cw, res = _wrist_centre(w, p, (4, 5))
    if (
        _parallel(w[2], w[3])
        and _perpendicular(w[3], w[4])
        and _perpendicular(w[4], w[5])
        and res < AXIS_TOL * span
    ):
        fore = float(np.linalg.norm(_perp(p[3] - p[2], w[1])))
        d5 = float(np.linalg.norm(_perp(cw - p[3], w[1])))
        return _finish(robot, q, "ur", upper + fore + d5, upper, fore)
    return None


def _finish(
    robot: Robot, q: Array, name: str, reach: float, upper: float, fore: float
) -> Structure | None:
    if min(upper, fore) <= 0.0:
        return None
    s = Structure(name, ("shoulder", "elbow", "wrist"), reach, upper, fore, 1.0)
    # sign convention of this arm: compare with det J at a regular configuration
    rng = np.random.default_rng(0)
    lo, hi = robot.sampling_bounds()
    for _ in range(20):
        x = rng.uniform(lo, hi)
        prod = math.prod(s.factors(robot, x).values())
        det = float(np.linalg.det(robot.jacobian(x)))
        if abs(prod) > 1e-3 and abs(det) > 1e-6:
            return Structure(
                name, s.kinds, reach, upper, fore, math.copysign(1, det * prod)
            )
    return None


_CACHE: weakref.WeakKeyDictionary[Any, tuple[int, Structure | None]] = (
    weakref.WeakKeyDictionary()
)


def detect(robot: Robot) -> Structure | None:
    """Return the robot's known structure, recognised from its joint axes.

    The classification is made at two configurations (``default_q`` and a fixed
    generic one) and must agree; it is cached per robot.

    Args:
        robot: any :class:`robots.Robot`.

    Returns:
        The :class:`Structure`, or None (not 6 revolute joints, or no known
        factorization: use the sign of det J or σ_min alone).
    """
    key = id(robot.model)
    hit = _CACHE.get(robot)
    if hit is not None and hit[0] == key:
        return hit[1]
    found: Structure | None = None
    if robot.n == 6 and all(t == "revolute" for t in robot.joint_types):
        lo, hi = robot.sampling_bounds()
        generic = lo + (hi - lo) * np.array([0.31, 0.62, 0.27, 0.71, 0.43, 0.58])
        a = _classify(robot, np.asarray(robot.default_q, dtype=float))
        b = _classify(robot, generic)
        if a is not None and b is not None and a.name == b.name:
            found = a
    _CACHE[robot] = (key, found)
    return found


def signed_factors(robot: Robot, q: Array) -> dict[str, float] | None:
    """Return the signed normalized singular factors at ``q``, or None.

    For a recognised structure (:func:`detect`) the named factors; for other
    6-joint arms ``{"det": det J}`` (the sign of the determinant alone defines
    the aspects); None for arms with n ≠ 6, whose only singularity measure is
    σ_min.
    """
    s = detect(robot)
    if s is not None:
        return s.factors(robot, q)
    if robot.n == 6:
        return {"det": float(np.linalg.det(robot.jacobian(q)))}
    return None
