r"""Time-optimal motion through waypoints: :func:`through`.

The path is :class:`planner.spline.JointPath` (clamped cubic spline in the
chord-length parameter, zero velocity at both ends), checked to stay inside
``robot.qlim`` between the waypoints (each cubic piece's extrema exactly), then
parameterised by TOPP-RA (:mod:`planner.topp`) under joint velocity,
acceleration and (when finite) torque limits. The jerk-limited variant chains
ruckig segments (:func:`planner.ptp.jerk_chain`) with the via velocities of the
time-optimal profile.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.validation import as_array, as_scalar

from .checks import check_within_qlim, qlim_bounds, require_finite_acceleration
from .errors import InfeasibleTrajectory
from .limits import Limits, ResolvedLimits, resolve
from .ptp import jerk_chain
from .spline import JointPath
from .topp import MAX_GRID, ToppResult, path_trajectory, topp
from .trajectory import Trajectory

Array = NDArray[np.float64]


def _spline_extrema(path: JointPath) -> list[Array]:
    """Candidate extrema of every cubic piece, each (m-1, n): ends and q′ roots."""
    c = path.coeffs  # (m-1, 4, n), ascending powers in ds
    h = np.diff(path.knots)[:, None]
    c1, c2, c3 = c[:, 1], c[:, 2], c[:, 3]
    # roots of c1 + 2 c2 x + 3 c3 x² on (0, h)
    a, b, cc = 3 * c3, 2 * c2, c1
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = b * b - 4 * a * cc
        sq = np.sqrt(np.maximum(disc, 0.0))
        quad = np.abs(a) > 1e-300
        r1 = np.where(quad, (-b + sq) / (2 * a), -cc / np.where(b != 0, b, np.inf))
        r2 = np.where(quad, (-b - sq) / (2 * a), np.nan)
    cand = [np.zeros_like(h * c1), np.broadcast_to(h, c1.shape)]
    for r in (r1, r2):
        ok = (disc >= 0) & (r > 0) & (r < h)
        cand.append(np.where(ok, r, 0.0))
    return [c[:, 0] + x * (c1 + x * (c2 + x * c3)) for x in cand]


def check_path_within_qlim(path: JointPath, robot: Any, tol: float = 1e-9) -> None:
    """Raise if the spline through the waypoints leaves ``robot.qlim`` between them.

    Each cubic piece's extrema (its ends and the real roots of q′ inside it) are
    computed exactly; a C² spline can overshoot a waypoint that sits near a limit.

    Raises:
        InfeasibleTrajectory: names the waypoints, the joint and the value.
    """
    ql = getattr(robot, "qlim", None)
    if ql is None:
        return
    # a cheap enclosure first: a cubic piece lies in the hull of its Bernstein
    # control points c0, c0 + h c1/3, c0 + 2h c1/3 + h² c2/3, q(h)
    c = path.coeffs
    h = np.diff(path.knots)[:, None]
    c0, t1, t2, t3 = c[:, 0], h * c[:, 1], h * h * c[:, 2], h**3 * c[:, 3]
    ctrl = np.stack([c0, c0 + t1 / 3, c0 + (2 * t1 + t2) / 3, c0 + t1 + t2 + t3])
    if (ctrl.min(axis=0) >= ql[:, 0] - tol).all() and (
        ctrl.max(axis=0) <= ql[:, 1] + tol
    ).all():
        return
    for q in _spline_extrema(path):
        bad = (q < ql[None, :, 0] - tol) | (q > ql[None, :, 1] + tol)
        if bad.any():
            k, j = (int(v[0]) for v in np.nonzero(bad))
            i0, i1 = int(path.waypoint_index[k]), int(path.waypoint_index[k + 1])
            raise InfeasibleTrajectory(
                f"waypoints: the smooth path between waypoints {i0} and {i1} leaves "
                f"robot.qlim on joint {j + 1} (index {j}) (reaches {q[k, j]:.6g}, "
                f"limits [{ql[j, 0]:.6g}, {ql[j, 1]:.6g}]); move the waypoints away "
                "from the limit or add one between them",
                argument="waypoints",
                segment=k,
                joint=j,
                index=j,
            )


def via_velocities(path: JointPath, res: ToppResult, vmax: Array) -> Array:
    """Joint velocities (m, n) of the TOPP profile at the path's knots.

    Zero at both ends, clipped just inside ``vmax`` (ruckig rejects a target
    velocity on its limit).
    """
    idx = np.minimum(np.maximum(np.searchsorted(res.s, path.knots), 0), res.s.size - 1)
    _, dq, _ = path.evaluate(path.knots)
    sd = np.sqrt(np.maximum(res.x[idx], 0.0))
    V = dq * sd[:, None]
    V[0] = 0.0
    V[-1] = 0.0
    return np.minimum(np.maximum(V, -vmax * (1 - 1e-9)), vmax * (1 - 1e-9))


def _waypoints(robot: Any, waypoints: Any) -> Array:
    n = robot.n
    W = as_array(waypoints, (None, n), "waypoints")
    if W.shape[0] < 2:
        raise InvalidArgument(
            f"waypoints must be an array of shape (m, {n}) with m >= 2, got shape "
            f"{W.shape}",
            argument="waypoints",
        )
    bounds = qlim_bounds(robot)
    if bounds is None or ((W >= bounds[0]) & (W <= bounds[1])).all():
        return W
    for k in range(W.shape[0]):  # the first waypoint outside, named
        check_within_qlim(W[k], robot, f"waypoints[{k}]", bounds)
    return W


def _grid_size(n_grid: Any) -> int:
    value = as_scalar(n_grid, "n_grid", positive=True)
    if value > MAX_GRID:
        raise InvalidArgument(
            f"n_grid must be at most {MAX_GRID} (grid intervals; time and memory "
            f"grow linearly with it), got {value:g}",
            argument="n_grid",
        )
    return int(value)


def through(
    robot: Any,
    waypoints: Any,
    limits: Limits | None = None,
    *,
    n_grid: int = 320,
    tol: float = 1e-6,
    torque: bool | None = None,
    jerk_limited: bool = False,
    label: str = "through",
) -> Trajectory:
    r"""Return the time-optimal motion along a C² joint path through ``waypoints``.

    The path is :class:`planner.spline.JointPath` (clamped cubic spline in the
    chord-length parameter, zero velocity at both ends), parameterised by TOPP-RA
    under joint velocity, acceleration and (when finite) torque limits; see
    :mod:`planner.topp`. The motion starts and ends at rest and passes exactly
    through every waypoint. Limits hold on the continuous trajectory within the
    relative ``tol``.

    With ``jerk_limited=True`` the motion is instead a chain of ruckig segments
    between consecutive waypoints, with the via velocities of the time-optimal
    path profile (zero via accelerations): jerk-limited, it passes every waypoint
    but deviates from the spline between them (torque limits are not enforced on
    this variant).

    Args:
        robot: the robot (limits default to its own; dynamics for torques).
        waypoints: (m, n) joint configurations, m ≥ 2, inside ``robot.qlim``.
        limits: velocity/acceleration/jerk/torque limits (None: the robot's).
            Every joint needs a finite acceleration limit (or, with torque
            limits on every joint, a finite torque limit).
        n_grid: approximate number of TOPP grid intervals, at most
            :data:`planner.topp.MAX_GRID`.
        tol: allowed relative overshoot of any limit between grid points.
        torque: enforce torque limits (default: when any is finite).
        jerk_limited: build the ruckig-chained jerk-limited variant.
        label: segment label.

    Returns:
        The trajectory; ``waypoint_times`` holds the time of every waypoint,
        ``metadata["topp"]`` the grid size and overshoot.

    Raises:
        InvalidArgument: bad waypoints (shape, NaN, outside qlim, fewer than two
            distinct), ``n_grid`` out of range, or limits (a joint without a
            finite acceleration limit).
        InfeasibleTrajectory: the limits admit no motion (names s and segment).
    """
    W = _waypoints(robot, waypoints)
    grid_size = _grid_size(n_grid)
    tol = as_scalar(tol, "tol", positive=True)
    lim = resolve(limits, robot)
    if torque is None:
        torque = bool(np.isfinite(lim.torque).any())
    path = JointPath(W)
    check_path_within_qlim(path, robot)
    res = topp(path, lim, robot=robot if torque else None, n_grid=grid_size, tol=tol)
    if not jerk_limited:
        return path_trajectory(path, res, label=label)
    return _jerk_limited(path, res, lim, robot, label)


def _jerk_limited(
    path: JointPath, res: ToppResult, lim: ResolvedLimits, robot: Any, label: str
) -> Trajectory:
    # torque limits do not apply to this variant: accelerations must be bounded
    require_finite_acceleration(lim.acceleration, "jerk-limited")
    V = via_velocities(path, res, lim.velocity)
    out = jerk_chain(
        path.waypoints,
        V,
        (lim.velocity, lim.acceleration, lim.jerk),
        robot,
        label=label,
        waypoint_index=path.waypoint_index,
    )
    out.metadata["topp_duration"] = float(res.t[-1])
    return out
