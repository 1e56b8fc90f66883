r"""Point-to-point motion with ruckig, and the jerk-limited chain through waypoints.

This is the only module that imports ruckig. Only single-segment offline
``Ruckig(n).calculate(input, trajectory)`` calls are made — never intermediate
waypoints (the community edition sends those to a cloud service).

**Point to point** (:func:`ptp`): ruckig's time-optimal, jerk-limited, time-
synchronised profile (Berscheid & Kröger, "Jerk-limited real-time trajectory
generation with arbitrary target states", RSS 2021); its duration is returned
unchanged. The per-DoF phase data (constant jerk per phase, plus the brake
pre-phase when starting outside the limits) are converted to a piecewise cubic
lazily, on the first sample, by :class:`RuckigPieces` (which pickles as the
arrays it builds).

Limits: every joint needs a finite acceleration limit — without one the optimum
jumps in velocity, which no robot can follow. Infinite jerk gives ruckig's
second-order (trapezoidal-velocity) profile, whose acceleration steps at the
phase switches. A jerk limit above :data:`JERK_UNLIMITED` is treated as
infinite (an acceleration ramp at that jerk lasts under a nanosecond, and
ruckig's root finding loses its precision there).

**Jerk-limited chain** (:func:`jerk_chain`): ruckig segments between
consecutive waypoints with given via velocities (zero via accelerations); each
segment is rest-free and jerk-limited, and passes its waypoints exactly.
"""

from __future__ import annotations

import math
import threading
from typing import Any

import numpy as np
import ruckig
from numpy.typing import NDArray

from robots.validation import as_vector

from .checks import check_within_qlim, qlim_bounds, require_finite_acceleration
from .errors import InfeasibleTrajectory
from .limits import Limits, resolve
from .trajectory import Segment, Trajectory

Array = NDArray[np.float64]

#: jerk limits above this [rad/s³ or m/s³] are treated as unlimited (see above)
JERK_UNLIMITED = 1e12
#: ruckig refuses motions longer than this [s] (its numerical range)
RUCKIG_MAX_DURATION = 7.6e3

_local = threading.local()
_OK = (ruckig.Result.Working, ruckig.Result.Finished)


def _ruckig_objects(n: int) -> tuple[Any, Any]:
    """Per-thread reusable ``(Ruckig(n), InputParameter(n))`` (ruckig keeps state)."""
    cache = getattr(_local, "cache", None)
    if cache is None:
        cache = _local.cache = {}
    objs = cache.get(n)
    if objs is None:
        objs = cache[n] = (ruckig.Ruckig(n), ruckig.InputParameter(n))
    return objs


# ------------------------------------------------------------ piece building
def _phases(
    rows: list[tuple[float, float, float, float, float]],
    t0: float,
    phase: Any,
    count: int,
) -> float:
    """Append ``(start, p, v, a, j)`` of the nonempty phases; return the end time."""
    ts, p, v, a, j = phase.t, phase.p, phase.v, phase.a, phase.j
    for i in range(count):
        if ts[i] > 0:
            rows.append((t0, p[i], v[i], a[i], j[i]))
            t0 += ts[i]
    return t0


def _phase_table(tr: Any, n: int) -> tuple[Array, Array]:
    """Start times (n, 10) and states (p, v, a, j) (n, 10, 4) of every phase."""
    profiles = tr.profiles[0]
    starts = np.full((n, 10), np.inf)
    states = np.zeros((n, 10, 4))
    for k in range(n):
        pr = profiles[k]
        rows: list[tuple[float, float, float, float, float]] = []
        t0 = _phases(rows, 0.0, pr.brake, 2) if pr.brake.duration > 0 else 0.0
        t0 = _phases(rows, t0, pr, 7)
        # after the profile: continue from the final state with zero jerk
        rows.append((t0, pr.p[7], pr.v[7], pr.a[7], 0.0))
        table = np.array(rows)
        starts[k, : len(rows)] = table[:, 0]
        states[k, : len(rows)] = table[:, 1:]
    return starts, states


def ruckig_pieces(tr: Any, n: int, duration: float) -> tuple[Array, Array]:
    """Convert a ruckig Trajectory into piecewise-cubic ``(breaks, coeffs)``.

    Each joint's profile is a sequence of constant-jerk phases (optional brake
    phases, then up to seven); the union of all phase starts cuts the motion into
    pieces on which every joint is one cubic. Vectorised over joints: the phase of
    each piece is found for all joints at once.

    Returns:
        ``breaks`` (K+1,) [s] and ``coeffs`` (K, 4, n), ascending powers of the
        local time.
    """
    starts, states = _phase_table(tr, n)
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


