r"""Time parameterisation: ruckig point to point and TOPP-RA along a joint path.

This is the only module that imports ruckig. Only single-segment offline
``Ruckig(n).calculate(input, trajectory)`` calls are made — never intermediate
waypoints (the community edition sends those to a cloud service).

**Point to point** (:func:`ptp`): ruckig's time-optimal, jerk-limited, time-
synchronised profile; its duration is returned unchanged. The per-DoF phase data
(constant jerk per phase, plus the brake pre-phase when starting outside the
limits) are converted to a piecewise cubic lazily, on the first sample.
Infinite jerk gives ruckig's second-order (trapezoidal-velocity) profile, infinite
acceleration and jerk its first-order one; all three infinite is rejected.

**Along a path** (:func:`through`, :func:`topp`): TOPP-RA (Pham & Pham, "A new
approach to time-optimal path parameterization based on reachability analysis",
IEEE T-RO 2018). On a grid ``0 = s_0 < ... < s_N`` with ``x_i = ṡ_i²`` and
``u_i = s̈`` constant on ``[s_i, s_{i+1}]`` (so ``x_{i+1} = x_i + 2 Δ_i u_i`` and
``s(t)`` is exactly quadratic in time there):

* joint velocity ``|q′_j| ṡ ≤ v_j`` bounds ``x``;
* joint acceleration ``q̈ = q′ u + q″ x`` with ``|q̈_j| ≤ a_j``;
* joint torque ``τ = D(q)(q′ u + q″ x) + C(q, q′) q′ x + g(q) = a(s) u + b(s) x +
  c(s)`` with ``a = D q′ = rnea(q, 0, q′) − g``, ``b = D q″ + C(q, q′) q′ =
  rnea(q, q′, q″) − g``, ``c = g = rnea(q, 0, 0)``, and ``|τ_j| ≤ τ_max,j``.

Each stage imposes these at both ends of its interval (TOPP-RA's "interpolation"
discretisation: the end point is written with ``x + 2Δu``). A stage's constraints
are linear in ``(u, x)``; every one of them is a two-sided bound ``lo ≤ A u + B x ≤
hi`` that gives one lower and one upper line ``u ≷ α + β x``. The feasible ``x`` of a
stage is the set where the largest lower line is below the smallest upper line: an
interval obtained in closed form from all (lower, upper) pairs. The backward pass
computes the controllable sets ``K_i`` (intervals), the forward pass takes the
greedy largest ``u`` that stays controllable. Because all constraints are 2-D
linear, this closed form covers the torque stages too: it is exact (no solver
tolerance to leak past the limits) and vectorised, where an osqp LP per stage
costs ~0.1 ms each and, at osqp's tolerances, returned sets that did not nest
near the controllable-set boundaries in our trials. (The ``stage_solver``
keyword is kept for a future LP backend.)

**Continuous limits.** After parameterising, the motion is checked between grid
points: joint acceleration is a quadratic in ``s`` on each interval, so its
maximum is found exactly (ends and vertex); velocity and torque are sampled
densely per interval. Intervals that overshoot get their limits scaled down and
the problem is re-solved, until the overshoot is below ``tol`` (relative).
"""

from __future__ import annotations

import math
import operator
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np
import ruckig
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.validation import as_array, as_scalar, as_vector

from .errors import InfeasibleTrajectory, PlanningError
from .limits import Limits, ResolvedLimits, resolve
from .spline import JointPath
from .trajectory import Segment, Trajectory

Array = NDArray[np.float64]

_local = threading.local()
_OK = (ruckig.Result.Working, ruckig.Result.Finished)


def _ruckig_objects(n: int) -> tuple[Any, Any]:
    cache = getattr(_local, "cache", None)
    if cache is None:
        cache = _local.cache = {}
    objs = cache.get(n)
    if objs is None:
        objs = cache[n] = (ruckig.Ruckig(n), ruckig.InputParameter(n))
    return objs


# ====================================================================== ruckig
def _ruckig_pieces(tr: Any, n: int, duration: float) -> tuple[Array, Array]:
    """Convert a ruckig Trajectory into piecewise-cubic (breaks, coeffs).

    Each joint's profile is a sequence of constant-jerk phases (optional brake
    phases, then up to seven); the union of all phase starts cuts the motion into
    pieces on which every joint is one cubic. Vectorised over joints: the phase of
    each piece is found for all joints at once.
    """
    profiles = tr.profiles[0]
    starts = np.full((n, 10), np.inf)
    states = np.zeros((n, 10, 4))
    for k in range(n):
        pr = profiles[k]
        br = pr.brake
        rows_t: list[float] = []
        rows_s: list[tuple[float, float, float, float]] = []
        t0 = 0.0
        if br.duration > 0:
            bt, bp, bv, ba, bj = br.t, br.p, br.v, br.a, br.j
            for i in range(2):
                if bt[i] > 0:
                    rows_t.append(t0)
                    rows_s.append((bp[i], bv[i], ba[i], bj[i]))
                    t0 += bt[i]
        p, v, a, j, ts = pr.p, pr.v, pr.a, pr.j, pr.t
        for i in range(7):
            if ts[i] > 0:
                rows_t.append(t0)
                rows_s.append((p[i], v[i], a[i], j[i]))
                t0 += ts[i]
        # after the profile: continue from the final state with zero jerk
        rows_t.append(t0)
        rows_s.append((p[7], v[7], a[7], 0.0))
        m = len(rows_t)
        starts[k, :m] = rows_t
        states[k, :m] = rows_s
    finite = starts[np.isfinite(starts)]
    cuts = np.unique(np.concatenate([finite, [0.0, duration]]))
    cuts = cuts[(cuts >= 0) & (cuts <= duration)]
    keep = np.concatenate([[True], np.diff(cuts) > 1e-12 * max(duration, 1.0)])
    cuts = cuts[keep]
    cuts[-1] = duration
    if cuts.size < 2:
        cuts = np.array([0.0, duration])
    mids = 0.5 * (cuts[:-1] + cuts[1:])
    # phase index of every piece for every joint: (n, K)
    ph = np.maximum((starts[:, None, :] <= mids[None, :, None]).sum(axis=2) - 1, 0)
    st = np.take_along_axis(states, ph[:, :, None], axis=1)  # (n, K, 4)
    p0, v0, a0, j0 = st[..., 0], st[..., 1], st[..., 2], st[..., 3]
    d = cuts[None, :-1] - np.take_along_axis(starts, ph, axis=1)
    coeffs = np.empty((cuts.size - 1, 4, n))
    coeffs[:, 0] = (p0 + d * (v0 + d * (a0 / 2 + d * j0 / 6))).T
    coeffs[:, 1] = (v0 + d * (a0 + d * j0 / 2)).T
    coeffs[:, 2] = ((a0 + d * j0) / 2).T
    coeffs[:, 3] = (j0 / 6).T
    return cuts, coeffs


_LIMIT_CACHE: dict[int, tuple[Any, Any, tuple[Array, Array, Array]]] = {}


_le = operator.le


