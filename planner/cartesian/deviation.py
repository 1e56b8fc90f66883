r"""How far the tool on a joint spline leaves its Cartesian path.

The joint spline ``q(u)`` through the IK samples is exact at its knots; between
them the tool ``fk(q(u))`` may leave the line or arc. For a tool pose
``(p, R)`` the deviation is the distance ``‖p − p(s*)‖`` to the nearest path
point ``s*`` (closed form: the projection on the line, the in-plane angle on the
circle; see :meth:`LinePath.nearest <planner.cartesian.geometry.LinePath.nearest>`)
and the rotation angle ``‖log(Rᵀ R(s*))‖`` from the path orientation there.
``s*`` is searched only among the parameters of the piece and its two
neighbours, which can only overestimate the distance.

All points of one measurement are evaluated at once: one spline evaluation, one
FK per point, vectorised path geometry. The maximum over a piece is located by
sampling every piece, then refined by a vectorised golden-section search
(Kiefer 1953) around the worst points.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..spline import JointPath
from .geometry import rot_angles

Array = NDArray[np.float64]

#: Golden-section iterations of the refinement: the bracket of width 2h (two
#: sample spacings) shrinks to 2h·0.618²⁰ ≈ 1.3e-4 h, so the located maximum is
#: low by ≈ ½|f″|δ² ≈ 1e-8 of the value for a bump of width h.
GOLDEN_ITERATIONS = 20


def golden_min(f: Callable[[Array], Array], a: Array, b: Array, iters: int) -> Array:
    """Vectorised golden-section minimisation of ``f`` (elementwise) on [a, b].

    Args:
        f: (m,) → (m,) objective, evaluated elementwise.
        a: (m,) lower ends.
        b: (m,) upper ends.
        iters: iterations (the interval shrinks by 0.618 each).

    Returns:
        (m,) the midpoints of the final intervals.
    """
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    a, b = a.copy(), b.copy()
    c = b - g * (b - a)
    d = a + g * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(iters):
        left = fc < fd
        # left: [a, d] keeps c as its upper probe; right: [c, b] keeps d as lower
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        keep = np.where(left, c, d)
        fkeep = np.where(left, fc, fd)
        new = np.where(left, b - g * (b - a), a + g * (b - a))
        fnew = f(new)
        c = np.where(left, new, keep)
        fc = np.where(left, fnew, fkeep)
        d = np.where(left, keep, new)
        fd = np.where(left, fkeep, fnew)
    return 0.5 * (a + b)


def tool_poses(robot: Any, Q: Array) -> tuple[Array, Array]:
    """Return the tool positions (m, 3) and rotations (m, 3, 3) at (m, n) joints Q.

    One pinocchio forward-kinematics pass per configuration on the calling
    thread's ``robot.data`` (the configurations come from the joint spline
    through checked samples).
    """
    model = getattr(robot, "model", None)
    if model is None:  # a duck-typed robot: its own fk
        F = np.array([robot.fk(x) for x in Q])
        return F[:, :3, 3], F[:, :3, :3]
    data, fid = robot.data, robot.tool_frame_id
    p = np.empty((Q.shape[0], 3))
    R = np.empty((Q.shape[0], 3, 3))
    for k, x in enumerate(Q):
        pin.forwardKinematics(model, data, x)
        M = pin.updateFramePlacement(model, data, fid)
        p[k] = M.translation
        R[k] = M.rotation
    return p, R


class _Measure:
    """Tool deviation at spline parameters ``u`` (each tagged with its piece)."""

    def __init__(self, robot: Any, path: JointPath, s_knots: Array, geom: Any) -> None:
        self.robot = robot
        self.path = path
        self.s_knots = s_knots
        self.geom = geom

    def __call__(self, u: Array, piece: Array) -> tuple[Array, Array]:
        K = self.path.knots.size
        # q(u) of the clamped cubic pieces (the derivatives are not needed)
        path = self.path
        u = np.clip(u, 0.0, path.length)
        k = path.piece(u)
        ds = (u - path.knots[k])[:, None]
        c = path.coeffs[k]
        q = c[:, 0] + ds * (c[:, 1] + ds * (c[:, 2] + ds * c[:, 3]))
        p, R = tool_poses(self.robot, q)
        lo_s = self.s_knots[np.maximum(piece - 1, 0)]
        hi_s = self.s_knots[np.minimum(piece + 2, K - 1)]
        s_star = self.geom.nearest(p, R, lo_s, hi_s)
        Td = self.geom.poses(s_star)
        pos = np.linalg.norm(Td[:, :3, 3] - p, axis=1)
        rot = rot_angles(np.einsum("mji,mjk->mik", R, Td[:, :3, :3]))
        return pos, rot


def spline_deviation(
    robot: Any,
    path: JointPath,
    s_knots: Array,
    geom: Any,
    *,
    per_piece: int = 12,
) -> tuple[Array, Array, float, float]:
    """Measure how far the tool on a joint spline leaves the geometric path.

    The spline is evaluated at the knots and ``per_piece`` interior points of
    every piece; the 6 worst points by position and the 6 worst by rotation are
    then refined by a local golden-section maximisation in ``u``.

    Args:
        robot: the robot.
        path: the joint spline (``path.knots[i]`` carries sample ``s_knots[i]``).
        s_knots: (K,) path parameters of the spline's knots.
        geom: the Cartesian path (:class:`~planner.cartesian.geometry.LinePath`,
            :class:`~planner.cartesian.geometry.ArcPath`): ``poses(s)`` and
            ``nearest(p, R, lo, hi)``.
        per_piece: interior evaluation points per piece.

    Returns:
        ``(pos, rot, max_pos, max_rot)``: (K−1,) per-piece largest position [m]
        and rotation [rad] deviation, and the overall largest ones.
    """
    K = path.knots.size
    measure = _Measure(robot, path, s_knots, geom)
    frac = np.arange(1, per_piece + 1) / (per_piece + 1)
    piece = np.repeat(np.arange(K - 1), per_piece)
    u = path.knots[piece] + np.tile(frac, K - 1) * np.diff(path.knots)[piece]
    u = np.concatenate([path.knots, u])
    piece = np.concatenate([np.minimum(np.arange(K), K - 2), piece])
    pos, rot = measure(u, piece)
    # local refinement: maximise each measure around its worst few points
    h = np.diff(path.knots)[piece] / (per_piece + 1)
    top = np.concatenate([np.argsort(pos)[-6:], np.argsort(rot)[-6:]])
    which = np.repeat([0, 1], 6)
    pc = piece[top]
    idx = np.arange(top.size)

    def neg(uu: Array) -> Array:
        pp, rr = measure(uu, pc)
        return -np.stack([pp, rr])[which, idx]

    uu = golden_min(
        neg,
        np.maximum(u[top] - h[top], 0.0),
        np.minimum(u[top] + h[top], path.length),
        GOLDEN_ITERATIONS,
    )
    pp, rr = measure(uu, pc)
    piece = np.concatenate([piece, pc])
    pos = np.concatenate([pos, pp])
    rot = np.concatenate([rot, rr])
    pos_piece = np.zeros(K - 1)
    rot_piece = np.zeros(K - 1)
    np.maximum.at(pos_piece, piece, pos)
    np.maximum.at(rot_piece, piece, rot)
    return pos_piece, rot_piece, float(pos.max()), float(rot.max())
