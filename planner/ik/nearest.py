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
    spherical_wrist,
    ur_arm_plane,
)
from .panda import panda_dims, panda_near_rows

Array = NDArray[np.float64]

_PI = math.pi
_TWO_PI = 2.0 * math.pi


def near_constants(robot: Any) -> Any:
    """Return (solver, DH offsets, DH lengths, any offset) of :func:`nearest_branch`.

    None for a robot without a UR, elbow/spherical-wrist or Panda DH table.
    """
    structure = getattr(robot, "structure", None)
    L = getattr(robot, "links", None)
    if structure == "ur" and _matches(robot, _UR):
        solver: Any = _ur_near_rows
        dims: tuple[float, ...] = (L[0].d, L[1].a, L[2].a, L[3].d, L[4].d, L[5].d)
    elif structure == "elbow_spherical_wrist" and _matches(robot, _ELBOW):
        solver, dims = _elbow_near_rows, (L[0].d, L[1].a, L[2].a, L[5].d)
    elif structure == "panda" and (pd := panda_dims(robot)) is not None:
        solver, dims = panda_near_rows, pd  # (θ7 = the reference's: planner.ik.panda)
    else:
        return None
    offs = [Lk.theta + Lk.offset for Lk in L]
    return (solver, offs, dims, any(o != 0.0 for o in offs))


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
    near, offs, dims, shifted = c
    if shifted:  # the reference's DH angles
        ref_dh = [x + o for x, o in zip(ref, offs, strict=True)]
        row = near(dims, offs, _flange_target(robot, T), ref_dh)
        if row is not None:
            row = [x - o for x, o in zip(row, offs, strict=True)]
    else:
        row = near(dims, offs, _flange_target(robot, T), ref)
    if row is None:
        return None
    # each joint on the turn nearest ref, then one turn in if that is outside
    out = []
    for x, r, a, b in zip(row, ref, lo, hi, strict=True):
        x = r + ((x - r + _PI) % _TWO_PI - _PI)
        if x > b:
            x -= _TWO_PI
        elif x < a:
            x += _TWO_PI
        if x < a or x > b:
            return None
        out.append(x)
    return out


def _ur_near_rows(
    dims: tuple[float, ...], o: list[float], M: Array, r: list[float]
) -> list[float] | None:
    """The UR branch nearest ``r`` (DH lengths, offsets, flange target, DH ref)."""
    d1, a2, a3, d4, d5, d6 = dims
    r0, r1, r2, r3, r4, r5 = r
    (x6x, y6x, z6x, px), (x6y, y6y, z6y, py), (x6z, y6z, z6z, pz), _ = M.tolist()
    F = (x6x, y6x, z6x, x6y, y6y, z6y, x6z, y6z, z6z)
    p5 = (px - d6 * z6x, py - d6 * z6y, pz - d6 * z6z)
    p5x, p5y = p5[0], p5[1]
    rho = math.hypot(p5x, p5y)
    if rho < abs(d4) - 1e-12:
        return None
    phi = math.atan2(p5y, p5x)
    beta = math.asin(max(-1.0, min(1.0, d4 / rho))) if rho > 0 else 0.0
    ta, tb = phi + beta, phi + _PI - beta
    if abs((ta - r0 + _PI) % _TWO_PI - _PI) > abs((tb - r0 + _PI) % _TWO_PI - _PI):
        ta, tb = tb, ta
    # the nearer shoulder first; the other where the nearer has no solution
    for th1 in (ta, tb):
        s1, c1 = math.sin(th1), math.cos(th1)
        c5 = max(-1.0, min(1.0, z6x * s1 - z6y * c1))
        zx = x6x * s1 - x6y * c1
        zy = y6x * s1 - y6y * c1
        s5 = math.sqrt(max(0.0, 1.0 - c5 * c5))
        if s5 > 1e-9:
            # the wrist signs ±s5, the nearer first
            th5 = math.atan2(s5, c5)
            th6 = math.atan2(-zy / s5, zx / s5)
            th5b = math.atan2(-s5, c5)
            th6b = math.atan2(zy / s5, -zx / s5)
            if abs((th5b - r4 + _PI) % _TWO_PI - _PI) + abs(
                (th6b - r5 + _PI) % _TWO_PI - _PI
            ) < abs((th5 - r4 + _PI) % _TWO_PI - _PI) + abs(
                (th6 - r5 + _PI) % _TWO_PI - _PI
            ):
                wrists = ((-s5, th5b, th6b), (s5, th5, th6))
            else:
                wrists = ((s5, th5, th6), (-s5, th5b, th6b))
        else:
            wrists = ((0.0, math.atan2(0.0, c5), 0.0),)
        for s5, th5, th6 in wrists:
            x, y, th234 = ur_arm_plane(F, p5, d1, d5, c1, s1, c5, s5, th6)
            elbows = _elbows(a2, a3, x, y)
            if elbows is None:
                continue
            th2, th2b, t3 = elbows
            th4 = th234 - th2 - t3
            if th2b is not None:
                th4b = th234 - th2b + t3
                if (
                    abs((th2b - r1 + _PI) % _TWO_PI - _PI)
                    + abs((-t3 - r2 + _PI) % _TWO_PI - _PI)
                    + abs((th4b - r3 + _PI) % _TWO_PI - _PI)
                ) < (
                    abs((th2 - r1 + _PI) % _TWO_PI - _PI)
                    + abs((t3 - r2 + _PI) % _TWO_PI - _PI)
                    + abs((th4 - r3 + _PI) % _TWO_PI - _PI)
                ):
                    return [th1, th2b, -t3, th4b, th5, th6]
            return [th1, th2, t3, th4, th5, th6]
    return None