def _ptp_limits(limits: Limits | None, robot: Any) -> tuple[Array, Array, Array]:
    """(velocity, acceleration, jerk) per joint; cached for fully given Limits."""
    if limits is None and hasattr(robot, "model"):
        # the robot's own limits (validated when the robot was built); read the
        # model's array directly: Robot.vlim returns a fresh copy on every call
        return robot.model.velocityLimit, robot.alim, robot.jlim
    if isinstance(limits, Limits) and not (
        limits.velocity is None or limits.acceleration is None or limits.jerk is None
    ):
        hit = _LIMIT_CACHE.get(id(limits))
        if hit is not None and hit[0] is limits and hit[1] == robot.n:
            return hit[2]
        lim = resolve(limits, robot)
        out = (lim.velocity, lim.acceleration, lim.jerk)
        if len(_LIMIT_CACHE) > 64:
            _LIMIT_CACHE.clear()
        _LIMIT_CACHE[id(limits)] = (limits, robot.n, out)
        return out
    lim = resolve(limits, robot)
    return lim.velocity, lim.acceleration, lim.jerk


def _check_q(q: Array, robot: Any, name: str) -> None:
    model = getattr(robot, "model", None)
    if model is not None and hasattr(model, "lowerPositionLimit"):
        lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    else:
        ql = getattr(robot, "qlim", None)
        if ql is None:
            return
        lo, hi = ql[:, 0], ql[:, 1]
    if not ((q - lo).min() >= 0.0 and (hi - q).min() >= 0.0):
        j = int(np.flatnonzero((q < lo) | (q > hi))[0])
        raise InvalidArgument(
            f"{name} must lie within robot.qlim; joint {j} is {q[j]:.6g}, "
            f"outside [{lo[j]:.6g}, {hi[j]:.6g}]",
            argument=name,
            index=j,
        )


def ruckig_segment(
    q0: Array,
    q1: Array,
    vmax: Any,
    amax: Any,
    jmax: Any,
    *,
    v0: Array | None = None,
    a0: Array | None = None,
    v1: Array | None = None,
    a1: Array | None = None,
    label: str = "ptp",
) -> Trajectory:
    """Return ruckig's time-optimal synchronised motion q0 → q1 as a Trajectory.

    No validation: callers pass finite (n,) float arrays (limits may be inf).

    Raises:
        InfeasibleTrajectory: ruckig rejects the input or fails (its message and
            result code are attached).
    """
    n = q0.shape[0]
    otg, inp = _ruckig_objects(n)
    zeros = [0.0] * n
    inp.current_position = q0.tolist()
    inp.current_velocity = zeros if v0 is None else v0
    inp.current_acceleration = zeros if a0 is None else a0
    inp.target_position = q1.tolist()
    inp.target_velocity = zeros if v1 is None else v1
    inp.target_acceleration = zeros if a1 is None else a1
    inp.max_velocity = vmax
    inp.max_acceleration = amax
    inp.max_jerk = jmax
    tr = ruckig.Trajectory(n)
    try:
        result = otg.calculate(inp, tr)
    except ruckig.RuckigError as err:  # input validation
        raise InfeasibleTrajectory(
            f"limits: ruckig rejected the {label} input: {str(err).strip()}",
            argument="limits",
        ) from err
    if result not in _OK:
        raise InfeasibleTrajectory(
            f"limits: ruckig could not compute the {label} motion ({result})",
            argument="limits",
            result=result,
        )
    duration = tr.duration
    zn = np.zeros(n)
    start = (
        np.array(q0, dtype=float),
        zn if v0 is None else np.array(v0, dtype=float),
        zn if a0 is None else np.array(a0, dtype=float),
    )
    end = (
        np.array(q1, dtype=float),
        zn if v1 is None else np.array(v1, dtype=float),
        zn if a1 is None else np.array(a1, dtype=float),
    )
    if duration <= 0.0:
        # already at the target: a zero-length motion is represented by a
        # 1 ns hold so that the Trajectory stays well formed
        duration = 1e-9
        c = np.zeros((1, 4, n))
        c[0, 0] = q1
        return Trajectory(
            np.array([0.0, duration]),
            c,
            segments=[(label, 0.0, duration)],
            start_state=start,
            end_state=end,
        )
    seg = [Segment(label, 0.0, duration)]
    out = Trajectory._lazy(
        n, duration, lambda: _ruckig_pieces(tr, n, duration), start, end, seg
    )
    out._ruckig = tr
    return out


def ptp(
    robot: Any,
    q_start: Any,
    q_goal: Any,
    limits: Limits | None = None,
    *,
    v_start: Any = None,
    a_start: Any = None,
    v_goal: Any = None,
    a_goal: Any = None,
) -> Trajectory:
    r"""Return the time-optimal jerk-limited point-to-point motion (ruckig).

    All joints are time-synchronised (they start and finish together). The
    duration is exactly ruckig's.

    Args:
        robot: a robot with ``n``, ``qlim``, ``vlim``, ``alim``, ``jlim``.
        q_start: (n,) start configuration [rad or m], inside ``robot.qlim``.
        q_goal: (n,) goal configuration, inside ``robot.qlim``.
        limits: velocity/acceleration/jerk limits (None fields: the robot's).
            Infinite jerk gives a trapezoidal-velocity profile; infinite jerk and
            acceleration a velocity-only one. Torque limits are not used here.
        v_start: (n,) initial velocity [rad/s] (default 0).
        a_start: (n,) initial acceleration [rad/s²] (default 0).
        v_goal: (n,) final velocity [rad/s] (default 0), within the limits.
        a_goal: (n,) final acceleration [rad/s²] (default 0), within the limits.

    Returns:
        The trajectory, one segment labelled ``"ptp"``.

    Raises:
        InvalidArgument: bad shapes/NaN, a configuration outside ``robot.qlim``,
            or limits that are all infinite for some joint.
        InfeasibleTrajectory: ruckig rejects the state (e.g. ``v_goal`` above
            the velocity limit), or a motion starting with ``v_start`` would
            leave ``robot.qlim``.
    """
    n = robot.n
    q0 = as_vector(q_start, n, "q_start")
    q1 = as_vector(q_goal, n, "q_goal")
    model = getattr(robot, "model", None)
    if model is not None and hasattr(model, "lowerPositionLimit"):
        # fast path (this call is meant to be cheap next to ruckig's ~2-8 us)
        lo = model.lowerPositionLimit.tolist()
        hi = model.upperPositionLimit.tolist()
        l0, l1 = q0.tolist(), q1.tolist()
        if not (all(map(_le, lo, l0)) and all(map(_le, l0, hi))):
            _check_q(q0, robot, "q_start")
        if not (all(map(_le, lo, l1)) and all(map(_le, l1, hi))):
            _check_q(q1, robot, "q_goal")
    else:
        _check_q(q0, robot, "q_start")
        _check_q(q1, robot, "q_goal")
    vmax, amax, jmax = _ptp_limits(limits, robot)
    if not np.isfinite(vmax.dot(vmax)):
        bad = np.isinf(vmax) & np.isinf(amax) & np.isinf(jmax)
        if bad.any():
            j = int(np.flatnonzero(bad)[0])
            raise InvalidArgument(
                f"limits must bound velocity, acceleration or jerk of every joint; "
                f"joint {j} has all three infinite",
                argument="limits",
                index=j,
            )
    extra = v_start is not None or a_start is not None
    v0 = None if v_start is None else as_vector(v_start, n, "v_start")
    a0 = None if a_start is None else as_vector(a_start, n, "a_start")
    v1 = None if v_goal is None else as_vector(v_goal, n, "v_goal")
    a1 = None if a_goal is None else as_vector(a_goal, n, "a_goal")
    traj = ruckig_segment(
        q0,
        q1,
        vmax.tolist(),
        amax.tolist(),
        jmax.tolist(),
        v0=v0,
        a0=a0,
        v1=v1,
        a1=a1,
    )
    if extra or v1 is not None or a1 is not None:
        _check_extrema(traj, robot)
    return traj


