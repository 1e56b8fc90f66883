r"""Compose the path ``q(s)`` with the TOPP timing ``s(t)`` into a Trajectory.

On grid interval ``i``, ``s(τ) = s_i + ṡ_i τ + ½ u_i τ²`` exactly (constant ``s̈``);
the path is one cubic in ``s − knot`` there, so ``q(t)`` is a polynomial of degree
6 in the local time ``τ``: the composition is exact, not an approximation.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..spline import JointPath
from ..trajectory import Trajectory
from .solve import ToppResult

Array = NDArray[np.float64]


def _poly_mul(a: Array, b: Array) -> Array:
    """Row-wise product of polynomials (K, p) x (K, r) -> (K, p + r - 1)."""
    out = np.zeros((a.shape[0], a.shape[1] + b.shape[1] - 1))
    for i in range(a.shape[1]):
        out[:, i : i + b.shape[1]] += a[:, i : i + 1] * b
    return out


def path_trajectory(
    path: JointPath, res: ToppResult, *, label: str = "through"
) -> Trajectory:
    """Return ``q(s(t))`` as a piecewise degree-6 Trajectory.

    Args:
        path: the joint path.
        res: its TOPP parameterisation.
        label: the one segment's label.

    Returns:
        The trajectory, at rest at both ends; ``waypoint_times`` are the times
        of the path's knots, ``metadata["topp"]`` the grid size, overshoot and
        number of rounds.
    """
    s, x, u, t = res.s, res.x, res.u, res.t
    N = s.size - 1
    mid = 0.5 * (s[:-1] + s[1:])
    piece = path.piece(mid)
    sd = np.sqrt(np.maximum(x[:-1], 0.0))
    U1 = np.column_stack([s[:-1] - path.knots[piece], sd, 0.5 * u])
    U2 = _poly_mul(U1, U1)
    U3 = _poly_mul(U2, U1)
    c = path.coeffs[piece]  # (N, 4, n)
    n = c.shape[2]
    coeffs = np.zeros((N, 7, n))
    coeffs[:, 0] += c[:, 0]
    coeffs[:, :3] += U1[:, :, None] * c[:, 1][:, None, :]
    coeffs[:, :5] += U2[:, :, None] * c[:, 2][:, None, :]
    coeffs[:, :7] += U3[:, :, None] * c[:, 3][:, None, :]
    zn = np.zeros(n)
    W = path.waypoints
    kidx = np.clip(np.searchsorted(s, path.knots), 0, s.size - 1)
    return Trajectory(
        t,
        coeffs,
        segments=[(label, 0.0, float(t[-1]))],
        start_state=(W[0], zn, zn),
        end_state=(W[-1], zn, zn),
        waypoint_times=t[kidx],
        metadata={
            "topp": {
                "grid_points": int(N + 1),
                "overshoot": float(res.overshoot),
                "rounds": res.iterations,
            },
        },
    )
