r"""Geometric joint paths: C² cubic splines through waypoints; Cartesian LIN/CIRC.

:class:`JointPath` is a clamped cubic spline ``q(s)`` through the waypoints in the
chord-length parameter ``s_k = Σ_{i<k} ‖q_{i+1} − q_i‖`` (radians/metres), with
zero end derivatives ``q′(0) = q′(L) = 0``. It is C² (continuous ``q″``), passes
exactly through every waypoint, and is evaluated in closed form (piecewise cubic
coefficients), which the time parameterisation composes with ``s(t)``.

The Cartesian part samples a straight tool line (:func:`sample_line`) or a
circular arc (:func:`sample_arc`) with slerp for orientation, solves warm-started
IK at every sample, watches σ_min and rejects joint jumps (IK branch flips, ±π
wraps) that the path step does not warrant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline

from robots._validate import as_array
from robots.errors import InvalidArgument

Array = NDArray[np.float64]


class JointPath:
    r"""A C² clamped cubic spline ``q(s)``, ``s ∈ [0, length]``, through waypoints.

    Args:
        waypoints: (m, n) joint configurations, m ≥ 2 [rad or m]. Consecutive
            duplicates are dropped (they add no motion).
        knots: optional (m,) strictly increasing parameter values; default the
            cumulative chord length.

    Attributes:
        knots: (m,) parameter values of the waypoints (``knots[0] = 0``).
        waypoints: (m, n) waypoints (after dropping consecutive duplicates).
        length: ``knots[-1]``.
        coeffs: (m−1, 4, n) ascending-power coefficients of each piece in
            ``s − knots[k]``.
        waypoint_index: (m,) index of each kept waypoint in the input array.

    Raises:
        InvalidArgument: bad shape, non-finite values, fewer than two distinct
            waypoints, or non-increasing knots.
    """

    def __init__(self, waypoints: Any, knots: Any = None) -> None:
        W = as_array(waypoints, (None, None), "waypoints")
        if W.shape[0] < 2 or W.shape[1] < 1:
            raise InvalidArgument(
                f"waypoints must be an array of shape (m, n) with m >= 2, got shape "
                f"{W.shape}",
                argument="waypoints",
            )
        if knots is None:
            step = np.linalg.norm(np.diff(W, axis=0), axis=1)
            keep = np.concatenate([[True], step > 1e-12])
            idx = np.flatnonzero(keep)
            W = W[idx]
            if W.shape[0] < 2:
                raise InvalidArgument(
                    "waypoints must contain at least two distinct configurations",
                    argument="waypoints",
                )
            knots_v = np.concatenate([[0.0], np.cumsum(step[keep[1:]])])
        else:
            knots_v = as_array(knots, (W.shape[0],), "knots")
            idx = np.arange(W.shape[0])
            if knots_v[0] != 0 or not (np.diff(knots_v) > 0).all():
                raise InvalidArgument(
                    "knots must start at 0 and increase strictly", argument="knots"
                )
        self.waypoints = W
        self.waypoint_index = idx
        self.knots = knots_v
        self.length = float(knots_v[-1])
        self.n = W.shape[1]
        spline = CubicSpline(knots_v, W, bc_type="clamped")
        # scipy: c[k, i] multiplies (s - x_i)^(3-k); we store ascending powers.
        self.coeffs = np.ascontiguousarray(np.transpose(spline.c[::-1], (1, 0, 2)))
        self._spline = spline

    def piece(self, s: Array) -> Array:
        """Return the index of the spline piece containing each ``s``."""
        k = np.searchsorted(self.knots, s, side="right") - 1
        return np.clip(k, 0, self.knots.size - 2)

    def evaluate(self, s: Any) -> tuple[Array, Array, Array]:
        """Return ``q(s), q′(s), q″(s)``, each (m, n), for (m,) parameters ``s``.

        ``s`` is clamped to ``[0, length]``.
        """
        sv = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        k = self.piece(sv)
        ds = (sv - self.knots[k])[:, None]
        c = self.coeffs[k]
        q = c[:, 0] + ds * (c[:, 1] + ds * (c[:, 2] + ds * c[:, 3]))
        dq = c[:, 1] + ds * (2 * c[:, 2] + 3 * ds * c[:, 3])
        ddq = 2 * c[:, 2] + 6 * ds * c[:, 3]
        return q, dq, ddq


# ---------------------------------------------------------------- Cartesian
@dataclass
class CartesianSamples:
    """A Cartesian path solved to joint space sample by sample.

    Attributes:
        s: (m,) path parameter in [0, 1].
        poses: (m, 4, 4) target tool poses.
        q: (m, n) joint solutions (continuous: no branch flips).
        sigma_min: (m,) σ_min of the task Jacobian at each solution.
        pos_error: (m,) tool position error [m].
        rot_error: (m,) tool rotation error [rad].
        deviation: largest position error accepted (``"damp"``) [m].
        singular: (m,) True where σ_min < threshold.
    """

    s: Array
    poses: Array
    q: Array
    sigma_min: Array
    pos_error: Array
    rot_error: Array
    deviation: float = 0.0
    singular: Array = field(default_factory=lambda: np.zeros(0, bool))


def _rotvec_from_matrix(R: Array) -> Array:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_rotvec()


def line_poses(T0: Array, T1: Array, s: Array) -> Array:
    """Return (m, 4, 4) poses on the straight line T0 → T1 (slerp orientation)."""
    from scipy.spatial.transform import Rotation, Slerp

    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([T0[:3, :3], T1[:3, :3]])))
    out = np.tile(np.eye(4), (s.size, 1, 1))
    out[:, :3, :3] = slerp(s).as_matrix()
    out[:, :3, 3] = T0[:3, 3] + s[:, None] * (T1[:3, 3] - T0[:3, 3])
    return out


def arc_geometry(p0: Array, p1: Array, p2: Array) -> tuple[Array, float, Array, Array]:
    """Return centre, radius, in-plane unit axes (e0, e1) and sweep of the arc.

    The arc starts at ``p0``, passes ``p1`` and ends at ``p2``; points are
    ``c + r (cos φ e0 + sin φ e1)``, φ from 0 to the sweep angle.

    Raises:
        InvalidArgument: the three points are (nearly) collinear.
    """
    a = p1 - p0
    b = p2 - p0
    nrm = np.cross(a, b)
    nn = float(nrm @ nrm)
    if nn < 1e-14 * max(float(a @ a) * float(b @ b), 1e-30):
        raise InvalidArgument(
            "via and target must not be collinear with the start position (a "
            "circle needs three non-collinear points); use lin for a line",
            argument="via",
        )
    centre = p0 + (
        np.cross(nrm, a) * float(b @ b) + np.cross(b, nrm) * float(a @ a)
    ) / (2 * nn)
    r = float(np.linalg.norm(p0 - centre))
    e0 = (p0 - centre) / r
    axis = nrm / math.sqrt(nn)
    e1 = np.cross(axis, e0)

    def ang(p: Array) -> float:
        v = p - centre
        phi = math.atan2(float(v @ e1), float(v @ e0))
        return phi if phi >= 0 else phi + 2 * math.pi

    sweep = ang(p2)
    return centre, r, np.stack([e0, e1]), np.array([ang(p1), sweep])


def arc_poses(T0: Array, Tv: Array, T1: Array, s: Array) -> Array:
    """Return (m, 4, 4) poses on the circular arc T0 → Tv → T1 (slerp orientation).

    The orientation is slerped from T0 to T1 over the swept angle; the via pose's
    orientation is not imposed (only its position defines the circle).
    """
    from scipy.spatial.transform import Rotation, Slerp

    centre, r, E, angs = arc_geometry(T0[:3, 3], Tv[:3, 3], T1[:3, 3])
    phi = s * angs[1]
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([T0[:3, :3], T1[:3, :3]])))
    out = np.tile(np.eye(4), (s.size, 1, 1))
    out[:, :3, :3] = slerp(s).as_matrix()
    out[:, :3, 3] = centre + r * (
        np.cos(phi)[:, None] * E[0] + np.sin(phi)[:, None] * E[1]
    )
    return out
