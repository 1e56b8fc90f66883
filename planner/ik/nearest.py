r"""The closed-form IK branch nearest a reference, without computing all branches.

For the UR and elbow/spherical-wrist structures of :mod:`planner.ik.analytic`,
each binary branch choice is made in turn — the shoulder (θ1), then the wrist
sign (θ5) for UR or the elbow sign (θ2, θ3) for the elbow arm, then the last
one — by the circular distance ``|wrap(θ − θ_ref)|`` to the reference of the
joints that the choice fixes (same formulas as the module docstring of
:mod:`planner.ik.analytic`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .analytic import (
    _ELBOW,
    _UR,
    _flange_target,
    _matches,
    _planar_signed,
    ur_arm_plane,
)

Array = NDArray[np.float64]

_PI = math.pi
_TWO_PI = 2.0 * math.pi


def near_constants(robot: Any) -> Any:
    """Return (solver, DH offsets, DH lengths) of :func:`nearest_branch`, or None."""
    structure = getattr(robot, "structure", None)
    L = getattr(robot, "links", None)
    if structure == "ur" and _matches(robot, _UR):
        dims = (L[0].d, L[1].a, L[2].a, L[3].d, L[4].d, L[5].d)
        return (_ur_near_rows, [Lk.theta + Lk.offset for Lk in L], dims)
    if structure == "elbow_spherical_wrist" and _matches(robot, _ELBOW):
        dims = (L[0].d, L[1].a, L[2].a, L[5].d)
        return (_elbow_near_rows, [Lk.theta + Lk.offset for Lk in L], dims)
    return None


def nearest_branch(
    robot: Any,
    T: Array,
    ref: list[float],
    lo: list[float],
    hi: list[float],
    consts: Any = None,
) -> list[float] | None:
    """Return one closed-form branch near ``ref`` cheaply, or None.

    Instead of all (up to 8) branches, choose each binary branch in turn — the
    shoulder (θ1), then the wrist sign (θ5) for UR or the elbow sign (θ2, θ3)
    for the elbow arm, then the last one — by the circular distance to ``ref``
    of the joints that choice fixes. For a reference near one branch this is
    that branch; otherwise it is some exact solution (not necessarily the
    nearest one, which :func:`planner.ik.analytic.analytic_seeds` finds). The
    result is the joint vector shifted to the turns nearest ``ref``; None if it
    is outside [lo, hi], the target is out of reach, or the robot has no such
    structure.

    Args:
        robot: the Robot.
        T: 4x4 target ``T_world_tool``.
        ref: n reference angles [rad].
        lo: n lower joint limits [rad].
        hi: n upper joint limits [rad].
        consts: :func:`near_constants` of the robot (computed when None).

    Returns:
        n joint angles [rad], or None.
    """
    c = near_constants(robot) if consts is None else consts
    if c is None:
        return None
    near, offs, dims = c
    row = near(dims, offs, _flange_target(robot, T), ref)
    if row is None:
        return None
    out = []
    for x, o, r, a, b in zip(row, offs, ref, lo, hi, strict=True):
        x -= o
        x = r + ((x - r + math.pi) % _TWO_PI - math.pi)
        if x > b:
            x -= _TWO_PI
        elif x < a:
            x += _TWO_PI
        if x < a or x > b:
            return None
        out.append(x)
    return out


def _ur_near_rows(
    dims: tuple[float, ...], o: list[float], M: Array, ref: list[float]
) -> list[float] | None:
    """The UR branch nearest ``ref`` (DH lengths, offsets, flange target)."""
    r = [x + y for x, y in zip(ref, o, strict=True)]  # reference DH angles
    d1, a2, a3, d4, d5, d6 = dims
    (x6x, y6x, z6x, px), (x6y, y6y, z6y, py), (x6z, y6z, z6z, pz), _ = M.tolist()
    F = (x6x, y6x, z6x, x6y, y6y, z6y, x6z, y6z, z6z)
    p5x, p5y, p5z = px - d6 * z6x, py - d6 * z6y, pz - d6 * z6z
    rho = math.hypot(p5x, p5y)
    if rho < abs(d4) - 1e-12:
        return None
    phi = math.atan2(p5y, p5x)
    beta = math.asin(max(-1.0, min(1.0, d4 / rho))) if rho > 0 else 0.0
    ta, tb = phi + beta, phi + math.pi - beta
    # the nearer choice first; the other where the nearer has no solution
    for th1 in (
        (ta, tb)
        if abs((ta - r[0] + _PI) % _TWO_PI - _PI)
        <= abs((tb - r[0] + _PI) % _TWO_PI - _PI)
        else (tb, ta)
    ):
        s1, c1 = math.sin(th1), math.cos(th1)
        c5 = max(-1.0, min(1.0, z6x * s1 - z6y * c1))
        zx = x6x * s1 - x6y * c1
        zy = y6x * s1 - y6y * c1
        s5abs = math.sqrt(max(0.0, 1.0 - c5 * c5))
        wrists = []
        if s5abs > 1e-9:
            for s5 in (s5abs, -s5abs):
                th5 = math.atan2(s5, c5)
                th6 = math.atan2(-zy / s5, zx / s5)
                dist = abs((th5 - r[4] + _PI) % _TWO_PI - _PI) + abs(
                    (th6 - r[5] + _PI) % _TWO_PI - _PI
                )
                wrists.append((dist, s5, th5, th6))
            if wrists[1][0] < wrists[0][0]:
                wrists.reverse()
        else:
            wrists.append((0.0, 0.0, math.atan2(0.0, c5), 0.0))
        for _, s5, th5, th6 in wrists:
            x, y, th234 = ur_arm_plane(F, (p5x, p5y, p5z), d1, d5, c1, s1, c5, s5, th6)
            pick = None
            for th2, th3 in _planar_signed(a2, a3, x, y):
                th4 = th234 - th2 - th3
                dist = (
                    abs((th2 - r[1] + _PI) % _TWO_PI - _PI)
                    + abs((th3 - r[2] + _PI) % _TWO_PI - _PI)
                    + abs((th4 - r[3] + _PI) % _TWO_PI - _PI)
                )
                if pick is None or dist < pick[0]:
                    pick = (dist, th2, th3, th4)
            if pick is not None:
                return [th1, pick[1], pick[2], pick[3], th5, th6]
    return None


def _elbow_near_rows(
    dims: tuple[float, ...], o: list[float], M: Array, ref: list[float]
) -> list[float] | None:
    """The elbow branch nearest ``ref`` (DH lengths, offsets, flange target)."""
    r = [x + y for x, y in zip(ref, o, strict=True)]
    d1, a2, a3, d6 = dims
    (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz), _ = M.tolist()
    xc, yc, zc = px - d6 * r02, py - d6 * r12, pz - d6 * r22 - d1
    rho = math.hypot(xc, yc)
    phi = math.atan2(yc, xc) if rho > 1e-12 else o[0]
    shoulders = [(phi, 1.0), (phi + math.pi, -1.0)]
    if abs((phi + math.pi - r[0] + _PI) % _TWO_PI - _PI) < abs(
        (phi - r[0] + _PI) % _TWO_PI - _PI
    ):
        shoulders.reverse()
    pick = None
    th1 = phi
    for th1_c, sgn in shoulders:
        for th2, th3 in _planar_signed(a2, a3, sgn * rho, zc):
            dist = abs((th2 - r[1] + _PI) % _TWO_PI - _PI) + abs(
                (th3 - r[2] + _PI) % _TWO_PI - _PI
            )
            if pick is None or dist < pick[0]:
                pick = (dist, th2, th3)
        if pick is not None:
            th1 = th1_c
            break
    if pick is None:
        return None
    _, th2, th3 = pick
    s1, c1 = math.sin(th1), math.cos(th1)
    s23, c23 = math.sin(th2 + th3), math.cos(th2 + th3)
    u0, u1, u2 = c1 * c23, s1 * c23, s23
    v0, v1, v2 = -c1 * s23, -s1 * s23, c23
    R02 = u0 * r02 + u1 * r12 + u2 * r22
    R12 = v0 * r02 + v1 * r12 + v2 * r22
    R20 = s1 * r00 - c1 * r10
    R21 = s1 * r01 - c1 * r11
    c5 = max(-1.0, min(1.0, s1 * r02 - c1 * r12))
    s5 = math.sqrt(max(0.0, 1.0 - c5 * c5))
    if s5 < 1e-9:
        R00 = u0 * r00 + u1 * r10 + u2 * r20
        R10 = v0 * r00 + v1 * r10 + v2 * r20
        return [th1, th2, th3, math.atan2(R10, R00), math.atan2(s5, c5), 0.0]
    best = None
    for s in (s5, -s5):
        th4 = math.atan2(R12 / s, R02 / s)
        th5 = math.atan2(s, c5)
        th6 = math.atan2(R21 / s, -R20 / s)
        dist = (
            abs((th4 - r[3] + _PI) % _TWO_PI - _PI)
            + abs((th5 - r[4] + _PI) % _TWO_PI - _PI)
            + abs((th6 - r[5] + _PI) % _TWO_PI - _PI)
        )
        if best is None or dist < best[0]:
            best = (dist, th4, th5, th6)
    _, th4, th5, th6 = best  # type: ignore[misc]
    return [th1, th2, th3, th4, th5, th6]