def _check_extrema(
    traj: Trajectory, robot: Any, what: str = "v_start", where: str = ""
) -> None:
    tr = getattr(traj, "_ruckig", None)
    ql = getattr(robot, "qlim", None)
    if tr is None or ql is None:
        return
    for j, ext in enumerate(tr.position_extrema):
        if ext.min < ql[j, 0] - 1e-12 or ext.max > ql[j, 1] + 1e-12:
            t_bad = ext.t_min if ext.min < ql[j, 0] else ext.t_max
            raise InfeasibleTrajectory(
                f"{what}: the time-optimal motion{where} leaves robot.qlim on joint "
                f"{j} (reaches [{ext.min:.6g}, {ext.max:.6g}], limits "
                f"[{ql[j, 0]:.6g}, {ql[j, 1]:.6g}]) at t = {t_bad:.6g} s",
                argument=what,
                joint=j,
                time=t_bad,
            )


def _check_path_within_qlim(path: JointPath, robot: Any, tol: float = 1e-9) -> None:
    """Raise if the spline through the waypoints leaves ``robot.qlim`` between them.

    Each cubic piece's extrema (its ends and the real roots of q′ inside it) are
    computed exactly; a C² spline can overshoot a waypoint that sits near a limit.

    Raises:
        InfeasibleTrajectory: names the waypoints, the joint and the value.
    """
    ql = getattr(robot, "qlim", None)
    if ql is None:
        return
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
    for x in cand:
        q = c[:, 0] + x * (c1 + x * (c2 + x * c3))
        lo = q < ql[None, :, 0] - tol
        hi = q > ql[None, :, 1] + tol
        bad = lo | hi
        if bad.any():
            k, j = (int(v[0]) for v in np.nonzero(bad))
            i0, i1 = int(path.waypoint_index[k]), int(path.waypoint_index[k + 1])
            raise InfeasibleTrajectory(
                f"waypoints: the smooth path between waypoints {i0} and {i1} leaves "
                f"robot.qlim on joint {j} (reaches {q[k, j]:.6g}, limits "
                f"[{ql[j, 0]:.6g}, {ql[j, 1]:.6g}]); move the waypoints away from the "
                "limit or add one between them",
                argument="waypoints",
                segment=k,
                joint=j,
            )


# ==================================================================== TOPP-RA
@dataclass(frozen=True)
class ToppResult:
    """Result of :func:`topp` on a grid.

    Attributes:
        s: (N+1,) grid of the path parameter (``JointPath`` units).
        x: (N+1,) ``ṡ²`` at the grid points.
        u: (N,) ``s̈`` on each interval.
        t: (N+1,) times of the grid points [s].
        overshoot: largest relative limit violation found between grid points
            after the tightening (≤ ``tol``).
        iterations: number of TOPP-RA solves (1 + tightening rounds).
    """

    s: Array
    x: Array
    u: Array
    t: Array
    overshoot: float
    iterations: int


def _grid(path: JointPath, n_grid: int) -> Array:
    """Grid containing every knot, with intervals of near-equal length."""
    L = path.length
    per = np.maximum(2, np.ceil(np.diff(path.knots) / L * n_grid).astype(int))
    parts = [
        np.linspace(path.knots[k], path.knots[k + 1], per[k] + 1)[:-1]
        for k in range(per.size)
    ]
    parts.append(np.array([L]))
    return np.concatenate(parts)


def _dynamics_abc(
    robot: Any, q: Array, dq: Array, ddq: Array
) -> tuple[Array, Array, Array]:
    """Return a(s), b(s), c(s) (each (m, n)) of τ = a s̈ + b ṡ² + c along a path."""
    m, n = q.shape
    a = np.empty((m, n))
    b = np.empty((m, n))
    c = np.empty((m, n))
    zero = np.zeros(n)
    for i in range(m):
        g = robot.gravity(q[i])
        c[i] = g
        a[i] = robot.inverse_dynamics(q[i], zero, dq[i]) - g
        b[i] = robot.inverse_dynamics(q[i], dq[i], ddq[i]) - g
    return a, b, c


def _ragged(
    mask: Array, a: Array, b: Array, fa: float, fb: float
) -> list[list[tuple[float, float]]]:
    """Per-row lists of the pairs ``(a, b)`` where ``mask`` holds.

    A row without any entry gets one neutral line ``(fa, fb)`` (so that the
    passes never take the min/max of an empty list).
    """
    m = a.shape[0]
    if a.shape[1] == 0:
        return [[(fa, fb)] for _ in range(m)]
    empty = ~mask.any(axis=1)
    if empty.any():
        a = np.where(mask, a, fa)
        b = np.where(mask, b, fb)
        mask = mask.copy()
        mask[empty, 0] = True
    flat = list(zip(a[mask].tolist(), b[mask].tolist(), strict=True))
    ends = np.cumsum(mask.sum(axis=1)).tolist()
    return [flat[i:j] for i, j in zip([0, *ends[:-1]], ends, strict=True)]


