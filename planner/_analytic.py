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


def planar_2r_ik(l1: float, l2: float, x: float, y: float) -> list[tuple[float, float]]:
    """Return the (θ1, θ2) branches of a planar 2R arm reaching (x, y) [rad].

    Args:
        l1: length of link 1 [m] (> 0).
        l2: length of link 2 [m] (> 0).
        x: tool x in the base frame [m].
        y: tool y in the base frame [m].

    Returns:
        ``[(θ1, θ2) elbow with θ2 ≥ 0, (θ1, θ2) with θ2 ≤ 0]`` (one entry when
        stretched or folded, none when out of reach).
    """
    c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if c2 > 1.0 + 1e-12 or c2 < -1.0 - 1e-12:
        return []
    c2 = min(1.0, max(-1.0, c2))
    t2 = math.acos(c2)
    out = []
    for th2 in (t2, -t2) if t2 > 1e-12 else (t2,):
        th1 = math.atan2(y, x) - math.atan2(l2 * math.sin(th2), l1 + l2 * math.cos(th2))
        out.append((_wrap(th1), th2))
    return out


_MATCH_CACHE: dict[tuple[int, int], tuple[Any, bool]] = {}


def _matches(robot: Any, pattern: tuple[tuple[float | None, ...], ...]) -> bool:
    links = getattr(robot, "links", None)
    key = (id(links), id(pattern))
    hit = _MATCH_CACHE.get(key)
    if hit is not None and hit[0] is links:
        return hit[1]
    ok = _matches_uncached(robot, pattern)
    if len(_MATCH_CACHE) > 64:
        _MATCH_CACHE.clear()
    _MATCH_CACHE[key] = (links, ok)
    return ok


def _matches_uncached(
    robot: Any, pattern: tuple[tuple[float | None, ...], ...]
) -> bool:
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
    if base is not None and base.tobytes() != _I4_BYTES:
        T = np.linalg.solve(base, T)
    if tool is not None and tool.tobytes() != _I4_BYTES:
        T = T @ np.linalg.inv(tool)
    return T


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
    return _wrapped(_elbow(robot, T))


def _elbow(robot: Any, T: Array) -> Array:
    return _to_q(robot, _elbow_rows(robot, T))


def _elbow_rows(robot: Any, T: Array) -> list[list[float]]:
    """Return the DH-angle rows of :func:`elbow_ik` (plain floats, not wrapped)."""
    if not _matches(robot, _ELBOW):
        return []
    L = robot.links
    d1, a2, a3, d6 = L[0].d, L[1].a, L[2].a, L[5].d
    M = _flange_target(robot, T)
    (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz), _ = M.tolist()
    xc, yc, zc = px - d6 * r02, py - d6 * r12, pz - d6 * r22 - d1
    rho = math.hypot(xc, yc)
    phi = math.atan2(yc, xc) if rho > 1e-12 else L[0].theta + L[0].offset
    out: list[list[float]] = []
    for th1, sgn in ((phi, 1.0), (phi + math.pi, -1.0)):
        s1, c1 = math.sin(th1), math.cos(th1)
        for th2, th3 in _planar_signed(a2, a3, sgn * rho, zc):
            # R_0^3 = Rz(θ1) Rx(90°) Rz(θ2 + θ3): columns (c1 c, s1 c, s),
            # (−c1 s, −s1 s, c), (s1, −c1, 0) with c, s of θ2 + θ3; R36 = R03ᵀ R
            s23, c23 = math.sin(th2 + th3), math.cos(th2 + th3)
            u0, u1, u2 = c1 * c23, s1 * c23, s23
            v0, v1, v2 = -c1 * s23, -s1 * s23, c23
            R00 = u0 * r00 + u1 * r10 + u2 * r20
            R02 = u0 * r02 + u1 * r12 + u2 * r22
            R10 = v0 * r00 + v1 * r10 + v2 * r20
            R12 = v0 * r02 + v1 * r12 + v2 * r22
            R20 = s1 * r00 - c1 * r10
            R21 = s1 * r01 - c1 * r11
            c5 = max(-1.0, min(1.0, s1 * r02 - c1 * r12))
            s5 = math.sqrt(max(0.0, 1.0 - c5 * c5))
            if s5 < 1e-9:  # wrist singular: R36 = Rz(θ4 ± θ6); choose θ6 = 0
                th4 = math.atan2(R10, R00)
                out.append([th1, th2, th3, th4, math.atan2(s5, c5), 0.0])
                continue
            for s in (s5, -s5):
                th5 = math.atan2(s, c5)
                th4 = math.atan2(R12 / s, R02 / s)
                th6 = math.atan2(R21 / s, -R20 / s)
                out.append([th1, th2, th3, th4, th5, th6])
    return out


def ur_ik(robot: Any, T: Array) -> list[Array]:
    """Return all closed-form IK branches of a UR-type arm (e.g. ``models.ur5()``).

    Args:
        robot: a Robot whose DH table has the UR pattern (module docstring).
        T: 4x4 target ``T_world_tool``.

    Returns:
        Up to 8 joint vectors (6,) [rad]; empty if unreachable or not a UR table.
    """
    return _wrapped(_ur(robot, T))


