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
from ..trajectory_parts import as_segment
from .solve import ToppResult

Array = NDArray[np.float64]


def _poly_mul(a: Array, b: Array) -> Array:
    """Row-wise product of polynomials (K, p) x (K, r) -> (K, p + r - 1)."""
    out = np.zeros((a.shape[0], a.shape[1] + b.shape[1] - 1))
    for i in range(a.shape[1]):
        out[:, i : i + b.shape[1]] += a[:, i : i + 1] * b
    return out


def _composed(path: JointPath, res: ToppResult) -> tuple[Array, Array]:
    """Breaks (N+1,) and degree-6 coefficients (N, 7, n) of ``q(s(t))``."""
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
    return t, coeffs


class ComposedPieces:
    """Lazy builder of :func:`path_trajectory`'s pieces (built on first sample).

    A Trajectory pickles its built pieces, never the builder.
    """

    __slots__ = ("path", "res")

    def __init__(self, path: JointPath, res: ToppResult) -> None:
        self.path, self.res = path, res

    def __call__(self) -> tuple[Array, Array]:
        """Return ``(breaks, coeffs)``."""
        return _composed(self.path, self.res)


def path_trajectory(
    path: JointPath, res: ToppResult, *, label: str = "through", lazy: bool = True
) -> Trajectory:
    """Return ``q(s(t))`` as a piecewise degree-6 Trajectory.

    Args:
        path: the joint path.
        res: its TOPP parameterisation.
        label: the one segment's label.
        lazy: build the polynomial pieces on first use (the same pieces as
            ``lazy=False``, which builds and checks them now).

    Returns:
        The trajectory, at rest at both ends; ``waypoint_times`` are the times
        of the path's knots, ``metadata["topp"]`` the grid size, overshoot and
        number of rounds.
    """
    s, t = res.s, res.t
    n = path.waypoints.shape[1]
    zn = np.zeros(n)
    W = path.waypoints
    kidx = np.minimum(np.maximum(np.searchsorted(s, path.knots), 0), s.size - 1)
    meta = {
        "topp": {
            "grid_points": int(s.size),
            "overshoot": float(res.overshoot),
            "rounds": res.iterations,
        },
    }
    segments = [(label, 0.0, float(t[-1]))]
    if not lazy:
        breaks, coeffs = _composed(path, res)
        return Trajectory(
            breaks,
            coeffs,
            segments=segments,
            start_state=(W[0], zn, zn),
            end_state=(W[-1], zn, zn),
            waypoint_times=t[kidx],
            metadata=meta,
        )
    traj = Trajectory._lazy(
        n,
        float(t[-1]),
        ComposedPieces(path, res),
        (W[0].copy(), zn, np.zeros(n)),
        (W[-1].copy(), np.zeros(n), np.zeros(n)),
        [as_segment(x) for x in segments],
    )
    traj.metadata = meta
    traj.waypoint_times = traj._times(t[kidx])
    return traj