class _Stages:
    """Stage lines ``u ≥ il + sl x`` (lower) and ``u ≤ iu + su x`` (upper).

    Built from two-sided rows ``lo ≤ A u + B x ≤ hi`` (arrays (N, r)); also holds
    the stage-only feasible interval ``[slo, shi]`` of x (all lower/upper pairs,
    ``0 ≤ x ≤ xvel``) and the per-stage coefficient lists of the backward and
    forward passes (ragged: only the lines that matter on that stage).

    ``A`` and ``B`` do not change between tightening rounds (only the bounds do):
    everything that depends on them alone is computed once here, and
    :meth:`update` rebuilds the lines of the given stages only.
    """

    def __init__(self, A: Array, B: Array, s: Array) -> None:
        self.N = N = A.shape[0]
        eps = 1e-12 * max(1.0, float(np.abs(A).max(initial=0.0)))
        pos = A > eps
        neg = A < -eps
        zer = ~(pos | neg)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            Ainv = np.where(zer, 0.0, 1.0 / np.where(zer, 1.0, A))
            slope = np.where(zer, 0.0, -B * Ainv)
        bp = zer & (B > 0)
        bn = zer & (B < 0)
        self._pos, self._neg, self._Ainv, self._slope = pos, neg, Ainv, slope
        self._bp, self._bn, self._b0 = bp, bn, zer & (B == 0)
        self._Bs = np.where(bp | bn, B, 1.0)
        self._h = (0.5 / np.diff(s))[:, None]
        self.h = self._h[:, 0].tolist()
        none: list[Any] = [None] * N
        self.slo, self.shi = [0.0] * N, [0.0] * N
        self.c2hi, self.c2lo = [0.0] * N, [0.0] * N
        self.has_lw1 = [False] * N
        self.up1, self.lw1 = list(none), list(none)
        self.up2, self.lw2 = list(none), list(none)
        self.upper, self.lower = list(none), list(none)

    def update(self, lo: Array, hi: Array, xvel: Array, idx: Array | None) -> None:
        """(Re)build the stages ``idx`` (all when None) from bounds (N, r)."""
        sel: Any = slice(None) if idx is None else idx
        pos, neg, Ainv, slope = (
            self._pos[sel],
            self._neg[sel],
            self._Ainv[sel],
            self._slope[sel],
        )
        bp, bn, b0, Bs = self._bp[sel], self._bn[sel], self._b0[sel], self._Bs[sel]
        lo, hi, h = lo[sel], hi[sel], self._h[sel]
        xv = xvel[:-1][sel]
        inf = np.inf
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            iu = np.where(pos, hi * Ainv, np.where(neg, lo * Ainv, inf))
            il = np.where(pos, lo * Ainv, np.where(neg, hi * Ainv, -inf))
            iu = np.where(np.isnan(iu), inf, iu)
            il = np.where(np.isnan(il), -inf, il)
            # x-only rows: lo <= B x <= hi
            xlo = np.where(bp, lo / Bs, np.where(bn, hi / Bs, -inf))
            xhi = np.where(bp, hi / Bs, np.where(bn, lo / Bs, inf))
            xhi = np.where(b0 & ((lo > 0) | (hi < 0)), -inf, xhi)
            xlo = np.where(np.isnan(xlo), -inf, xlo).max(axis=1)
            xhi = np.where(np.isnan(xhi), inf, xhi).min(axis=1)
            # drop lines that another single line dominates on [0, xvel] (sound:
            # every controllable x lies there); keeps the Python passes short
            x0 = np.maximum(xlo, 0.0)
            x1 = np.minimum(xhi, xv)
            x1 = np.where(x1 < x0, x0, x1)
            il, sl = _prune(il, slope, x0, x1, lower=True)
            iu, su = _prune(iu, slope, x0, x1, lower=False)
            # pairwise (lower k, upper m): (sl_k - su_m) x <= iu_m - il_k
            d = sl[:, :, None] - su[:, None, :]
            r = iu[:, None, :] - il[:, :, None]
            ub = np.where(d > 0, r / np.where(d > 0, d, 1.0), inf)
            lb = np.where(d < 0, r / np.where(d < 0, d, 1.0), -inf)
            ub = np.where((d == 0) & (r < 0), -inf, ub)
            ub = np.where(np.isnan(ub), inf, ub)
            lb = np.where(np.isnan(lb), -inf, lb)
            sxlo = np.maximum(lb.max(axis=(1, 2), initial=-inf), xlo)
            sxhi = np.minimum(ub.min(axis=(1, 2), initial=inf), xhi)
            # backward: new upper line u <= (y_hi - x) h against the lower lines
            d1 = sl + h
            fin_l = np.isfinite(il)
            a1 = h / d1
            b1 = -il / d1
            up1 = fin_l & (d1 > 0)
            lw1 = fin_l & (d1 < 0)
            # backward: new lower line u >= (y_lo - x) h against the upper lines
            d2 = -h - su
            fin_u = np.isfinite(iu)
            a2 = -h / d2
            b2 = iu / d2
            up2 = fin_u & (d2 > 0)
            lw2 = fin_u & (d2 < 0)
            c2hi = np.where(up2, b2, inf).min(axis=1, initial=inf)
            c2lo = np.where(lw2, b2, -inf).max(axis=1, initial=-inf)
        new = {
            "slo": np.maximum(sxlo, 0.0).tolist(),
            "shi": np.minimum(sxhi, xv).tolist(),
            "c2hi": c2hi.tolist(),
            "c2lo": c2lo.tolist(),
            "has_lw1": lw1.any(axis=1).tolist(),
        }
        pairs = {
            "up1": _ragged(up1, a1, b1, 0.0, inf),
            "lw1": _ragged(lw1, a1, b1, 0.0, -inf),
            "up2": _ragged(up2, a2, b2, 0.0, inf),
            "lw2": _ragged(lw2, a2, b2, 0.0, -inf),
            "upper": _ragged(fin_u, iu, su, inf, 0.0),
            "lower": _ragged(fin_l, il, sl, -inf, 0.0),
        }
        if idx is None:
            for k, v in new.items():
                setattr(self, k, v)
            for k, v in pairs.items():
                setattr(self, k, v)
            return
        rows = idx.tolist()
        for k, v in new.items():
            dst = getattr(self, k)
            for j, i in enumerate(rows):
                dst[i] = v[j]
        for k, v in pairs.items():
            dst = getattr(self, k)
            for j, i in enumerate(rows):
                dst[i] = v[j]


def _prune(
    icpt: Array, slope: Array, x0: Array, x1: Array, *, lower: bool
) -> tuple[Array, Array]:
    """Keep the lines of each row not dominated by another one on [x0, x1].

    ``lower``: lines bound u from below (the max matters); else from above (the
    min matters). Line m dominates line k when it is at least as binding at both
    ends, strictly at one of them (or, for identical lines, m comes first). Sorted
    by (value at x0, value at x1, index), a line is dominated exactly when the
    running maximum of the x1 values before it reaches its own: O(r log r) per
    row instead of all r² pairs. Rows are compacted to the widest kept count;
    padding is a neutral line (intercept ∓inf, slope 0).
    """
    finite = np.isfinite(icpt)
    sl = np.where(finite, slope, 0.0)
    bounded = np.isfinite(x1)
    x1b = np.where(bounded, x1, x0)
    sign = 1.0 if lower else -1.0
    v0 = np.where(finite, sign * (icpt + sl * x0[:, None]), -np.inf)
    v1 = np.where(finite, sign * (icpt + sl * x1b[:, None]), -np.inf)
    m, r = icpt.shape
    if r == 0 or m == 0:
        return icpt, sl
    order = np.lexsort((-v1, -v0), axis=1)
    v1s = np.take_along_axis(v1, order, axis=1)
    before = np.empty_like(v1s)
    before[:, 0] = -np.inf
    np.maximum.accumulate(v1s[:, :-1], axis=1, out=before[:, 1:])
    dom_sorted = before >= v1s
    dominated = np.empty_like(dom_sorted)
    np.put_along_axis(dominated, order, dom_sorted, axis=1)
    keep = finite & ~(dominated & bounded[:, None])
    width = max(int(keep.sum(axis=1).max(initial=0)), 1)
    order = np.argsort(~keep, axis=1, kind="stable")[:, :width]
    kk = np.take_along_axis(keep, order, axis=1)
    neutral = -np.inf if lower else np.inf
    out_i = np.where(kk, np.take_along_axis(icpt, order, axis=1), neutral)
    out_s = np.where(kk, np.take_along_axis(sl, order, axis=1), 0.0)
    return out_i, out_s


@dataclass
class _Solution:
    """One round's pass results, kept to warm-start the next round."""

    klo: list[float]
    khi: list[float]
    x: list[float]
    u: list[float]


