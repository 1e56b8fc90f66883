r"""LIN and CIRC: straight tool lines and circular arcs as time-optimal trajectories.

The tool path (:class:`~planner.cartesian.geometry.LinePath` or
:class:`~planner.cartesian.geometry.ArcPath`) is sampled every ``step`` of the
measure ``‖Δp‖ + rot_scale·Δθ``, solved to joint space by warm-started IK with
σ_min watched and branch flips rejected (:mod:`planner.cartesian.follow`; the
exact continuation :mod:`planner.cartesian.continuous` for ``"slow"``),
interpolated by a C² joint spline through the samples
(:func:`planner.spline.sample_path`) and time-parameterised like
:func:`planner.through` (joint velocity/acceleration/torque limits).

Between samples the spline may leave the path: its deviation is measured
(:mod:`planner.cartesian.deviation`) and, where a piece leaves the path by more
than ``path_tol`` beyond the error accepted at its ends, a sample is added in it
and the path solved again (at most 8 rounds).

With ``scene=`` (a :class:`robots.Scene`) the joint spline the timed
trajectory follows is certified collision-free after timing
(:mod:`planner.cartesian.scene_check`); a collision raises
:class:`~planner.errors.PathInCollision` with the path parameter, the time and
the pair.

The work is bounded before it starts: at most :data:`MAX_SAMPLES` initial
samples (``length / step``) and :data:`planner.topp.MAX_GRID` TOPP grid
intervals; above them :class:`~planner.errors.WorkLimitExceeded` names the
argument.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.singularity import SINGULAR_THRESHOLD
from robots.validation import as_scalar, as_transform, as_vector

from ..checks import check_within_qlim
from ..errors import SingularPath, WorkLimitExceeded
from ..limits import resolve
from ..spline import JointPath, sample_path
from ..topp import MAX_GRID, path_trajectory, topp
from ..trajectory import SigmaProfile, Trajectory
from .continuous import solve_continuous
from .deviation import spline_deviation
from .follow import solve_cartesian
from .geometry import ArcPath, LinePath
from .samples import CartesianSamples
from .scene_check import check_cartesian, check_scene_argument

Array = NDArray[np.float64]

#: Largest number of initial path samples (``ceil(length / step) + 1``).
MAX_SAMPLES = 20_000
_MODES = ("raise", "slow", "damp")
_IK_TOL = 1e-6  # default IK tolerance of the samples [m, rad]


@dataclass(frozen=True)
class Options:
    """Checked options of a lin/circ call (built by :func:`check_options`)."""

    on_singularity: str
    singular_threshold: float
    step: float
    max_deviation: float
    n_grid: int | None
    label: str
    path_tol: float = 1e-5
    scene: Any = None  # a robots.Scene (checked), or None: no collision check


def check_options(
    on_singularity: Any,
    singular_threshold: Any,
    step: Any,
    rot_scale: Any,
    max_deviation: Any,
    n_grid: Any,
    label: Any,
) -> tuple[Options, float]:
    """Validate the keyword options of lin/circ; return them and ``rot_scale``."""
    if not isinstance(on_singularity, str) or on_singularity not in _MODES:
        raise InvalidArgument(
            f"on_singularity must be one of {list(_MODES)}, got {on_singularity!r}",
            argument="on_singularity",
        )
    thr = as_scalar(singular_threshold, "singular_threshold", positive=True)
    if n_grid is not None:
        if isinstance(n_grid, bool) or not isinstance(n_grid, (int, np.integer)):
            raise InvalidArgument(
                "n_grid must be a positive integer (TOPP grid intervals) or None, "
                f"got {n_grid!r}",
                argument="n_grid",
            )
        if not 1 <= n_grid <= MAX_GRID:
            cls = WorkLimitExceeded if n_grid > MAX_GRID else InvalidArgument
            digits = str(int(n_grid))
            got = digits if len(digits) <= 24 else f"an integer of {len(digits)} digits"
            raise cls(
                f"n_grid must be an integer in [1, {MAX_GRID}] (TOPP grid "
                f"intervals), got {got}",
                argument="n_grid",
            )
        n_grid = int(n_grid)
    opts = Options(
        on_singularity=on_singularity,
        singular_threshold=thr,
        step=as_scalar(step, "step", positive=True),
        max_deviation=as_scalar(max_deviation, "max_deviation", positive=True),
        n_grid=n_grid,
        label=str(label),
    )
    return opts, as_scalar(rot_scale, "rot_scale", nonnegative=True)


def _initial_samples(length: float, step: float) -> Array:
    """Return the uniform path parameters of the first round (bounded work)."""
    m_est = length / step
    if not m_est <= MAX_SAMPLES - 1:
        raise WorkLimitExceeded(
            f"step = {step:g} m is too small for a path of length {length:.4g} m: "
            f"it needs {m_est:.3g} IK samples, more than MAX_SAMPLES = "
            f"{MAX_SAMPLES}; use step >= {length / (MAX_SAMPLES - 1):.3g}",
            argument="step",
        )
    m = max(int(math.ceil(m_est)), 4) + 1
    return np.linspace(0.0, 1.0, m)


@dataclass
class _Solved:
    """Samples, their spline and its measured deviation from the path."""

    samples: CartesianSamples
    path: JointPath
    pos_dev: Array
    rot_dev: Array
    max_pos: float
    max_rot: float
    n_bisected: int


def _solve_once(
    robot: Any, q0: Array, geom: Any, s: Array, o: Options
) -> tuple[CartesianSamples, int]:
    if o.on_singularity == "slow":
        return solve_continuous(
            robot, q0, geom.poses, s, singular_threshold=o.singular_threshold
        )
    samples = solve_cartesian(
        robot,
        q0,
        geom.poses(s),
        s,
        on_singularity=o.on_singularity,
        singular_threshold=o.singular_threshold,
        max_deviation=o.max_deviation,
    )
    return samples, 0


def _solve_refined(robot: Any, q0: Array, geom: Any, s: Array, o: Options) -> _Solved:
    """Solve, measure the spline's deviation, add samples where it leaves the path.

    The joint spline between samples must keep the tool on the path too: where a
    piece leaves it by more than ``path_tol`` beyond the deviation already
    accepted at its ends, a sample is added in it and the path solved again.
    """
    n_bis = 0
    for _ in range(8):
        samples, nb = _solve_once(robot, q0, geom, s, o)
        n_bis += nb
        path = sample_path(samples.q)
        kk = path.waypoint_index
        sk = samples.s[kk]
        pos_dev, rot_dev, max_pos, max_rot = spline_deviation(robot, path, sk, geom)
        pe, re = samples.pos_error[kk], samples.rot_error[kk]
        bad = (pos_dev > o.path_tol + np.maximum(pe[:-1], pe[1:])) | (
            rot_dev > o.path_tol + np.maximum(re[:-1], re[1:])
        )
        if o.on_singularity == "damp":
            # refine only between exact samples: where damped samples sit, more
            # of them concentrate the catch-up of the exact branch (the wrist
            # joints the damping held back) into a shorter piece, which makes
            # the excursion larger, not smaller; there the excursion is
            # measured and reported as the deviation instead
            exact = (pe <= 10 * _IK_TOL) & (re <= 10 * _IK_TOL)
            bad &= exact[:-1] & exact[1:]
        if not bad.any():
            break
        s = np.union1d(samples.s, 0.5 * (sk[:-1] + sk[1:])[bad])
    return _Solved(samples, path, pos_dev, rot_dev, max_pos, max_rot, n_bis)


def _damp_deviation(robot: Any, r: _Solved, geom: Any, o: Options) -> float:
    """Return the ``"damp"`` deviation of the trajectory; raise above the bound."""
    deviation = max(float(r.samples.deviation), r.max_pos, r.max_rot)
    if deviation > o.max_deviation:
        kk = r.path.waypoint_index
        kb = int(np.argmax(np.maximum(r.pos_dev, r.rot_dev)))
        s_bad = float(r.samples.s[kk][kb])
        rep = robot.singularity(r.samples.q[kk[kb]], o.singular_threshold)
        raise SingularPath(
            f"target: on_singularity='damp' cannot keep the tool within "
            f"max_deviation = {o.max_deviation:g} near s = {s_bad:.4f}: the "
            f"trajectory leaves the path by {deviation:.3g}",
            argument="target",
            s=s_bad,
            pose=geom.poses(np.array([s_bad]))[0],
            sigma_min=float(rep.sigma_min),
            threshold=o.singular_threshold,
            kind=rep.kind,
        )
    return deviation


def _retime(
    robot: Any, r: _Solved, lim: Any, o: Options, deviation: float, m: int
) -> tuple[Trajectory, tuple[Array, Array]]:
    """Time-parameterise the spline and attach σ_min and the metadata.

    Returns the trajectory and the TOPP grid ``(u, t)`` (spline parameters and
    their times).
    """
    samples, keep = r.samples, r.path.waypoint_index
    grid = o.n_grid if o.n_grid is not None else max(400, 3 * keep.size)
    use_tau = bool(np.isfinite(lim.torque).any())
    res = topp(r.path, lim, robot=robot if use_tau else None, n_grid=grid)
    traj = path_trajectory(r.path, res, label=o.label)
    t_knots = traj.waypoint_times
    s_keep, sig_k = samples.s[keep], samples.sigma_min[keep]
    traj.sigma = SigmaProfile(t_knots, s_keep, sig_k)
    below = np.flatnonzero(sig_k < o.singular_threshold)
    region = (float(s_keep[below[0]]), float(s_keep[below[-1]])) if below.size else None
    min_sigma = float(samples.sigma_min.min())
    traj.metadata.update(
        {
            "cartesian": o.label,
            "on_singularity": o.on_singularity,
            "singular_threshold": o.singular_threshold,
            "min_sigma": min_sigma,
            "deviation": float(deviation),
            "path_error": {"position": r.max_pos, "rotation": r.max_rot},
            "max_pos_error": float(samples.pos_error.max()),
            "max_rot_error": float(samples.rot_error.max()),
            "n_samples": int(samples.q.shape[0]),
            "singular_region": region,
        }
    )
    if o.on_singularity == "slow":
        traj.metadata["singular_handling"] = {
            "method": "exact continuation of the IK branch (nearest closed-form "
            "or warm-started solution), bisection to joint steps <= 0.05 rad, "
            "C2 joint spline, time-optimal retiming",
            "region": region,
            "min_sigma": min_sigma,
            # samples added to the uniform grid of m: by the continuation's
            # bisection (bisected_samples) and by the spline check
            "refined_samples": int(samples.q.shape[0] - m),
            "bisected_samples": int(r.n_bisected),
        }
    return traj, (res.s, res.t)


def plan_cartesian(
    robot: Any, q0: Array, geom: Any, length: float, limits: Any, o: Options
) -> Trajectory:
    """Plan a checked tool path ``geom`` from ``q0`` (inputs already validated)."""
    lim = resolve(limits, robot)
    s = _initial_samples(length, o.step)
    r = _solve_refined(robot, q0, geom, s, o)
    deviation = (
        _damp_deviation(robot, r, geom, o) if o.on_singularity == "damp" else 0.0
    )
    traj, grid = _retime(robot, r, lim, o, deviation, s.size)
    if o.scene is not None:
        keep = r.path.waypoint_index
        traj.metadata["scene"] = check_cartesian(
            o.scene, r.path, geom, r.samples.s[keep], grid, o.label
        )
    return traj


def line_motion(
    robot: Any,
    q0: Array,
    T0: Array,
    T1: Array,
    limits: Any,
    o: Options,
    rot_scale: float = 0.1,
) -> Trajectory:
    """Plan the line ``T0 = fk(q0) → T1`` (every input already checked)."""
    geom = LinePath(T0, T1)
    length = geom.length(rot_scale)
    if length < 1e-9:
        raise InvalidArgument(
            "target must differ from the start pose fk(q_start)", argument="target"
        )
    return plan_cartesian(robot, q0, geom, length, limits, o)


def arc_motion(
    robot: Any,
    q0: Array,
    T0: Array,
    Tv: Array,
    T1: Array,
    limits: Any,
    o: Options,
    rot_scale: float = 0.1,
) -> Trajectory:
    """Plan the arc ``T0 = fk(q0) → Tv → T1`` (every input already checked)."""
    geom = ArcPath(T0, Tv, T1)
    return plan_cartesian(robot, q0, geom, geom.length(rot_scale), limits, o)


def _timed_robot(robot: Any, o: Options) -> Any:
    """The robot to plan and time with: the scene's payload robot in a scene.

    ``scene.robot`` has the attached objects' inertia (the same kinematics), so
    the torque limits of the timing see the payload.
    """
    return robot if o.scene is None else o.scene.robot


def _start(robot: Any, q_start: Any) -> tuple[Array, Array]:
    q0 = as_vector(q_start, robot.n, "q_start")
    check_within_qlim(q0, robot, "q_start")
    return q0, robot.fk(q0)


def _options(
    robot: Any, scene: Any, follow: tuple, n_grid: Any, label: Any
) -> tuple[Options, float]:
    """Checked :class:`Options` (with the checked ``scene``) and ``rot_scale``.

    ``follow`` is ``(on_singularity, singular_threshold, step, rot_scale,
    max_deviation)`` as the public functions take them.
    """
    o, rot_scale = check_options(*follow, n_grid, label)
    return dataclasses.replace(o, scene=check_scene_argument(robot, scene)), rot_scale


def lin(
    robot: Any,
    q_start: Any,
    target: Any,
    limits: Any = None,
    *,
    on_singularity: str = "raise",
    singular_threshold: float = SINGULAR_THRESHOLD,
    step: float = 0.005,
    rot_scale: float = 0.1,
    max_deviation: float = 5e-3,
    n_grid: int | None = None,
    label: str = "lin",
    scene: Any = None,
) -> Trajectory:
    r"""Return a time-optimal straight-line tool motion from ``fk(q_start)``.

    The tool position moves on the segment to ``target``'s, the orientation by
    slerp, both with the same parameter s ∈ [0, 1]. The path is sampled every
    ``step`` (of ``‖Δp‖ + rot_scale·Δθ``), solved by warm-started IK with σ_min
    watched and branch flips rejected, interpolated by a C² joint spline through
    the samples and time-parameterised like :func:`planner.through` (joint
    velocity/acceleration/torque limits).

    Near a singularity (σ_min < ``singular_threshold``):

    * ``"raise"`` (default): :class:`planner.SingularPath` with ``s``, ``pose``,
      ``sigma_min`` and ``kind``;
    * ``"slow"``: follow the line exactly; the time parameterisation slows the
      motion so the (large) joint rates stay within the limits;
    * ``"damp"``: damped least-squares steps there, accepting a tool deviation of
      at most ``max_deviation``; the largest one is ``metadata["deviation"]``.

    Args:
        robot: the robot.
        q_start: (n,) start configuration inside ``robot.qlim``.
        target: 4x4 tool pose at the end.
        limits: joint limits (None: the robot's).
        on_singularity: ``"raise"``, ``"slow"`` or ``"damp"``.
        singular_threshold: σ_min threshold (units of the task Jacobian; default
            :data:`robots.singularity.SINGULAR_THRESHOLD`).
        step: Cartesian sampling step [m]; at most :data:`MAX_SAMPLES` samples.
        rot_scale: metres per radian of rotation in the step measure [m/rad].
        max_deviation: bound of the ``"damp"`` deviation [m and rad].
        n_grid: TOPP grid intervals, an integer in [1, :data:`MAX_GRID`]
            (default max(400, 3 × samples)).
        label: segment label.
        scene: a :class:`robots.Scene` of ``robot`` (obstacles, attached
            objects) or None. The joint spline the trajectory follows is
            certified collision-free (:mod:`planner.cartesian.scene_check`);
            ``metadata["scene"]`` reports the smallest distance [m]. The
            timing uses ``scene.robot``: torque limits see the payload of
            the scene's attached objects.

    Returns:
        The trajectory, with ``sigma`` (σ_min at the samples) and metadata.

    Raises:
        InvalidArgument: bad shapes, a non-rigid target, an unknown mode, a
            ``q_start`` outside ``robot.qlim``.
        WorkLimitExceeded: ``step`` too small for the path, ``n_grid`` too large.
        SingularPath: see above.
        PathInCollision: with a ``scene``, the motion is not collision-free
            (``s``, ``time``, ``pairs``, ``q`` of the first blocking
            configuration).
        PlanningError: IK cannot follow the line (unreachable, branch flip).
    """
    T1 = as_transform(target, "target")
    q0, T0 = _start(robot, q_start)
    follow = (on_singularity, singular_threshold, step, rot_scale, max_deviation)
    o, rot_scale = _options(robot, scene, follow, n_grid, label)
    return line_motion(_timed_robot(robot, o), q0, T0, T1, limits, o, rot_scale)


def circ(
    robot: Any,
    q_start: Any,
    via: Any,
    target: Any,
    limits: Any = None,
    *,
    on_singularity: str = "raise",
    singular_threshold: float = SINGULAR_THRESHOLD,
    step: float = 0.005,
    rot_scale: float = 0.1,
    max_deviation: float = 5e-3,
    n_grid: int | None = None,
    label: str = "circ",
    scene: Any = None,
) -> Trajectory:
    r"""Return a time-optimal circular-arc tool motion through ``via`` to ``target``.

    The tool position follows the circle through ``fk(q_start)``, ``via`` and
    ``target`` (positions), from the start through the via point to the target;
    the orientation is slerped from the start to ``target`` (the via pose's
    orientation is not imposed). Sampling, singularity handling, bounds and
    timing are as in :func:`lin`.

    Args:
        robot: the robot.
        q_start: (n,) start configuration inside ``robot.qlim``.
        via: 4x4 pose whose position lies on the arc.
        target: 4x4 tool pose at the end.
        limits: joint limits (None: the robot's).
        on_singularity: ``"raise"``, ``"slow"`` or ``"damp"``.
        singular_threshold: σ_min threshold.
        step: Cartesian sampling step [m].
        rot_scale: metres per radian in the step measure [m/rad].
        max_deviation: bound of the ``"damp"`` deviation [m and rad].
        n_grid: TOPP grid intervals.
        label: segment label.
        scene: a :class:`robots.Scene` or None (see :func:`lin`).

    Returns:
        The trajectory (see :func:`lin`).

    Raises:
        InvalidArgument: bad input, or start, via and target collinear.
        WorkLimitExceeded: ``step`` too small for the arc, ``n_grid`` too large.
        SingularPath: near a singularity with ``"raise"``.
        PathInCollision: with a ``scene``, the arc is not collision-free.
        PlanningError: IK cannot follow the arc.
    """
    Tv = as_transform(via, "via")
    T1 = as_transform(target, "target")
    q0, T0 = _start(robot, q_start)
    follow = (on_singularity, singular_threshold, step, rot_scale, max_deviation)
    o, rot_scale = _options(robot, scene, follow, n_grid, label)
    return arc_motion(_timed_robot(robot, o), q0, T0, Tv, T1, limits, o, rot_scale)