def _elbow_near_rows(
    dims: tuple[float, ...], o: list[float], M: Array, r: list[float]
) -> list[float] | None:
    """The elbow branch nearest ``r`` (DH lengths, offsets, flange target, DH ref)."""
    d1, a2, a3, d6 = dims
    r0, r1, r2, r3, r4, r5 = r
    *rows, _ = M.tolist()
    (_, _, r02, px), (_, _, r12, py), (_, _, r22, pz) = rows
    xc, yc, zc = px - d6 * r02, py - d6 * r12, pz - d6 * r22 - d1
    rho = math.hypot(xc, yc)
    phi = math.atan2(yc, xc) if rho > 1e-12 else o[0]
    # the shoulder (θ1 = φ reaching forward, φ + π backward), the nearer first,
    # the other where the nearer has no elbow solution
    shoulders = ((phi, rho), (phi + _PI, -rho))
    if abs((phi + _PI - r0 + _PI) % _TWO_PI - _PI) < abs(
        (phi - r0 + _PI) % _TWO_PI - _PI
    ):
        shoulders = ((phi + _PI, -rho), (phi, rho))
    for th1_c, x in shoulders:
        elbows = _elbows(a2, a3, x, zc)
        if elbows is None:
            continue
        th2, th2b, th3 = elbows
        if th2b is not None and abs((th2b - r1 + _PI) % _TWO_PI - _PI) + abs(
            (-th3 - r2 + _PI) % _TWO_PI - _PI
        ) < abs((th2 - r1 + _PI) % _TWO_PI - _PI) + abs(
            (th3 - r2 + _PI) % _TWO_PI - _PI
        ):
            th2, th3 = th2b, -th3
        th1 = th1_c
        break
    else:
        return None
    # the wrist (analytic.spherical_wrist), the nearer sign of s5
    w = spherical_wrist(th1, th2 + th3, rows)
    if len(w) == 2 and _wrist_dist(w[1], r3, r4, r5) < _wrist_dist(w[0], r3, r4, r5):
        return [th1, th2, th3, *w[1]]
    return [th1, th2, th3, *w[0]]


def _wrist_dist(
    w: tuple[float, float, float], r3: float, r4: float, r5: float
) -> float:
    """Circular distance of the wrist angles w = (θ4, θ5, θ6) to (r3, r4, r5)."""
    return (
        abs((w[0] - r3 + _PI) % _TWO_PI - _PI)
        + abs((w[1] - r4 + _PI) % _TWO_PI - _PI)
        + abs((w[2] - r5 + _PI) % _TWO_PI - _PI)
    )


def _elbows(
    a2: float, a3: float, x: float, y: float
) -> tuple[float, float | None, float] | None:
    """The planar 2R pair of :func:`planner.ik.analytic._planar_signed`, or None.

    Returns (θ2 of θ3 = t3, θ2 of θ3 = −t3, t3) with t3 ≥ 0; the second is None
    when t3 = 0 (a single branch). Same arithmetic as ``_planar_signed``.
    """
    c3 = (x * x + y * y - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)
    if c3 > 1.0 + 1e-12 or c3 < -1.0 - 1e-12:
        return None
    t3 = math.acos(min(1.0, max(-1.0, c3)))
    ang, k, h = math.atan2(y, x), a2 + a3 * math.cos(t3), a3 * math.sin(t3)
    th2b = ang - math.atan2(-h, k) if t3 > 1e-12 else None
    return ang - math.atan2(h, k), th2b, t3