class FixedPieces:
    """A Trajectory piece builder that returns arrays it already holds."""

    __slots__ = ("breaks", "coeffs")

    def __init__(self, breaks: Array, coeffs: Array) -> None:
        self.breaks, self.coeffs = breaks, coeffs

    def __call__(self) -> tuple[Array, Array]:
        """Return ``(breaks, coeffs)``."""
        return self.breaks, self.coeffs


class RuckigPieces:
    """Lazy builder of a ruckig motion's piecewise cubic (see :func:`ruckig_pieces`).

    Holds the ruckig Trajectory until the first sample; pickles as the
    :class:`FixedPieces` of its arrays (ruckig objects do not pickle).
    """

    __slots__ = ("_tr", "_n", "_duration", "_arrays")

    def __init__(self, tr: Any, n: int, duration: float) -> None:
        self._tr, self._n, self._duration = tr, n, duration
        self._arrays: tuple[Array, Array] | None = None

    def __call__(self) -> tuple[Array, Array]:
        """Return ``(breaks, coeffs)`` (built once)."""
        if self._arrays is None:
            self._arrays = ruckig_pieces(self._tr, self._n, self._duration)
        return self._arrays

    def __reduce__(self) -> tuple[Any, tuple[Array, Array]]:
        """Pickle as :class:`FixedPieces` of the built arrays."""
        return FixedPieces, self()


# ---------------------------------------------------------------- ruckig call
def _duration_bound(d: Array, v: Array, a: Array, j: Array) -> tuple[Array, Array]:
    """Per-joint lower bounds (n, 3) on a rest-to-rest time, one per limit."""
    with np.errstate(divide="ignore", invalid="ignore"):
        tv = d / v
        ta = 2.0 * np.sqrt(d / a)
        tj = np.cbrt(32.0 * d / j)
    bound = np.nan_to_num(np.stack([tv, ta, tj], axis=1), nan=0.0)
    return bound, bound.max(axis=1)


def _ruckig_failure(inp: Any, label: str, detail: str) -> InfeasibleTrajectory:
    """The error for a ruckig failure, naming the limit that explains it."""
    d = np.abs(np.array(inp.target_position) - np.array(inp.current_position))
    v, a, j = (
        np.array(x, dtype=float)
        for x in (inp.max_velocity, inp.max_acceleration, inp.max_jerk)
    )
    bound, per_joint = _duration_bound(d, v, a, j)
    names = ("velocity", "acceleration", "jerk")
    jt = int(np.argmax(per_joint))
    if per_joint[jt] > RUCKIG_MAX_DURATION:
        k = int(np.argmax(bound[jt]))
        value = (v, a, j)[k][jt]
        return InfeasibleTrajectory(
            f"limits: the {label} motion would last at least {per_joint[jt]:.4g} s "
            f"(joint {jt + 1} (index {jt}) with limits.{names[k]} = {value:.3g}), "
            f"longer than ruckig's range of {RUCKIG_MAX_DURATION:g} s; raise "
            f"limits.{names[k]} or split the motion",
            argument="limits",
            index=jt,
            joint=jt,
            limit=names[k],
        )
    huge = np.flatnonzero(np.isfinite(a) & (a > 1e6 * np.maximum(v, 1.0)))
    hint = ""
    if huge.size:
        jh = int(huge[0])
        hint = (
            f"; limits.acceleration = {a[jh]:.3g} on joint {jh + 1} (index {jh}) is "
            "outside ruckig's numerical range: pass a physical value"
        )
    return InfeasibleTrajectory(
        f"limits: ruckig could not compute the {label} motion ({detail}){hint}",
        argument="limits",
    )


