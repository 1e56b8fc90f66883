r"""Closed-form IK of the Franka Emika Panda with θ7 as the free parameter.

Geometry after He & Liu, "Analytical inverse kinematics for Franka Emika Panda —
a geometrical solver for 7-DOF manipulators with unconventional design", ICCMA
2021; derived here from the modified (Craig) DH table of
:func:`robots.models.panda`, ``T_{i-1,i} = Rx(α_i) Tx(a_i) Rz(θ_i) Tz(d_i)`` with
α = (0, −90°, 90°, 90°, −90°, 90°, 90°), a = (0, 0, 0, a, −a, 0, a7),
d = (d1, 0, d3, 0, d5, 0, 0) (a = 0.0825, a7 = 0.088, d1 = 0.333, d3 = 0.316,
d5 = 0.384 m). The target of DH frame 7 is ``M = base⁻¹ T tool⁻¹`` (axes
x7, y7, z7, origin p7).

1. **Frame 6 from θ7.** ``R_67 = Rx(90°) Rz(θ7)`` gives
   ``x6 = c7 x7 − s7 y7``, ``z6 = s7 x7 + c7 y7`` (``y6 = −z7``) and the wrist
   point ``W = O6 = p7 − a7 x6``; W is also O5 (a6 = d6 = 0), where the axes z5
   and z6 meet at right angles.
2. **Elbow θ4.** Joints 1–3 meet at the shoulder ``S = (0, 0, d1)``. In frame 3
   (S at ``(0, 0, −d3)``, O4 at ``(a, 0, 0)``) the vector S→W is
   ``w3 = (a(1 − c4) − d5 s4, 0, d3 + d5 c4 − a s4)``, so
   ``|W − S|² = 2a² + d3² + d5² + 2(d3 d5 − a²) c4 − 2a(d3 + d5) s4``:
   ``A c4 + B s4 = C`` gives ``θ4 = atan2(B, A) ± acos(C / hypot(A, B))``.
3. **Arm plane (the swivel).** S, O3, O4, W and the axis z5 lie in the plane
   ⟂ z4 = −y3 (frame 3's x–z plane). With ``u = (W − S)/|W − S|`` and the
   in-plane unit ``t = y3 × u``, frame 3's axes are ``x3 = u_x u + u_z t``,
   ``z3 = u_z u − u_x t``, ``y3 = u × t`` (``u_x, u_z`` the components of
   w3/|w3|), and ``z5 = y4 = cβ u + sβ t`` with ``cβ = −s4 u_x + c4 u_z``,
   ``sβ = −s4 u_z − c4 u_x``. The joint-5/6 geometry needs ``z5 · z6 = 0``:
   ``t · g = k = −cβ (u · z6) / sβ`` with ``g = z6 − (z6 · u) u``, so
   ``t = (k/|g|²) g ± √(1 − k²/|g|²) (u × g)/|g|`` (two planes; none when
   ``|k| > |g|``).
4. **Shoulder θ1–θ3.** ``z3 = (c1 s2, s1 s2, c2)`` gives θ2 = ±acos(z3_z) and
   θ1 = atan2(±z3_y, ±z3_x); with ``x2 = (c1 c2, s1 c2, −s2)``,
   ``z2 = (−s1, c1, 0)``, ``θ3 = atan2(z2 · x3, x2 · x3)``. At s2 = 0 only
   θ1 + θ3 is determined: θ1 is taken from the reference.
5. **Wrist θ5, θ6.** ``x4 = c4 x3 + s4 z3``, ``y4 = −s4 x3 + c4 z3``,
   ``z4 = −y3``; in frame 4 ``z6 = (s5, 0, c5)`` and
   ``x6 = (c5 c6, s6, −s5 c6)``: ``θ5 = atan2(z6 · x4, z6 · z4)``,
   ``θ6 = atan2(x6 · y4, c5 (x6 · x4) − s5 (x6 · z4))``.

Up to 2 × 2 × 2 = 8 branches for one θ7. Joint vectors are ``q = θ − offset``;
every branch is exact by construction and is verified by FK by its callers.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .analytic import _flange_target, _is_identity

Array = NDArray[np.float64]

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_TOL = 1e-9
_ALPHA = (0.0, -0.5 * _PI, 0.5 * _PI, 0.5 * _PI, -0.5 * _PI, 0.5 * _PI, 0.5 * _PI)
#: the q7 values [rad] tried after the reference's by :func:`panda_seeds`
Q7_SAMPLES = (0.0, 1.4, -1.4, 2.6, -2.6)
#: below this |sβ|, |g| or |s2| a step of the construction is degenerate
_EPS = 1e-9


def panda_dims(robot: Any) -> tuple[float, ...] | None:
    """Return (d1, d3, a, d5, a7) when the robot has the Panda's DH table, else None.

    Requires ``structure == "panda"``, the modified convention, 7 revolute
    joints and the pattern of the module docstring (any lengths).
    """
    L = getattr(robot, "links", None)
    if (
        getattr(robot, "structure", None) != "panda"
        or L is None
        or len(L) != 7
        or robot.convention != "modified"
        or any(Lk.joint != "revolute" for Lk in L)
    ):
        return None
    a4 = L[3].a
    zero = (L[0].a, L[1].a, L[2].a, L[5].a, L[1].d, L[3].d, L[5].d, L[6].d, L[4].a + a4)
    if any(abs(x) > _TOL for x in zero):
        return None
    if any(
        abs(math.remainder(Lk.alpha - al, _TWO_PI)) > _TOL
        for Lk, al in zip(L, _ALPHA, strict=True)
    ):
        return None
    return (L[0].d, L[2].d, a4, L[4].d, L[6].a)


def _flange(robot: Any, T: Array) -> Array:
    """Return ``base⁻¹ T tool⁻¹`` (the tool's inverse as a rigid transform)."""
    tool = robot.tool
    if tool is None:
        return _flange_target(robot, T)
    R, p = tool[:3, :3], tool[:3, 3]
    inv = np.eye(4)
    inv[:3, :3] = R.T
    inv[:3, 3] = -R.T.dot(p)
    base = robot.base
    if base is not None and not _is_identity(base):
        T = np.linalg.solve(base, T)
    return T.dot(inv)


def _wrist(dims: tuple[float, ...], M: Array, th7: float) -> tuple[Any, ...]:
    """Step 1: (W − S, x6, z6) as float tuples."""
    d1, _, _, _, a7 = dims
    (x0, y0, _, px), (x1, y1, _, py), (x2, y2, _, pz), _ = M.tolist()
    c7, s7 = math.cos(th7), math.sin(th7)
    x6 = (c7 * x0 - s7 * y0, c7 * x1 - s7 * y1, c7 * x2 - s7 * y2)
    z6 = (s7 * x0 + c7 * y0, s7 * x1 + c7 * y1, s7 * x2 + c7 * y2)
    v = (px - a7 * x6[0], py - a7 * x6[1], pz - a7 * x6[2] - d1)
    return v, x6, z6


def _elbow(dims: tuple[float, ...], L2: float) -> tuple[float, ...]:
    """Step 2: the θ4 values (0 or 2) of ``|W − S|² = L2``."""
    _, d3, a, d5, _ = dims
    A, B = 2.0 * (d3 * d5 - a * a), -2.0 * a * (d3 + d5)
    rho = (L2 - 2.0 * a * a - d3 * d3 - d5 * d5) / math.hypot(A, B)
    if rho > 1.0 + 1e-12 or rho < -1.0 - 1e-12:
        return ()
    phi, g = math.atan2(B, A), math.acos(max(-1.0, min(1.0, rho)))
    return (phi + g, phi - g) if g > 1e-12 else (phi,)


def _planes(dims: tuple[float, ...], th4: float, v: Any, L: float, z6: Any) -> list:
    """Step 3: frame 3's axes (x3, y3, z3) for each arm plane (0 to 2)."""
    _, d3, a, d5, _ = dims
    c4, s4 = math.cos(th4), math.sin(th4)
    ux3, uz3 = (a * (1.0 - c4) - d5 * s4) / L, (d3 + d5 * c4 - a * s4) / L
    cb, sb = -s4 * ux3 + c4 * uz3, -s4 * uz3 - c4 * ux3
    u0, u1, u2 = v[0] / L, v[1] / L, v[2] / L
    uz = u0 * z6[0] + u1 * z6[1] + u2 * z6[2]
    g0, g1, g2 = z6[0] - uz * u0, z6[1] - uz * u1, z6[2] - uz * u2
    gn2 = g0 * g0 + g1 * g1 + g2 * g2
    if abs(sb) < _EPS or gn2 < _EPS * _EPS:
        return []
    k = -cb * uz / sb
    r = 1.0 - k * k / gn2
    if r < -1e-12:
        return []
    gn = math.sqrt(gn2)
    p, h = k / gn2, math.sqrt(max(0.0, r)) / gn
    # u × g
    e0, e1, e2 = u1 * g2 - u2 * g1, u2 * g0 - u0 * g2, u0 * g1 - u1 * g0
    out = []
    for sg in (h, -h) if h > 0.0 else (0.0,):
        t0, t1, t2 = p * g0 + sg * e0, p * g1 + sg * e1, p * g2 + sg * e2
        x3 = (ux3 * u0 + uz3 * t0, ux3 * u1 + uz3 * t1, ux3 * u2 + uz3 * t2)
        z3 = (uz3 * u0 - ux3 * t0, uz3 * u1 - ux3 * t1, uz3 * u2 - ux3 * t2)
        y3 = (u1 * t2 - u2 * t1, u2 * t0 - u0 * t2, u0 * t1 - u1 * t0)
        out.append((x3, y3, z3))
    return out


def _shoulders(x3: Any, z3: Any, ref1: float) -> list[tuple[float, float, float]]:
    """Step 4: (θ1, θ2, θ3) for both signs of s2 (one at s2 = 0: θ1 = ref1)."""
    c2 = max(-1.0, min(1.0, z3[2]))
    s2 = math.sqrt(max(0.0, 1.0 - c2 * c2))
    out = []
    for sg in (1.0, -1.0) if s2 > _EPS else (0.0,):
        th1 = math.atan2(sg * z3[1], sg * z3[0]) if sg else ref1
        th2 = math.atan2(sg * s2, c2)
        c1, s1, cc2, ss2 = math.cos(th1), math.sin(th1), c2, sg * s2
        cx = c1 * cc2 * x3[0] + s1 * cc2 * x3[1] - ss2 * x3[2]
        sx = -s1 * x3[0] + c1 * x3[1]
        out.append((th1, th2, math.atan2(sx, cx)))
    return out


def _forearm(
    x3: Any, y3: Any, z3: Any, th4: float, x6: Any, z6: Any
) -> tuple[float, float]:
    """Step 5: (θ5, θ6)."""
    c4, s4 = math.cos(th4), math.sin(th4)
    x4 = [c4 * a + s4 * b for a, b in zip(x3, z3, strict=True)]
    y4 = [c4 * b - s4 * a for a, b in zip(x3, z3, strict=True)]
    zx = z6[0] * x4[0] + z6[1] * x4[1] + z6[2] * x4[2]
    zz = -(z6[0] * y3[0] + z6[1] * y3[1] + z6[2] * y3[2])
    th5 = math.atan2(zx, zz)
    c5, s5 = math.cos(th5), math.sin(th5)
    xx = x6[0] * x4[0] + x6[1] * x4[1] + x6[2] * x4[2]
    xy = x6[0] * y4[0] + x6[1] * y4[1] + x6[2] * y4[2]
    xz = -(x6[0] * y3[0] + x6[1] * y3[1] + x6[2] * y3[2])
    return th5, math.atan2(xy, c5 * xx - s5 * xz)


def panda_rows(
    dims: tuple[float, ...], M: Array, th7: float, ref1: float = 0.0
) -> list[list[float]]:
    """Return every DH-angle row (θ1..θ7) of flange target M for the given θ7.

    Args:
        dims: (d1, d3, a, d5, a7) of :func:`panda_dims` [m].
        M: 4x4 target of DH frame 7 in DH frame 0 (``base⁻¹ T tool⁻¹``).
        th7: the DH angle θ7 [rad].
        ref1: θ1 [rad] where the shoulder is singular (s2 = 0).

    Returns:
        up to 8 rows of 7 DH angles [rad], each in (−π, π] (θ7 as given).
    """
    inf = [math.inf] * 7
    return _limited(dims, [0.0] * 7, M, th7, [-x for x in inf], inf, ref1)


def _turn(x: float, o: float, a: float, b: float) -> float | None:
    """Joint value of DH angle x (offset o) in [a, b] by whole turns, else None."""
    x = math.remainder(x - o, _TWO_PI)
    if x < a:
        x += _TWO_PI
    elif x > b:
        x -= _TWO_PI
    return x if a <= x <= b else None


def _limited(
    dims: tuple[float, ...],
    offs: list[float],
    M: Array,
    q7: float,
    lo: list[float],
    hi: list[float],
    ref1: float | None = None,
) -> list[list[float]]:
    """The joint rows for joint-7 value q7 inside [lo, hi] (each joint by turns).

    Joints are checked as soon as they are known (θ4, then θ5, θ6, then θ1–θ3),
    so a rejected elbow or plane costs no further work. ``ref1``: θ1 at a
    singular shoulder (default: the one of q1 = 0).
    """
    o0, o1, o2, o3, o4, o5, o6 = offs
    th7 = q7 + o6
    v, x6, z6 = _wrist(dims, M, th7)
    L2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    L = math.sqrt(L2)
    r1 = o0 if ref1 is None else ref1
    out = []
    for th4 in _elbow(dims, L2):
        j4 = _turn(th4, o3, lo[3], hi[3])
        if j4 is None:
            continue
        for x3, y3, z3 in _planes(dims, th4, v, L, z6):
            th5, th6 = _forearm(x3, y3, z3, th4, x6, z6)
            j5, j6 = _turn(th5, o4, lo[4], hi[4]), _turn(th6, o5, lo[5], hi[5])
            if j5 is None or j6 is None:
                continue
            for th1, th2, th3 in _shoulders(x3, z3, r1):
                j1 = _turn(th1, o0, lo[0], hi[0])
                j2 = _turn(th2, o1, lo[1], hi[1])
                j3 = _turn(th3, o2, lo[2], hi[2])
                if j1 is not None and j2 is not None and j3 is not None:
                    out.append([j1, j2, j3, j4, j5, j6, q7])
    return out


def _dist(x: float, r: float) -> float:
    return abs((x - r + _PI) % _TWO_PI - _PI)


def panda_near_rows(
    dims: tuple[float, ...], o: list[float], M: Array, r: list[float]
) -> list[float] | None:
    """The Panda branch with θ7 = r[6] nearest ``r`` (DH angles), or None.

    Same call form as the solvers of :func:`planner.ik.nearest.near_constants`:
    the θ4 nearest r[3] first (the other where it has no arm plane), then the
    arm plane and the sign of s2 by the circular distance of (θ1, θ2, θ3).
    """
    r0, r1, r2, r3 = r[0], r[1], r[2], r[3]
    th7 = r[6]
    v, x6, z6 = _wrist(dims, M, th7)
    L2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    L = math.sqrt(L2)
    elbows = _elbow(dims, L2)
    if len(elbows) == 2 and _dist(elbows[1], r3) < _dist(elbows[0], r3):
        elbows = (elbows[1], elbows[0])
    for th4 in elbows:
        best, best_d = None, math.inf
        for frame in _planes(dims, th4, v, L, z6):
            for th123 in _shoulders(frame[0], frame[2], r0):
                d = _dist(th123[0], r0) + _dist(th123[1], r1) + _dist(th123[2], r2)
                if d < best_d:
                    best, best_d = (frame, th123), d
        if best is not None:
            (x3, y3, z3), th123 = best
            return [*th123, th4, *_forearm(x3, y3, z3, th4, x6, z6), th7]
    return None


def panda_ik(robot: Any, T: Array, q7: float) -> list[Array]:
    """Return every closed-form IK branch of a Panda-structured robot with ``q7`` fixed.

    Args:
        robot: a Robot with the Panda DH table (:func:`panda_dims`).
        T: 4x4 target ``T_world_tool``.
        q7: the joint-7 angle [rad].

    Returns:
        up to 8 (7,) joint vectors [rad] inside ``robot.qlim`` (each joint on
        its turn inside the limits nearest (−π, π]), ``q[6] == q7``; [] when the
        target is out of reach for this q7 or the robot is not a Panda.
    """
    dims = panda_dims(robot)
    if dims is None:
        return []
    lim = robot.qlim
    M = _flange(robot, np.asarray(T, dtype=float))
    offs = [Lk.theta + Lk.offset for Lk in robot.links]
    return [
        np.array(q)
        for q in _limited(dims, offs, M, q7, lim[:, 0].tolist(), lim[:, 1].tolist())
    ]


def panda_seeds(
    robot: Any, T: Array, ref: Array, lo: Array, hi: Array, near: Any = None
) -> Iterator[Array]:
    """Yield the branches of :func:`panda_ik`: q7 = ref[6] first, then q7 samples.

    Same call form as :func:`planner.ik.analytic.analytic_seeds` (a lazy
    sequence: the caller stops at the first that converges). For each q7 in
    ``(ref[6], *Q7_SAMPLES)`` (the samples clipped to [lo[6], hi[6]]), the
    branches inside [lo, hi] nearest ``ref`` (1-norm) first. ``near``: the
    robot's :func:`planner.ik.nearest.near_constants` (its DH offsets and
    lengths), computed here when None.
    """
    if near is None:
        dims = panda_dims(robot)
        offs = [Lk.theta + Lk.offset for Lk in robot.links]
    else:
        _, offs, dims, _ = near
    if dims is None:
        return
    M = _flange(robot, T)
    lo_l, hi_l, r = lo.tolist(), hi.tolist(), ref.tolist()
    seen: list[float] = []
    for q7 in (r[6], *Q7_SAMPLES):
        q7 = min(max(q7, lo_l[6]), hi_l[6])
        if any(abs(q7 - s) < 1e-3 for s in seen):
            continue
        seen.append(q7)
        Q = _limited(dims, offs, M, q7, lo_l, hi_l)
        Q.sort(key=lambda q: sum(abs(a - b) for a, b in zip(q, r, strict=True)))
        for q in Q:
            yield np.array(q)