def _ur(robot: Any, T: Array) -> Array:
    return _to_q(robot, _ur_rows(robot, T))


def _ur_rows(robot: Any, T: Array) -> list[list[float]]:
    """Return the DH-angle rows of :func:`ur_ik` (plain floats, not wrapped)."""
    if not _matches(robot, _UR):
        return []
    L = robot.links
    d1, a2, a3, d4, d5, d6 = L[0].d, L[1].a, L[2].a, L[3].d, L[4].d, L[5].d
    M = _flange_target(robot, T)
    (x6x, y6x, z6x, px), (x6y, y6y, z6y, py), (x6z, y6z, z6z, pz), _ = M.tolist()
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
            s6, c6 = math.sin(th6), math.cos(th6)
            # z4 = −y5, y5 = s6 x6 + c6 y6 ; x5 = c6 x6 − s6 y6 ; x4 = c5 x5 − s5 z6
            z4x = -(s6 * x6x + c6 * y6x)
            z4y = -(s6 * x6y + c6 * y6y)
            z4z = -(s6 * x6z + c6 * y6z)
            o4x, o4y, o4z = p5x - d5 * z4x, p5y - d5 * z4y, p5z - d5 * z4z
            x = o4x * c1 + o4y * s1
            y = o4z - d1
            x5x, x5y, x5z = (
                c6 * x6x - s6 * y6x,
                c6 * x6y - s6 * y6y,
                c6 * x6z - s6 * y6z,
            )
            x4x = c5 * x5x - s5 * z6x
            x4y = c5 * x5y - s5 * z6y
            x4z = c5 * x5z - s5 * z6z
            th234 = math.atan2(x4z, x4x * c1 + x4y * s1)
            for th2, th3 in _planar_signed(a2, a3, x, y):
                th4 = th234 - th2 - th3
                out.append([th1, th2, th3, th4, th5, th6])
    return out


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
        return _elbow(robot, T)
    if structure == "ur":
        return _ur(robot, T)
    if structure == "planar":
        sols = planar_robot_ik(robot, T)
        return np.array(sols) if sols else np.empty((0, robot.n))
    return np.empty((0, robot.n))


def analytic_seeds(
    robot: Any, T: Array, ref: Array, lo: Array, hi: Array
) -> list[Array]:
    """Return the analytic branches inside [lo, hi], nearest to ``ref`` first.

    Each branch is shifted by whole turns to lie nearest ``ref`` (then into the
    limits where a turn does it); branches outside the limits are dropped.
    """
    Q = _solutions(robot, T)
    if Q.shape[0] == 0:
        return []
    two_pi = 2.0 * math.pi
    Q += two_pi * np.round((ref - Q) * (1.0 / two_pi))
    Q -= two_pi * (Q > hi)
    Q += two_pi * (Q < lo)
    bad = ((Q < lo) | (Q > hi)).any(axis=1)
    if bad.any():
        Q = Q[~bad]
    order = np.argsort(np.abs(Q - ref).sum(axis=1))
    return list(Q[order])


_ROWS = {"elbow_spherical_wrist": _elbow_rows, "ur": _ur_rows}
_PI = math.pi
_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI


def seed_rows(robot: Any, T: Array, ref: Array, lo: Array, hi: Array) -> list[Array]:
    """Return the analytic branches inside [lo, hi], nearest ``ref`` first.

    The same as :func:`analytic_seeds` with fewer array operations (the wrap
    to the nearest turn is one remainder): each branch ``x`` becomes
    ``ref + wrap(x − ref)`` (the turn nearest ``ref``), then one turn in or out
    of the limits where that brings it inside; branches still outside are
    dropped, the rest sorted by their 1-norm distance to ``ref``.
    """
    rows_of = _ROWS.get(getattr(robot, "structure", None))
    if rows_of is None:
        return analytic_seeds(robot, T, ref, lo, hi)
    rows = rows_of(robot, T)
    if not rows:
        return []
    Q = np.array(rows)
    offs = _offsets(robot)
    if offs is not None:
        Q -= offs
    Q -= ref
    Q += math.pi
    np.remainder(Q, _TWO_PI, out=Q)
    Q -= math.pi
    Q += ref
    hi_out = Q > hi
    if hi_out.any():
        Q[hi_out] -= _TWO_PI
    lo_out = Q < lo
    if lo_out.any():
        Q[lo_out] += _TWO_PI
    if hi_out.any() or lo_out.any():
        bad = ((Q < lo) | (Q > hi)).any(axis=1)
        if bad.any():
            Q = Q[~bad]
    dist = np.abs(Q - ref).sum(axis=1)
    return list(Q[dist.argsort(kind="stable")])