def _calculate(
    q0: Array,
    q1: Array,
    limits: tuple[list[float], list[float], list[float]],
    boundary: tuple[Any, Any, Any, Any],
    label: str,
) -> Any:
    """Run ruckig once; return its Trajectory.

    ``boundary`` is ``(v0, a0, v1, a1)``, each an (n,) array or None (zero).

    Raises:
        InfeasibleTrajectory: ruckig rejects the input or fails.
    """
    n = q0.shape[0]
    otg, inp = _ruckig_objects(n)
    zeros = [0.0] * n
    v0, a0, v1, a1 = boundary
    inp.current_position = q0.tolist()
    inp.current_velocity = zeros if v0 is None else v0
    inp.current_acceleration = zeros if a0 is None else a0
    inp.target_position = q1.tolist()
    inp.target_velocity = zeros if v1 is None else v1
    inp.target_acceleration = zeros if a1 is None else a1
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = limits
    tr = ruckig.Trajectory(n)
    try:
        result = otg.calculate(inp, tr)
    except ruckig.RuckigError as err:  # input validation
        raise InfeasibleTrajectory(
            f"limits: ruckig rejected the {label} input: {str(err).strip()}",
            argument="limits",
        ) from err
    except ValueError as err:
        # a result code the bindings do not know (-101: duration out of range)
        raise _ruckig_failure(inp, label, str(err).strip()) from err
    if result not in _OK:
        raise _ruckig_failure(inp, label, str(result))
    return tr


def _state(q: Array, v: Any, a: Any) -> tuple[Array, Array, Array]:
    zn = np.zeros(q.shape[0])
    return (
        np.array(q, dtype=float),
        zn if v is None else np.array(v, dtype=float),
        zn if a is None else np.array(a, dtype=float),
    )


def ruckig_segment(
    q0: Array,
    q1: Array,
    limits: tuple[Any, Any, Any],
    *,
    boundary: tuple[Any, Any, Any, Any] = (None, None, None, None),
    label: str = "ptp",
    robot: Any = None,
    where: tuple[str, str] = ("v_start", ""),
) -> Trajectory:
    """Return ruckig's time-optimal synchronised motion q0 → q1 as a Trajectory.

    No validation of shapes: callers pass finite (n,) float arrays.

    Args:
        q0: (n,) start configuration.
        q1: (n,) goal configuration.
        limits: ``(velocity, acceleration, jerk)`` per joint (n,) each; jerk may
            be inf (above :data:`JERK_UNLIMITED` it is taken as inf).
        boundary: ``(v0, a0, v1, a1)`` boundary velocities and accelerations,
            (n,) each or None (zero).
        label: segment label.
        robot: when given, the motion must stay inside ``robot.qlim``.
        where: ``(argument, context)`` named when the motion leaves qlim.

    Raises:
        InfeasibleTrajectory: ruckig rejects the input or fails (names the
            limit), or the motion leaves ``robot.qlim``.
    """
    v, a, j = (x.tolist() if isinstance(x, np.ndarray) else list(x) for x in limits)
    if max(j) > JERK_UNLIMITED:
        j = [math.inf if x > JERK_UNLIMITED else x for x in j]
    tr = _calculate(q0, q1, (v, a, j), boundary, label)
    if robot is not None:
        check_extrema(tr, robot, *where)
    n = q0.shape[0]
    start = _state(q0, boundary[0], boundary[1])
    end = _state(q1, boundary[2], boundary[3])
    duration = tr.duration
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
    return Trajectory._lazy(n, duration, RuckigPieces(tr, n, duration), start, end, seg)


def check_extrema(tr: Any, robot: Any, what: str = "v_start", where: str = "") -> None:
    """Raise if the ruckig motion ``tr`` leaves ``robot.qlim`` (exact extrema).

    Raises:
        InfeasibleTrajectory: names the joint, the range reached and the time.
    """
    ql = getattr(robot, "qlim", None)
    if ql is None:
        return
    for j, ext in enumerate(tr.position_extrema):
        if ext.min < ql[j, 0] - 1e-12 or ext.max > ql[j, 1] + 1e-12:
            t_bad = ext.t_min if ext.min < ql[j, 0] else ext.t_max
            raise InfeasibleTrajectory(
                f"{what}: the time-optimal motion{where} leaves robot.qlim on joint "
                f"{j + 1} (index {j}) (reaches [{ext.min:.6g}, {ext.max:.6g}], "
                f"limits [{ql[j, 0]:.6g}, {ql[j, 1]:.6g}]) at t = {t_bad:.6g} s",
                argument=what,
                joint=j,
                index=j,
                time=t_bad,
            )