def _solve(
    st: _Stages, prev: _Solution | None = None, changed: Array | None = None
) -> tuple[_Solution | None, int]:
    """Backward controllable sets then greedy forward pass.

    With ``prev`` (the previous round's solution) and ``changed`` (sorted indices
    of the stages rebuilt since), only what can differ is recomputed: the
    backward pass starts at the last changed stage and stops, below the first
    one, where a controllable set equals the previous one (every set below it is
    then equal too); the forward pass starts at the first stage whose data or
    next set changed and stops, past the last one, where ``x`` equals the
    previous round's. The result is identical to a full solve.

    Returns ``(solution, bad)`` with ``bad = -1`` on success, otherwise the
    index of the grid point whose controllable set is empty (solution None).
    """
    N = st.N
    slo, shi, c2hi, c2lo = st.slo, st.shi, st.c2hi, st.c2lo
    up1, lw1, up2, lw2 = st.up1, st.lw1, st.up2, st.lw2
    has_lw1 = st.has_lw1
    if prev is None or changed is None:
        klo = [0.0] * (N + 1)
        khi = [0.0] * (N + 1)  # K_N = {0}: at rest at the end
        top, imin = N - 1, 0
        old_lo = old_hi = None
    else:
        if changed.size == 0:
            return prev, -1
        old_lo, old_hi = prev.klo, prev.khi
        klo, khi = list(old_lo), list(old_hi)
        imin, top = int(changed[0]), int(changed[-1])
    kmin, kmax = N + 1, -1
    y_hi, y_lo = khi[top + 1], klo[top + 1]
    reached0 = True
    for i in range(top, -1, -1):
        hi_i = shi[i]
        lo_i = slo[i]
        v = min([a * y_hi + b for a, b in up1[i]])
        if v < hi_i:
            hi_i = v
        if has_lw1[i]:
            v = max([a * y_hi + b for a, b in lw1[i]])
            if v > lo_i:
                lo_i = v
        if y_lo == 0.0:
            if c2hi[i] < hi_i:
                hi_i = c2hi[i]
            if c2lo[i] > lo_i:
                lo_i = c2lo[i]
        else:
            v = min([a * y_lo + b for a, b in up2[i]])
            if v < hi_i:
                hi_i = v
            v = max([a * y_lo + b for a, b in lw2[i]])
            if v > lo_i:
                lo_i = v
        if not hi_i >= lo_i - 1e-12 * max(1.0, abs(hi_i)):
            return None, i
        if hi_i < lo_i:
            hi_i = lo_i
        if old_lo is not None:
            if lo_i == old_lo[i] and hi_i == old_hi[i]:
                if i < imin:
                    reached0 = False
                    break
            else:
                kmin = i
                if kmax < 0:
                    kmax = i
        klo[i] = lo_i
        khi[i] = hi_i
        y_hi, y_lo = hi_i, lo_i
    if reached0 and klo[0] > 1e-12:
        return None, 0
    upper, lower = st.upper, st.lower
    hs = st.h
    if old_lo is None or prev is None:
        x = [0.0] * (N + 1)
        u = [0.0] * N
        start, last = 0, N
        old_x: list[float] = x
    else:
        old_x = prev.x
        x, u = list(old_x), list(prev.u)
        start = max(min(imin, kmin - 1), 0)
        last = max(top, kmax - 1)
    xi = x[start]
    for i in range(start, N):
        if i > last and xi == old_x[i]:
            break
        hh = hs[i]
        umax = (khi[i + 1] - xi) * hh
        v = min([a + b * xi for a, b in upper[i]])
        if v < umax:
            umax = v
        umin = (klo[i + 1] - xi) * hh
        v = max([a + b * xi for a, b in lower[i]])
        if v > umin:
            umin = v
        ui = umax if umax >= umin else umin
        xn = xi + ui / hh
        if xn < klo[i + 1]:
            xn = klo[i + 1]
        elif xn > khi[i + 1]:
            xn = khi[i + 1]
        if i == N - 1:
            xn = 0.0
        u[i] = (xn - xi) * hh
        x[i + 1] = xn
        xi = xn
    return _Solution(klo, khi, x, u), -1


_FRACS = (0.0, 0.5, 1.0)
_VFRACS = np.array([0.25, 0.5, 0.75])


def _stage_rows(
    pts: list[tuple[Array, Array]],
    delta: Array,
    acc: Array,
    acc_scale: Array,
    tau_pts: list[tuple[Array, Array, Array]] | None,
    tau: Array,
    tau_scale: Array,
    xvel_mid: Array,
) -> tuple[Array, Array, Array, Array]:
    """Two-sided rows lo <= A u + B x <= hi of every stage.

    Constraints at the fractions ``_FRACS`` of each interval, where
    ``x(f) = x + 2 f Δ u``; ``pts[k] = (q′, q″)`` at fraction k, (N, n) each.
    """
    amax = acc[None, :] * acc_scale[:, None]
    As, Bs, los, his = [], [], [], []
    two_d = 2 * delta[:, None]
    for f, (dq, ddq) in zip(_FRACS, pts, strict=False):
        As.append(dq + f * two_d * ddq)
        Bs.append(ddq)
        los.append(-amax)
        his.append(amax)
    if tau_pts is not None:
        tm = tau[None, :] * tau_scale[:, None]
        for f, (a, b, c) in zip(_FRACS, tau_pts, strict=False):
            As.append(a + f * two_d * b)
            Bs.append(b)
            los.append(-tm - c)
            his.append(tm - c)
    # velocity inside the interval: x + 2 f Δ u <= xvel(f)
    k = xvel_mid.shape[1]
    fr = np.arange(1, k + 1) / (k + 1)
    As.append(2 * delta[:, None] * fr[None, :])
    Bs.append(np.ones((delta.size, k)))
    los.append(np.full((delta.size, k), -np.inf))
    his.append(xvel_mid)
    A = np.concatenate(As, axis=1)
    B = np.concatenate(Bs, axis=1)
    lo = np.concatenate(los, axis=1)
    hi = np.concatenate(his, axis=1)
    keep = np.isfinite(lo).any(axis=0) | np.isfinite(hi).any(axis=0)
    return A[:, keep], B[:, keep], lo[:, keep], hi[:, keep]


def _xvel(dq: Array, vel: Array, scale: Array) -> Array:
    with np.errstate(divide="ignore", over="ignore"):
        ratio = (vel[None, :] * scale[:, None]) / np.abs(dq)
        return np.min(ratio, axis=1) ** 2


