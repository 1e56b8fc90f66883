r"""Closed-form IK of known structures, used to seed :func:`planner.ik`.

All functions return *every* branch (a list of joint vectors, possibly empty when
the target is out of reach); the numeric solver refines the branch nearest its
reference, so the branch choice is deterministic.

* planar 2R (law of cosines): ``x = l1 c1 + l2 c12``, ``y = l1 s1 + l2 s12`` give
  ``c2 = (x² + y² − l1² − l2²) / (2 l1 l2)``, ``θ2 = ±acos(c2)`` (elbow down/up)
  and ``θ1 = atan2(y, x) − atan2(l2 s2, l1 + l2 c2)``.
* elbow arm with spherical wrist (Spong §5.2, kinematic decoupling), DH
  ``(0, 90°, d1, θ1), (a2, 0, 0, θ2), (a3, 0, 0, θ3), (0, −90°, 0, θ4),
  (0, 90°, 0, θ5), (0, 0, d6, θ6)``: the wrist centre ``o_c = o − d6 R z`` is the
  origin of frame 3, ``o_c = (c1 r, s1 r, d1 + h)`` with ``r = a2 c2 + a3 c23``,
  ``h = a2 s2 + a3 s23``; so θ1 = atan2(y_c, x_c) (r > 0) or that + π (r < 0), θ3
  from the law of cosines (two signs), θ2 from the planar 2R formula, and
  ``R_3^6 = (R_0^3)ᵀ R`` is the ZYZ Euler matrix with ``r13 = c4 s5``,
  ``r23 = s4 s5``, ``r33 = c5``, ``r31 = −s5 c6``, ``r32 = s5 s6`` (two signs of
  s5): up to 8 solutions.
* UR-type arm, DH ``(0, 90°, d1), (a2, 0, 0), (a3, 0, 0), (0, 90°, d4),
  (0, −90°, d5), (0, 0, d6)``: with ``p5 = o − d6 z6`` and ``z1 = (s1, −c1, 0)``,
  ``p5 · z1 = d4`` gives θ1 (two), ``z6 · z1 = c5`` gives θ5 (two), z1 in the
  tool frame is ``(s5 c6, −s5 s6, c5)`` giving θ6; then ``z4 = −(s6 x6 + c6 y6)``,
  ``o4 = p5 − d5 z4`` and the planar 2R formula in frame 1 give θ2, θ3 (two), and
  ``x4 = c5 x5 − s5 z6`` gives θ2 + θ3 + θ4: up to 8 solutions.

Each returned vector is the joint vector ``q`` (``θ_i − theta_i − offset_i``),
angles in (−π, π]. At the wrist singularity (s5 = 0) only θ4 + θ6 (elbow) or
θ6 (UR, chosen 0) is determined; one representative is returned.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

_HALF_PI = 0.5 * math.pi
_TWO_PI = 2.0 * math.pi
_TOL = 1e-9
_I4_BYTES = np.eye(4).tobytes()
_ELBOW = (
    (0.0, _HALF_PI, None),
    (None, 0.0, 0.0),
    (None, 0.0, 0.0),
    (0.0, -_HALF_PI, 0.0),
    (0.0, _HALF_PI, 0.0),
    (0.0, 0.0, None),
)
_UR = (
    (0.0, _HALF_PI, None),
    (None, 0.0, 0.0),
    (None, 0.0, 0.0),
    (0.0, _HALF_PI, None),
    (0.0, -_HALF_PI, None),
    (0.0, 0.0, None),
)


def _wrap(x: float) -> float:
    return math.atan2(math.sin(x), math.cos(x))


def _matches(robot: Any, pattern: tuple[tuple[float | None, ...], ...]) -> bool:
    links = getattr(robot, "links", None)
    if (
        links is None
        or len(links) != len(pattern)
        or robot.convention != "standard"
        or any(L.joint != "revolute" for L in links)
    ):
        return False
    for L, (a, alpha, d) in zip(links, pattern, strict=True):
        if a is not None and abs(L.a - a) > _TOL:
            return False
        if abs(_wrap(L.alpha - alpha)) > _TOL:
            return False
        if d is not None and abs(L.d - d) > _TOL:
            return False
    return True


def _flange_target(robot: Any, T: Array) -> Array:
    """Return the target of the last DH frame in DH frame 0: base⁻¹ T tool⁻¹."""
    base, tool = robot.base, robot.tool
    if base is not None and not _is_identity(base):
        T = np.linalg.solve(base, T)
    if tool is not None and not _is_identity(tool):
        T = T @ np.linalg.inv(tool)
    return T


def _is_identity(T: Array) -> bool:
    return T.tobytes() == _I4_BYTES


def _to_q(robot: Any, thetas: list[list[float]]) -> Array:
    """Return the (m, n) joint vectors of DH angle rows (q = θ − theta − offset).

    Not wrapped: :func:`analytic_seeds` shifts them by turns; the public
    functions wrap to (−π, π].
    """
    if not thetas:
        return np.empty((0, len(robot.links)))
    q = np.array(thetas)
    if any(L.theta + L.offset != 0.0 for L in robot.links):
        q -= np.array([L.theta + L.offset for L in robot.links])
    return q


def _wrapped(Q: Array) -> list[Array]:
    return list(np.arctan2(np.sin(Q), np.cos(Q)))


def elbow_ik(robot: Any, T: Array) -> list[Array]:
    """Return all closed-form IK branches of an elbow arm with spherical wrist.

    Args:
        robot: a Robot whose DH table has the elbow/spherical-wrist pattern (see
            the module docstring), e.g. ``robots.models.elbow_6dof()``.
        T: 4x4 target ``T_world_tool``.

    Returns:
        Up to 8 joint vectors (6,) [rad]; empty if unreachable or if the table does
        not have this structure.
    """
    return _wrapped(_to_q(robot, _elbow_rows(robot, T)))


def _elbow_rows(robot: Any, T: Array) -> list[list[float]]:
    """Return the DH-angle rows of :func:`elbow_ik` (plain floats, not wrapped)."""
    if not _matches(robot, _ELBOW):
        return []
    L = robot.links
    d1, a2, a3, d6 = L[0].d, L[1].a, L[2].a, L[5].d
    M = _flange_target(robot, T)
    *rows, _ = M.tolist()
    (_, _, r02, px), (_, _, r12, py), (_, _, r22, pz) = rows
    xc, yc, zc = px - d6 * r02, py - d6 * r12, pz - d6 * r22 - d1
    rho = math.hypot(xc, yc)
    phi = math.atan2(yc, xc) if rho > 1e-12 else L[0].theta + L[0].offset
    out: list[list[float]] = []
    for th1, sgn in ((phi, 1.0), (phi + math.pi, -1.0)):
        for th2, th3 in _planar_signed(a2, a3, sgn * rho, zc):
            for wrist in spherical_wrist(th1, th2 + th3, rows):
                out.append([th1, th2, th3, *wrist])
    return out


def spherical_wrist(
    th1: float, th23: float, rows: Any
) -> list[tuple[float, float, float]]:
    """(θ4, θ5, θ6) of the elbow arm's wrist for the arm angles θ1 and θ2 + θ3.

    ``R_0^3 = Rz(θ1) Rx(90°) Rz(θ2 + θ3)`` has the columns ``(c1 c, s1 c, s)``,
    ``(−c1 s, −s1 s, c)``, ``(s1, −c1, 0)`` (c, s of θ2 + θ3), and the wrist
    solves ``R_3^6 = R_0^3ᵀ R`` (ZYZ-type: ``c5 = R_3^6[2, 2]``).

    Args:
        th1: θ1 [rad].
        th23: θ2 + θ3 [rad].
        rows: the first three rows of the flange target M (as lists).

    Returns:
        both signs of s5 (+s5 first); one triple with θ6 = 0 at a wrist
        singularity (s5 < 1e-9: only θ4 ± θ6 is determined).
    """
    (r00, r01, r02, *_), (r10, r11, r12, *_), (r20, _, r22, *_) = rows
    s1, c1 = math.sin(th1), math.cos(th1)
    s23, c23 = math.sin(th23), math.cos(th23)
    u0, u1, u2 = c1 * c23, s1 * c23, s23
    v0, v1, v2 = -c1 * s23, -s1 * s23, c23
    c5 = max(-1.0, min(1.0, s1 * r02 - c1 * r12))
    s5 = math.sqrt(max(0.0, 1.0 - c5 * c5))
    if s5 < 1e-9:  # wrist singular: R36 = Rz(θ4 ± θ6); choose θ6 = 0
        R00 = u0 * r00 + u1 * r10 + u2 * r20
        R10 = v0 * r00 + v1 * r10 + v2 * r20
        return [(math.atan2(R10, R00), math.atan2(s5, c5), 0.0)]
    R02 = u0 * r02 + u1 * r12 + u2 * r22
    R12 = v0 * r02 + v1 * r12 + v2 * r22
    R20 = s1 * r00 - c1 * r10
    R21 = s1 * r01 - c1 * r11
    return [
        (math.atan2(R12 / s, R02 / s), math.atan2(s, c5), math.atan2(R21 / s, -R20 / s))
        for s in (s5, -s5)
    ]


def ur_ik(robot: Any, T: Array) -> list[Array]:
    """Return all closed-form IK branches of a UR-type arm (e.g. ``models.ur5()``).

    Args:
        robot: a Robot whose DH table has the UR pattern (module docstring).
        T: 4x4 target ``T_world_tool``.

    Returns:
        Up to 8 joint vectors (6,) [rad]; empty if unreachable or not a UR table.
    """
    return _wrapped(_to_q(robot, _ur_rows(robot, T)))


def _ur_rows(robot: Any, T: Array) -> list[list[float]]:
    """Return the DH-angle rows of :func:`ur_ik` (plain floats, not wrapped)."""
    if not _matches(robot, _UR):
        return []
    L = robot.links
    d1, a2, a3, d4, d5, d6 = L[0].d, L[1].a, L[2].a, L[3].d, L[4].d, L[5].d
    M = _flange_target(robot, T)
    (x6x, y6x, z6x, px), (x6y, y6y, z6y, py), (x6z, y6z, z6z, pz), _ = M.tolist()
    F = (x6x, y6x, z6x, x6y, y6y, z6y, x6z, y6z, z6z)
    p5x, p5y, p5z = px - d6 * z6x, py - d6 * z6y, pz - d6 * z6z
    rho = math.hypot(p5x, p5y)
    if rho < abs(d4) - 1e-12:
        return []
    phi = math.atan2(p5y, p5x)
    beta = math.asin(max(-1.0, min(1.0, d4 / rho))) if rho > 0 else 0.0
    out: list[list[float]] = []
    for th1 in (phi + beta, phi + math.pi - beta):
        s1, c1 = math.sin(th1), math.cos(th1)
        c5 = max(-1.0, min(1.0, z6x * s1 - z6y * c1))
        # z1 in the tool frame: (x6·z1, y6·z1) = (s5 c6, −s5 s6)
        zx = x6x * s1 - x6y * c1
        zy = y6x * s1 - y6y * c1
        s5abs = math.sqrt(max(0.0, 1.0 - c5 * c5))
        for s5 in (s5abs, -s5abs) if s5abs > 1e-9 else (0.0,):
            th5 = math.atan2(s5, c5)
            th6 = math.atan2(-zy / s5, zx / s5) if s5 != 0.0 else 0.0
            x, y, th234 = ur_arm_plane(F, (p5x, p5y, p5z), d1, d5, c1, s1, c5, s5, th6)
            for th2, th3 in _planar_signed(a2, a3, x, y):
                th4 = th234 - th2 - th3
                out.append([th1, th2, th3, th4, th5, th6])
    return out


def ur_arm_plane(
    F: tuple[float, ...],
    p5: tuple[float, float, float],
    d1: float,
    d5: float,
    c1: float,
    s1: float,
    c5: float,
    s5: float,
    th6: float,
) -> tuple[float, float, float]:
    """Return (x, y, θ2 + θ3 + θ4) of the UR arm plane for θ1, θ5, θ6.

    ``F`` is the flange rotation ``(x6, y6, z6)`` row-major, ``p5`` the wrist
    point; ``z4 = −(s6 x6 + c6 y6)``, ``o4 = p5 − d5 z4``, ``(x, y)`` is o4 in
    frame 1's plane and ``x4 = c5 x5 − s5 z6`` with ``x5 = c6 x6 − s6 y6``
    gives θ2 + θ3 + θ4.
    """
    x6x, y6x, z6x, x6y, y6y, z6y, x6z, y6z, z6z = F
    s6, c6 = math.sin(th6), math.cos(th6)
    z4x = -(s6 * x6x + c6 * y6x)
    z4y = -(s6 * x6y + c6 * y6y)
    z4z = -(s6 * x6z + c6 * y6z)
    o4x, o4y, o4z = p5[0] - d5 * z4x, p5[1] - d5 * z4y, p5[2] - d5 * z4z
    x4x = c5 * (c6 * x6x - s6 * y6x) - s5 * z6x
    x4y = c5 * (c6 * x6y - s6 * y6y) - s5 * z6y
    x4z = c5 * (c6 * x6z - s6 * y6z) - s5 * z6z
    th234 = math.atan2(x4z, x4x * c1 + x4y * s1)
    return o4x * c1 + o4y * s1, o4z - d1, th234


def _planar_signed(
    a2: float, a3: float, x: float, y: float
) -> list[tuple[float, float]]:
    """Planar 2R branches for link lengths of either sign (UR has a2, a3 < 0)."""
    c3 = (x * x + y * y - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)
    if c3 > 1.0 + 1e-12 or c3 < -1.0 - 1e-12:
        return []
    c3 = min(1.0, max(-1.0, c3))
    t3 = math.acos(c3)
    out = []
    for th3 in (t3, -t3) if t3 > 1e-12 else (t3,):
        th2 = math.atan2(y, x) - math.atan2(a3 * math.sin(th3), a2 + a3 * math.cos(th3))
        out.append((th2, th3))
    return out


def planar_robot_ik(robot: Any, T: Array) -> list[Array]:
    """Return the closed-form branches of a planar 2R Robot (tool x, y only)."""
    links = getattr(robot, "links", None)
    if (
        links is None
        or len(links) != 2
        or robot.convention != "standard"
        or any(
            Lk.joint != "revolute" or abs(Lk.alpha) > _TOL or abs(Lk.d) > _TOL
            for Lk in links
        )
    ):
        return []
    M = _flange_target(robot, T)
    return _wrapped(
        _to_q(
            robot,
            [
                list(b)
                for b in _planar_signed(
                    links[0].a, links[1].a, float(M[0, 3]), float(M[1, 3])
                )
            ],
        )
    )


def analytic_solutions(robot: Any, T: Array) -> list[Array]:
    """Return all closed-form branches for the robot's structure ([] if none).

    Angles are wrapped to (−π, π] (not checked against the joint limits).
    """
    return _wrapped(_solutions(robot, T))


def _solutions(robot: Any, T: Array) -> Array:
    structure = getattr(robot, "structure", None)
    if structure == "elbow_spherical_wrist":
        return _to_q(robot, _elbow_rows(robot, T))
    if structure == "ur":
        return _to_q(robot, _ur_rows(robot, T))
    if structure == "planar":
        sols = planar_robot_ik(robot, T)
        return np.array(sols) if sols else np.empty((0, robot.n))
    return np.empty((0, robot.n))


def analytic_seeds(
    robot: Any, T: Array, ref: Array, lo: Array, hi: Array
) -> list[Array]:
    """Return the analytic branches inside [lo, hi], nearest ``ref`` first.

    Each branch ``x`` becomes ``ref + wrap(x − ref)`` (the turn nearest ``ref``),
    then one turn in or out of the limits where that brings it inside; branches
    still outside are dropped, the rest sorted by their 1-norm distance to
    ``ref`` (stable: ties keep the closed form's order).

    Args:
        robot: the Robot (a structure with a closed form, else no branches).
        T: 4x4 target ``T_world_tool``.
        ref: (n,) reference configuration [rad].
        lo: (n,) lower joint limits [rad].
        hi: (n,) upper joint limits [rad].

    Returns:
        The (n,) branches.
    """
    Q = _solutions(robot, T)
    if Q.shape[0] == 0:
        return []
    Q -= ref
    Q += math.pi
    np.remainder(Q, _TWO_PI, out=Q)
    Q -= math.pi
    Q += ref
    hi_out = Q > hi
    Q[hi_out] -= _TWO_PI
    lo_out = Q < lo
    Q[lo_out] += _TWO_PI
    bad = ((Q < lo) | (Q > hi)).any(axis=1)
    if bad.any():
        Q = Q[~bad]
    dist = np.abs(Q - ref).sum(axis=1)
    return list(Q[dist.argsort(kind="stable")])