# ----------------------------------------------------------------- limits
def _ptp_limits(limits: Limits | None, robot: Any) -> tuple[Array, Array, Array]:
    """(velocity, acceleration, jerk) per joint, validated; torque is not used."""
    if limits is None and hasattr(robot, "model"):
        # the robot's own limits (validated when the robot was built); read the
        # model's array directly: Robot.vlim returns a fresh copy on every call
        out = (robot.model.velocityLimit, robot.alim, robot.jlim)
    else:
        lim = resolve(limits, robot)
        out = (lim.velocity, lim.acceleration, lim.jerk)
    require_finite_acceleration(out[1], "ptp")
    return out


# -------------------------------------------------------------------- public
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
            Every joint needs a finite acceleration limit. Infinite jerk gives a
            trapezoidal-velocity profile (its acceleration steps). Torque limits
            are not used here.
        v_start: (n,) initial velocity [rad/s] (default 0).
        a_start: (n,) initial acceleration [rad/s²] (default 0).
        v_goal: (n,) final velocity [rad/s] (default 0), within the limits.
        a_goal: (n,) final acceleration [rad/s²] (default 0), within the limits.

    Returns:
        The trajectory, one segment labelled ``"ptp"``.

    Raises:
        InvalidArgument: bad shapes/NaN, a configuration outside ``robot.qlim``,
            or a joint without a finite acceleration limit.
        InfeasibleTrajectory: ruckig rejects the state (e.g. ``v_goal`` above
            the velocity limit), the motion would exceed ruckig's duration range
            (names the limit), or a motion starting with ``v_start`` would
            leave ``robot.qlim``.
    """
    n = robot.n
    q0 = as_vector(q_start, n, "q_start")
    q1 = as_vector(q_goal, n, "q_goal")
    bounds = qlim_bounds(robot)
    check_within_qlim(q0, robot, "q_start", bounds)
    check_within_qlim(q1, robot, "q_goal", bounds)
    lims = _ptp_limits(limits, robot)
    boundary = (
        None if v_start is None else as_vector(v_start, n, "v_start"),
        None if a_start is None else as_vector(a_start, n, "a_start"),
        None if v_goal is None else as_vector(v_goal, n, "v_goal"),
        None if a_goal is None else as_vector(a_goal, n, "a_goal"),
    )
    # rest to rest, ruckig's profile is monotone per joint: it stays between
    # the (checked) ends; from or to a moving state it may overshoot
    moving = any(x is not None for x in boundary)
    return ruckig_segment(
        q0, q1, lims, boundary=boundary, robot=robot if moving else None
    )


def jerk_chain(
    waypoints: Array,
    via_velocities: Array,
    limits: tuple[Array, Array, Array],
    robot: Any,
    *,
    label: str,
    waypoint_index: Array,
) -> Trajectory:
    """Chain ruckig segments through ``waypoints`` with the given via velocities.

    Args:
        waypoints: (m, n) configurations, inside ``robot.qlim``.
        via_velocities: (m, n) joint velocities at the waypoints (zero at the
            ends), within the velocity limits.
        limits: ``(velocity, acceleration, jerk)`` per joint (n,) each.
        robot: the robot (each segment must stay inside ``robot.qlim``).
        label: segment labels are ``f"{label}[k]"``.
        waypoint_index: (m,) index of each waypoint in the user's list (for the
            messages).

    Returns:
        The trajectory; ``waypoint_times`` holds the time of every waypoint.

    Raises:
        InfeasibleTrajectory: a segment fails or leaves ``robot.qlim`` (names
            the segment and its waypoints).
    """
    W, V = waypoints, via_velocities
    parts = []
    for k in range(W.shape[0] - 1):
        i0, i1 = int(waypoint_index[k]), int(waypoint_index[k + 1])
        where = f" of jerk-limited segment {k} (waypoints {i0} to {i1})"
        try:
            seg = ruckig_segment(
                W[k],
                W[k + 1],
                limits,
                boundary=(V[k], None, V[k + 1], None),
                label=f"{label}[{k}]",
                robot=robot,
                where=("waypoints", where),
            )
        except InfeasibleTrajectory as err:
            if err.argument == "waypoints":
                raise
            raise InfeasibleTrajectory(
                f"limits: jerk-limited segment {k} (waypoints {i0} to {i1}) "
                f"failed: {err}",
                argument="limits",
                segment=k,
            ) from err
        parts.append(seg)
    out = Trajectory.concatenate(parts)
    ends = np.cumsum([0.0] + [p.duration for p in parts])
    return out.with_labels(
        metadata={"jerk_limited": True, "via_velocities": V.tolist()},
        waypoint_times=ends,
    )
