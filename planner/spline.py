r"""Joint paths: C² clamped cubic splines through waypoints.

:class:`JointPath` is a clamped cubic spline ``q(s)`` through the waypoints in the
chord-length parameter ``s_k = Σ_{i<k} ‖q_{i+1} − q_i‖`` (radians/metres), with
zero end derivatives ``q′(0) = q′(L) = 0``. It is C² (continuous ``q″``), passes
exactly through every waypoint, and is evaluated in closed form (piecewise cubic
coefficients), which the time parameterisation composes with ``s(t)``.
:func:`sample_path` builds one through dense samples of a Cartesian path, with
eased end knots (:func:`eased_knots`) so the clamped ends do not ring.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dgtsv

from robots.errors import InvalidArgument
from robots.validation import as_array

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
        self.coeffs = clamped_coeffs(knots_v, W)

    def piece(self, s: Array) -> Array:
        """Return the index of the spline piece containing each ``s``."""
        k = np.searchsorted(self.knots, s, side="right") - 1
        return np.minimum(np.maximum(k, 0), self.knots.size - 2)

    def evaluate(self, s: Any) -> tuple[Array, Array, Array]:
        """Return ``q(s), q′(s), q″(s)``, each (m, n), for (m,) parameters ``s``.

        ``s`` is clamped to ``[0, length]``.
        """
        sv = np.minimum(
            np.maximum(np.atleast_1d(np.asarray(s, dtype=float)), 0.0), self.length
        )
        k = self.piece(sv)
        ds = (sv - self.knots[k])[:, None]
        c = self.coeffs[k]
        q = c[:, 0] + ds * (c[:, 1] + ds * (c[:, 2] + ds * c[:, 3]))
        dq = c[:, 1] + ds * (2 * c[:, 2] + 3 * ds * c[:, 3])
        ddq = 2 * c[:, 2] + 6 * ds * c[:, 3]
        return q, dq, ddq


def clamped_coeffs(knots: Array, W: Array) -> Array:
    r"""Coefficients (m−1, 4, n) of the clamped cubic spline through ``W`` (m, n).

    Ascending powers of ``s − knots[k]`` on piece ``k``; ``q′ = 0`` at both ends.
    The knot slopes ``d_k`` solve the tridiagonal system ``h_k d_{k−1} + 2 (h_{k−1}
    + h_k) d_k + h_{k−1} d_{k+1} = 3 (h_k δ_{k−1} + h_{k−1} δ_k)`` (``h_k`` the
    piece lengths, ``δ_k`` the chord slopes; the system of
    ``scipy.interpolate.CubicSpline(..., bc_type="clamped")``), solved by
    LAPACK's tridiagonal ``gtsv`` (what ``scipy.linalg.solve_banded`` calls for
    it); then ``c_2 = (3 δ_k − 2 d_k − d_{k+1}) / h_k``
    and ``c_3 = (d_k + d_{k+1} − 2 δ_k) / h_k²``.
    """
    h = np.diff(knots)[:, None]
    delta = np.diff(W, axis=0) / h
    m = W.shape[0]
    d = np.zeros_like(W)
    if m > 2:
        rhs = 3.0 * (h[1:] * delta[:-1] + h[:-1] * delta[1:])
        # LAPACK gtsv, the routine solve_banded((1, 1), ...) calls, without
        # its checks: sub-diagonal h_k multiplies d_{k-1}, super-diagonal
        # h_{k-1} multiplies d_{k+1} (strictly diagonally dominant: never singular)
        diag = 2.0 * (h[:-1, 0] + h[1:, 0])
        if m == 3:  # one unknown (gtsv wants off-diagonals of length >= 1)
            d[1] = rhs[0] / diag[0]
        else:
            sol = dgtsv(h[2:, 0], diag, h[: m - 3, 0], rhs)
            if sol[4] != 0:
                raise np.linalg.LinAlgError(f"spline system: gtsv info {sol[4]}")
            d[1:-1] = sol[3]
    c = np.empty((m - 1, 4, W.shape[1]))
    c[:, 0] = W[:-1]
    c[:, 1] = d[:-1]
    c[:, 2] = (3.0 * delta - 2.0 * d[:-1] - d[1:]) / h
    c[:, 3] = (d[:-1] + d[1:] - 2.0 * delta) / (h * h)
    return c


def eased_knots(chord: Array, blend: float) -> Array:
    r"""Return knots ``s_k`` for samples at cumulative chord lengths ``chord``.

    A clamped spline (``q′ = 0`` at both ends, so that the motion starts and
    ends with zero acceleration) through samples of a smooth curve taken at
    chord-length knots has the wrong end slope: its ``q″`` rings (alternating
    sign, decaying by ≈ 2 − √3 per knot) over the first and last few pieces,
    and the time parameterisation turns that into acceleration/torque chatter.
    These knots instead sample a smooth easing ``σ = φ(s)`` with ``φ′(0) =
    φ′(S) = 0``: ``φ′(s) = sin(π s / 2b)`` on the first ``b`` of ``s`` (and
    mirrored at the end), ``φ′ = 1`` between (``φ`` is C²). The clamped spline
    then interpolates the smooth function ``q(φ(s))``, whose end slope really
    is zero, and does not ring.

    Args:
        chord: (m,) strictly increasing cumulative chord lengths, ``chord[0] = 0``.
        blend: easing length ``b`` in chord units (clipped to half the length).

    Returns:
        (m,) strictly increasing knots starting at 0.
    """
    C = float(chord[-1])
    b = min(float(blend), 0.5 * C * math.pi / 2 * 0.999)
    e = 2 * b / math.pi  # chord length covered by each easing
    S = C - 2 * e + 2 * b
    sig = np.asarray(chord, dtype=float)
    out = b + (sig - e)  # linear middle
    head = sig < e
    out[head] = (2 * b / math.pi) * np.arccos(1.0 - sig[head] / e)
    tail = sig > C - e
    out[tail] = S - (2 * b / math.pi) * np.arccos(
        np.minimum(np.maximum(1.0 - (C - sig[tail]) / e, -1.0), 1.0)
    )
    out[0], out[-1] = 0.0, S
    return out


def sample_path(Q: Array, blend_steps: float = 3.0) -> JointPath:
    """Clamped joint spline through Cartesian IK samples, with eased end knots.

    The easing (:func:`eased_knots`) spans ``blend_steps`` mean sample spacings
    at each end; ``waypoint_index`` maps the kept knots to the rows of ``Q``.
    """
    step = np.linalg.norm(np.diff(Q, axis=0), axis=1)
    keep = np.concatenate([[True], step > 1e-12])
    Qk = Q[keep]
    chord = np.concatenate([[0.0], np.cumsum(step[keep[1:]])])
    if blend_steps <= 0 or Qk.shape[0] < 3:
        return JointPath(Q)
    h = chord[-1] / (Qk.shape[0] - 1)
    path = JointPath(Qk, knots=eased_knots(chord, blend_steps * h))
    path.waypoint_index = np.flatnonzero(keep)
    return path