def _offsets(robot: Any) -> Array | None:
    offs = [Lk.theta + Lk.offset for Lk in robot.links]
    return np.array(offs) if any(o != 0.0 for o in offs) else None


def _cdist(x: float, r: float) -> float:
    """Return the circular distance |wrap(x − r)| [rad]."""
    return abs((x - r + math.pi) % _TWO_PI - math.pi)


def nearest_branch(
    robot: Any, T: Array, ref: list[float], lo: list[float], hi: list[float]
) -> list[float] | None:
    """Return one closed-form branch near ``ref`` cheaply, or None.

    Instead of all (up to 8) branches, choose each binary branch in turn — the
    shoulder (θ1), then the wrist sign (θ5) for UR or the elbow sign (θ2, θ3)
    for the elbow arm, then the last one — by the circular distance to ``ref``
    of the joints that choice fixes. For a reference near one branch this is
    that branch; otherwise it is some exact solution (not necessarily the
    nearest one, which :func:`seed_rows` finds). The result is the joint vector
    shifted to the turns nearest ``ref``; None if it is outside [lo, hi], the
    target is out of reach, or the robot has no such structure.
    """
    c = _near_consts(robot)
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


_OFFS_CACHE: dict[int, tuple[Any, list[float]]] = {}
_NEAR_CACHE: dict[int, tuple[Any, Any, Any]] = {}


def _near_consts(robot: Any) -> Any:
    """Return (solver, DH offsets, DH lengths) of nearest_branch, or None.

    Cached per robot while its link table (the same object) is unchanged.
    """
    links = getattr(robot, "links", None)
    hit = _NEAR_CACHE.get(id(robot))
    if hit is not None and hit[0] is robot and hit[1] is links:
        return hit[2]
    structure = getattr(robot, "structure", None)
    c = None
    if structure == "ur" and _matches(robot, _UR):
        L = links
        dims = (L[0].d, L[1].a, L[2].a, L[3].d, L[4].d, L[5].d)
        c = (_ur_near_rows, _offs(robot), dims)
    elif structure == "elbow_spherical_wrist" and _matches(robot, _ELBOW):
        L = links
        dims = (L[0].d, L[1].a, L[2].a, L[5].d)
        c = (_elbow_near_rows, _offs(robot), dims)
    if len(_NEAR_CACHE) > 64:
        _NEAR_CACHE.clear()
    _NEAR_CACHE[id(robot)] = (robot, links, c)
    return c


def _offs(robot: Any) -> list[float]:
    links = robot.links
    hit = _OFFS_CACHE.get(id(links))
    if hit is not None and hit[0] is links:
        return hit[1]
    offs = [Lk.theta + Lk.offset for Lk in links]
    if len(_OFFS_CACHE) > 64:
        _OFFS_CACHE.clear()
    _OFFS_CACHE[id(links)] = (links, offs)
    return offs


def _ur_near(robot: Any, T: Array, ref: list[float]) -> list[float] | None:
    if not _matches(robot, _UR):
        return None
    L = robot.links
    dims = (L[0].d, L[1].a, L[2].a, L[3].d, L[4].d, L[5].d)
    return _ur_near_rows(dims, _offs(robot), _flange_target(robot, T), ref)


def _ur_near_rows(
    dims: tuple[float, ...], o: list[float], M: Array, ref: list[float]
) -> list[float] | None:
    """:func:`_ur_near` on the DH lengths, offsets and flange target."""
    r = [x + y for x, y in zip(ref, o, strict=True)]  # reference DH angles
    d1, a2, a3, d4, d5, d6 = dims
    (x6x, y6x, z6x, px), (x6y, y6y, z6y, py), (x6z, y6z, z6z, pz), _ = M.tolist()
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
            s6, c6 = math.sin(th6), math.cos(th6)
            z4x = -(s6 * x6x + c6 * y6x)
            z4y = -(s6 * x6y + c6 * y6y)
            z4z = -(s6 * x6z + c6 * y6z)
            o4x, o4y, o4z = p5x - d5 * z4x, p5y - d5 * z4y, p5z - d5 * z4z
            x = o4x * c1 + o4y * s1
            y = o4z - d1
            x4x = c5 * (c6 * x6x - s6 * y6x) - s5 * z6x
            x4y = c5 * (c6 * x6y - s6 * y6y) - s5 * z6y
            x4z = c5 * (c6 * x6z - s6 * y6z) - s5 * z6z
            th234 = math.atan2(x4z, x4x * c1 + x4y * s1)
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


def _elbow_near(robot: Any, T: Array, ref: list[float]) -> list[float] | None:
    if not _matches(robot, _ELBOW):
        return None
    L = robot.links
    dims = (L[0].d, L[1].a, L[2].a, L[5].d)
    return _elbow_near_rows(dims, _offs(robot), _flange_target(robot, T), ref)


def _elbow_near_rows(
    dims: tuple[float, ...], o: list[float], M: Array, ref: list[float]
) -> list[float] | None:
    """:func:`_elbow_near` on the DH lengths, offsets and flange target."""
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