def _followable(xvel: Array, xvel_mid: Array) -> Array:
    r"""Lower the grid-point velocity bound so that the bound can be followed.

    ``x`` is linear in ``s`` on an interval, while the velocity bound ``x ≤
    xvel(s)`` is imposed at interior fractions too (``xvel_mid``). Where
    ``xvel`` is convex the chord between two grid values lies above it: a
    motion that reaches ``xvel_i`` exactly must then leave it steeply to pass
    the interior points, lands far below ``xvel_{i+1}``, climbs back on the
    next interval, and so on — the greedy forward pass alternates between the
    two and ``s̈`` (hence ``q̈`` and the torques) zig-zags for as long as the
    motion rides the maximum-velocity curve. Scaling the grid values so that
    every chord between neighbours passes the interior points removes that
    (``x_i = xvel_i`` is then followed by ``x_{i+1} = xvel_{i+1}``); the cost
    is the chord excess, second order in the interval length. Intervals whose
    chord exceeds the bound by more than a factor 2 are left alone (see below).
    """
    k = xvel_mid.shape[1]
    fr = np.arange(1, k + 1) / (k + 1)
    x0 = xvel[:-1, None]
    x1 = xvel[1:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        chord = (1.0 - fr) * x0 + fr * x1
        c = np.where(np.isfinite(chord) & (chord > 0), xvel_mid / chord, 1.0).min(
            axis=1
        )
    # where the bound varies by a large factor within one interval (next to
    # q′ = 0, e.g. at the path ends) the motion is far below it anyway: leave it
    c = np.where(c < 0.5, 1.0, np.minimum(c, 1.0))
    scale = np.ones_like(xvel)
    scale[:-1] = c
    scale[1:] = np.minimum(scale[1:], c)
    return xvel * scale


def _times(s: Array, x: Array) -> Array:
    sd = np.sqrt(np.maximum(x, 0.0))
    denom = sd[:-1] + sd[1:]
    dt = 2 * np.diff(s) / denom
    return np.concatenate([[0.0], np.cumsum(dt)])


def topp(
    path: JointPath,
    limits: ResolvedLimits,
    *,
    robot: Any = None,
    n_grid: int = 400,
    tol: float = 1e-6,
    max_rounds: int = 30,
    stage_solver: str = "closed_form",
    margin: float = 3e-4,
) -> ToppResult:
    """Time-optimal parameterisation of ``path`` by reachability analysis.

    Args:
        path: the geometric path.
        limits: resolved per-joint limits; ``torque`` is used when finite (needs
            ``robot``).
        robot: the dynamics model for torque limits.
        n_grid: approximate number of grid intervals (each knot is a grid point).
        tol: allowed relative overshoot of any limit between grid points.
        max_rounds: limit on tightening rounds.
        stage_solver: only ``"closed_form"`` (exact 2-D LPs) for now.
        margin: relative margin of the first solve (tightening starts there).

    Returns:
        The :class:`ToppResult`.

    Raises:
        InfeasibleTrajectory: the limits admit no motion along the path (the
            message gives s, normalised to [0, 1], and the path segment).
        PlanningError: the tightening did not converge.
    """
    s = _grid(path, n_grid)
    N = s.size - 1
    delta = np.diff(s)
    vel, acc, tau = limits.velocity, limits.acceleration, limits.torque
    use_tau = robot is not None and np.isfinite(tau).any()
    if np.isinf(acc).all() and not use_tau:
        raise InvalidArgument(
            "limits must give a finite acceleration (or torque) limit for at least "
            "one joint to time-parameterise a path",
            argument="limits",
        )
    if stage_solver != "closed_form":
        raise InvalidArgument(
            f"stage_solver must be 'closed_form', got {stage_solver!r}",
            argument="stage_solver",
        )
    # path derivatives at the grid points and the interval midpoints
    q, dq, ddq = path.evaluate(s)
    eps = 1e-12 * delta
    _, dq0, ddq0 = path.evaluate(s[:-1] + eps)
    qm, dqm, ddqm = path.evaluate(s[:-1] + 0.5 * delta)
    _, dqv, _ = path.evaluate((s[:-1, None] + delta[:, None] * _VFRACS).ravel())
    dqv = dqv.reshape(N, _VFRACS.size, -1)
    _, dq1, ddq1 = path.evaluate(s[1:] - eps)
    pts = [(dq0, ddq0), (dqm, ddqm), (dq1, ddq1)]
    tau_pts = None
    if use_tau:
        abc = _dynamics_abc(robot, q, dq, ddq)
        abc_m = _dynamics_abc(robot, qm, dqm, ddqm)
        tau_pts = [
            tuple(v[:-1] for v in abc),
            abc_m,
            tuple(v[1:] for v in abc),
        ]
    tau_abc = abc if use_tau else None
    # first guess: a small margin (the typical in-interval overshoot at this grid
    # density) so that one solve usually passes the check; the check then decides
    acc_scale = np.full(N, 1.0 - margin)
    vel_scale = np.full(N + 1, 1.0 - margin)
    velm_scale = np.full(N, 1.0 - margin)
    tau_scale = np.full(N, 1.0 - margin)
    worst = math.inf
    checker = _Checker(path, s, vel, acc, tau, robot if use_tau else None)
    stages: _Stages | None = None
    sol: _Solution | None = None
    prev_lo = prev_hi = prev_xvel = prev_x = prev_u = None
    ra = rv = rt = np.zeros(N)
    for rounds in range(1, max_rounds + 1):
        xvel = _xvel(dq, vel, vel_scale)
        xvel_mid = _xvel(
            dqv.reshape(-1, dqv.shape[2]), vel, np.repeat(velm_scale, _VFRACS.size)
        ).reshape(N, -1)
        xvel = _followable(xvel, xvel_mid)
        A, B, lo, hi = _stage_rows(
            pts, delta, acc, acc_scale, tau_pts, tau, tau_scale, xvel_mid
        )
        if stages is None or prev_lo is None or lo.shape != prev_lo.shape:
            # first round: every stage, every interval
            stages = _Stages(A, B, s)
            stages.update(lo, hi, xvel, None)
            sol, bad = _solve(stages)
        else:
            # tightening round: only the stages whose bounds changed are rebuilt,
            # and the passes re-run only where the solution can differ
            ch = np.flatnonzero(
                (lo != prev_lo).any(axis=1)
                | (hi != prev_hi).any(axis=1)
                | (xvel[:-1] != prev_xvel[:-1])
            )
            stages.update(lo, hi, xvel, ch)

            sol, bad = _solve(stages, sol, ch)
        if bad >= 0 or sol is None:
            _raise_infeasible(path, s, bad, q, tau_abc, limits, rounds)
            raise AssertionError("unreachable")  # pragma: no cover
        x = np.array(sol.x)
        u = np.array(sol.u)
        if prev_x is None:
            ra, rv, rt = checker.ratios(x, u)
        else:
            # the check of an interval depends on its x at both ends and its u only
            changed_iv = np.flatnonzero(
                (x[:-1] != prev_x[:-1]) | (x[1:] != prev_x[1:]) | (u != prev_u)
            )
            if changed_iv.size:
                ra, rv, rt = ra.copy(), rv.copy(), rt.copy()
                ra[changed_iv], rv[changed_iv], rt[changed_iv] = checker.ratios(
                    x, u, changed_iv
                )
        prev_lo, prev_hi, prev_xvel, prev_x, prev_u = lo, hi, xvel, x, u
        worst = max(ra.max(initial=0.0), rv.max(initial=0.0), rt.max(initial=0.0))
        if worst <= 1.0 + tol:
            t = _times(s, x)
            return ToppResult(s, x, u, t, max(worst - 1.0, 0.0), rounds)
        # scale the offending intervals' limits by twice the overshoot (one
        # round usually suffices; the duration cost is ~ the overshoot)
        shrink = 1.0 / (1.0 + 2 * tol)
        ia = ra > 1.0 + tol
        acc_scale[ia] *= shrink / ra[ia] ** 2
        it = rt > 1.0 + tol
        tau_scale[it] *= shrink / rt[it] ** 2
        iv = np.flatnonzero(rv > 1.0 + tol)
        f = shrink / rv[iv] ** 2
        vel_scale[iv] *= f
        vel_scale[iv + 1] *= f
        velm_scale[iv] *= f
    raise PlanningError(
        f"limits: TOPP-RA tightening did not bring the overshoot below tol={tol:g} "
        f"in {max_rounds} rounds (worst ratio {worst:.6g}); raise n_grid",
        argument="limits",
    )


def _interval_polys(path: JointPath, s: Array) -> tuple[Array, ...]:
    """q′ and q″ on each grid interval as polynomials in the fraction f ∈ [0, 1].

    Returns ``(α0, α1, α2, β0, β1)``, each (N, n): ``q′ = α0 + α1 f + α2 f²``,
    ``q″ = β0 + β1 f``.
    """
    delta = np.diff(s)[:, None]
    piece = path.piece(0.5 * (s[:-1] + s[1:]))
    c = path.coeffs[piece]
    d0 = (s[:-1] - path.knots[piece])[:, None]
    c1, c2, c3 = c[:, 1], c[:, 2], c[:, 3]
    a0 = c1 + d0 * (2 * c2 + 3 * c3 * d0)
    a1 = (2 * c2 + 6 * c3 * d0) * delta
    a2 = 3 * c3 * delta**2
    b0 = 2 * c2 + 6 * c3 * d0
    b1 = 6 * c3 * delta
    return a0, a1, a2, b0, b1


def _quad_absmax(k0: Array, k1: Array, k2: Array) -> Array:
    """Max over f ∈ [0, 1] of |k0 + k1 f + k2 f²| (elementwise)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        fv = np.where(k2 != 0, -k1 / (2 * np.where(k2 != 0, k2, 1.0)), 0.0)
    fv = np.clip(fv, 0.0, 1.0)
    return np.maximum.reduce(
        [np.abs(k0), np.abs(k0 + k1 + k2), np.abs(k0 + fv * (k1 + fv * k2))]
    )


class _Checker:
    """Per-interval worst ratio |value| / limit on the continuous motion.

    On interval i, ``x(f) = χ0 + χ1 f`` (f ∈ [0, 1]), ``q̈ = q′ u + q″ x`` is a
    quadratic in f (maximum exact: ends and vertex) and ``q̇² = q′² x`` a quintic
    whose interior critical points solve a quadratic (also exact). Torque is
    sampled at ``n_tau`` interior points and the ends.

    The grid does not change between tightening rounds: the path polynomials of
    every interval and the dynamics terms at the torque sample points are
    computed once, and :meth:`ratios` evaluates any subset of intervals.
    """

    def __init__(
        self,
        path: JointPath,
        s: Array,
        vel: Array,
        acc: Array,
        tau: Array,
        robot: Any,
        n_tau: int = 6,
    ) -> None:
        self.path, self.s = path, s
        self.vel, self.acc, self.tau, self.robot = vel, acc, tau, robot
        self.delta = np.diff(s)[:, None]
        self.polys = _interval_polys(path, s)
        self.acc_fin = np.isfinite(acc)
        self.vel_fin = np.isfinite(vel)
        self.ft = np.linspace(0.0, 1.0, n_tau + 2)
        self.ft[0] = 1e-12
        self.ft[-1] = 1.0 - 1e-12
        self._abc: tuple[Array, Array, Array] | None = None

    def _torque_terms(self) -> tuple[Array, Array, Array]:
        if self._abc is None:
            s, ft = self.s, self.ft
            st = (s[:-1, None] + self.delta * ft[None, :]).ravel()
            qt, dqt, ddqt = self.path.evaluate(st)
            a, b, c = _dynamics_abc(self.robot, qt, dqt, ddqt)
            m = ft.size
            self._abc = (
                a.reshape(-1, m, a.shape[1]),
                b.reshape(-1, m, b.shape[1]),
                c.reshape(-1, m, c.shape[1]),
            )
        return self._abc

    def ratios(
        self, x: Array, u: Array, idx: Array | None = None
    ) -> tuple[Array, Array, Array]:
        """(acceleration, velocity, torque) worst ratios on intervals ``idx``."""
        sel: Any = slice(None) if idx is None else idx
        a0, a1, a2, b0, b1 = (p[sel] for p in self.polys)
        delta = self.delta[sel]
        xs = x[:-1][sel]
        us = u[sel]
        M = us.shape[0]
        chi0 = np.maximum(xs, 0.0)[:, None]
        chi1 = (2 * us)[:, None] * delta
        uu = us[:, None]
        vel, acc, tau = self.vel, self.acc, self.tau
        # acceleration
        amax = _quad_absmax(
            a0 * uu + b0 * chi0, a1 * uu + b1 * chi0 + b0 * chi1, a2 * uu + b1 * chi1
        )
        with np.errstate(divide="ignore", invalid="ignore"):
            ra = np.where(self.acc_fin, amax / acc, 0.0).max(axis=1, initial=0.0)
        # velocity: critical points of q'(f)^2 x(f): 5 α2 χ1 f² + (3 α1 χ1 + 4 α2
        # χ0) f + (2 α1 χ0 + α0 χ1) = 0
        A = 5 * a2 * chi1
        B = 3 * a1 * chi1 + 4 * a2 * chi0
        C = 2 * a1 * chi0 + a0 * chi1
        with np.errstate(divide="ignore", invalid="ignore"):
            disc = np.sqrt(np.maximum(B * B - 4 * A * C, 0.0))
            lin = np.abs(A) <= 1e-14 * (np.abs(B) + np.abs(C) + 1e-300)
            r_lin = np.where(B != 0, -C / np.where(B != 0, B, 1.0), 0.0)
            den = np.where(lin, 1.0, 2 * A)
            r1 = np.where(lin, r_lin, (-B + disc) / den)
            r2 = np.where(lin, r_lin, (-B - disc) / den)

        def g(f: Array) -> Array:
            qp = a0 + f * (a1 + f * a2)
            return qp * qp * np.maximum(chi0 + chi1 * f, 0.0)

        vmax2 = np.maximum.reduce(
            [
                g(np.zeros_like(a0)),
                g(np.ones_like(a0)),
                g(np.clip(r1, 0.0, 1.0)),
                g(np.clip(r2, 0.0, 1.0)),
            ]
        )
        with np.errstate(divide="ignore", invalid="ignore"):
            rv = np.where(self.vel_fin, np.sqrt(vmax2) / vel, 0.0).max(
                axis=1, initial=0.0
            )
        rt = np.zeros(M)
        if self.robot is not None and M:
            ta, tb, tc = (v[sel] for v in self._torque_terms())
            ft = self.ft
            xt = np.maximum(chi0 + chi1 * ft[None, :], 0.0)[:, :, None]
            ut = us[:, None, None]
            tq = ta * ut + tb * xt + tc
            with np.errstate(divide="ignore", invalid="ignore"):
                rt = (np.abs(tq) / tau).max(axis=(1, 2))
        return ra, rv, rt


def _overshoot(
    path: JointPath,
    s: Array,
    x: Array,
    u: Array,
    vel: Array,
    acc: Array,
    tau: Array,
    robot: Any,
    n_tau: int = 6,
) -> tuple[Array, Array, Array]:
    """Per-interval worst ratio |value| / limit on the continuous motion.

    One-shot form of :class:`_Checker` (all intervals).
    """
    return _Checker(path, s, vel, acc, tau, robot, n_tau).ratios(x, u)


def _raise_infeasible(
    path: JointPath,
    s: Array,
    i: int,
    q: Array,
    tau_abc: tuple[Array, Array, Array] | None,
    limits: ResolvedLimits,
    rounds: int,
) -> None:
    si = float(s[i])
    frac = si / path.length
    seg = int(path.piece(np.array([si]))[0])
    wp = path.waypoint_index
    joint = None
    detail = ""
    if tau_abc is not None:
        # torque cannot even hold the arm at rest (gravity) somewhere near here
        c = tau_abc[2]
        lo, hi = max(i - 1, 0), min(i + 2, c.shape[0])
        over = np.abs(c[lo:hi]) / limits.torque
        k, j = np.unravel_index(int(np.argmax(over)), over.shape)
        if over[k, j] > 1.0:
            joint = int(j)
            si = float(s[lo + k])
            frac = si / path.length
            seg = min(int(path.piece(np.array([si]))[0]), wp.size - 2)
            detail = (
                f"; gravity torque on joint {joint} is {c[lo + k, j]:.4g} N·m, above "
                f"its limit {limits.torque[j]:.4g}"
            )
    raise InfeasibleTrajectory(
        f"limits: no time parameterisation satisfies the limits at s = {frac:.4f} "
        f"(path parameter {si:.4g}) on path segment {seg}, between waypoints "
        f"{int(wp[seg])} and {int(wp[seg + 1])}{detail}",
        argument="limits",
        s=frac,
        index=int(wp[seg]),
        segment=seg,
        joint=joint,
        tightening_round=rounds,
    )


# ------------------------------------------------------ trajectory assembly
def _poly_mul(a: Array, b: Array) -> Array:
    """Row-wise product of polynomials (K, p) x (K, r) -> (K, p + r - 1)."""
    out = np.zeros((a.shape[0], a.shape[1] + b.shape[1] - 1))
    for i in range(a.shape[1]):
        out[:, i : i + b.shape[1]] += a[:, i : i + 1] * b
    return out


def path_trajectory(
    path: JointPath, res: ToppResult, *, label: str = "through"
) -> Trajectory:
    """Compose ``q(s)`` with the TOPP ``s(t)`` into a piecewise degree-6 Trajectory."""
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
        metadata={
            "waypoint_times": t[kidx].tolist(),
            "topp": {
                "grid_points": int(N + 1),
                "overshoot": float(res.overshoot),
                "rounds": res.iterations,
            },
        },
    )


def through(
    robot: Any,
    waypoints: Any,
    limits: Limits | None = None,
    *,
    n_grid: int = 400,
    tol: float = 1e-6,
    torque: bool | None = None,
    jerk_limited: bool = False,
    stage_solver: str = "closed_form",
    label: str = "through",
) -> Trajectory:
    r"""Return the time-optimal motion along a C² joint path through ``waypoints``.

    The path is :class:`planner.path.JointPath` (clamped cubic spline in the
    chord-length parameter, zero velocity at both ends), parameterised by TOPP-RA
    under joint velocity, acceleration and (when finite) torque limits; see the
    module docstring. The motion starts and ends at rest and passes exactly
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
        n_grid: approximate number of TOPP grid intervals.
        tol: allowed relative overshoot of any limit between grid points.
        torque: enforce torque limits (default: when any is finite).
        jerk_limited: build the ruckig-chained jerk-limited variant.
        stage_solver: only ``"closed_form"`` for now.
        label: segment label.

    Returns:
        The trajectory; ``metadata["topp"]`` holds grid size and overshoot.

    Raises:
        InvalidArgument: bad waypoints (shape, NaN, outside qlim, fewer than two
            distinct) or limits.
        InfeasibleTrajectory: the limits admit no motion (names s and segment).
    """
    n = robot.n
    W = as_array(waypoints, (None, n), "waypoints")
    if W.shape[0] < 2:
        raise InvalidArgument(
            f"waypoints must be an array of shape (m, {n}) with m >= 2, got shape "
            f"{W.shape}",
            argument="waypoints",
        )
    for k in range(W.shape[0]):
        _check_q(W[k], robot, f"waypoints[{k}]")
    n_grid = int(as_scalar(n_grid, "n_grid", positive=True))
    tol = as_scalar(tol, "tol", positive=True)
    lim = resolve(limits, robot)
    if torque is None:
        torque = bool(np.isfinite(lim.torque).any())
    path = JointPath(W)
    _check_path_within_qlim(path, robot)
    res = topp(
        path,
        lim,
        robot=robot if torque else None,
        n_grid=n_grid,
        tol=tol,
        stage_solver=stage_solver,
    )
    traj = path_trajectory(path, res, label=label)
    if not jerk_limited:
        return traj
    return _jerk_chain(path, res, lim, label, robot)


def _jerk_chain(
    path: JointPath, res: ToppResult, lim: ResolvedLimits, label: str, robot: Any
) -> Trajectory:
    """Ruckig segments between waypoints with via velocities from the TOPP profile."""
    W = path.waypoints
    idx = np.searchsorted(res.s, path.knots)
    idx = np.clip(idx, 0, res.s.size - 1)
    _, dq, _ = path.evaluate(path.knots)
    sd = np.sqrt(np.maximum(res.x[idx], 0.0))
    V = dq * sd[:, None]
    V[0] = 0.0
    V[-1] = 0.0
    vmax = lim.velocity
    V = np.clip(V, -vmax * (1 - 1e-9), vmax * (1 - 1e-9))
    parts = []
    for k in range(W.shape[0] - 1):
        try:
            seg = ruckig_segment(
                W[k],
                W[k + 1],
                lim.velocity,
                lim.acceleration,
                lim.jerk,
                v0=V[k],
                v1=V[k + 1],
                label=f"{label}[{k}]",
            )
        except InfeasibleTrajectory as err:
            raise InfeasibleTrajectory(
                f"limits: jerk-limited segment {k} (waypoints "
                f"{int(path.waypoint_index[k])} to {int(path.waypoint_index[k + 1])})"
                f" failed: {err}",
                argument="limits",
                segment=k,
            ) from err
        _check_extrema(
            seg,
            robot,
            "waypoints",
            f" of jerk-limited segment {k} (waypoints {int(path.waypoint_index[k])} "
            f"to {int(path.waypoint_index[k + 1])})",
        )
        parts.append(seg)
    out = Trajectory.concatenate(parts)
    ends = np.cumsum([0.0] + [p.duration for p in parts])
    return out.with_labels(
        metadata={
            "waypoint_times": ends.tolist(),
            "jerk_limited": True,
            "via_velocities": V.tolist(),
            "topp_duration": float(res.t[-1]),
        }
    )
