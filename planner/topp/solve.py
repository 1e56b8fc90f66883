r"""TOPP-RA along a joint path: :func:`topp` and its :class:`ToppResult`.

Pham & Pham, "A new approach to time-optimal path parameterization based on
reachability analysis", IEEE T-RO 2018. On a grid ``0 = s_0 < ... < s_N`` with
``x_i = ṡ_i²`` and ``u_i = s̈`` constant on ``[s_i, s_{i+1}]`` (so ``x_{i+1} = x_i +
2 Δ_i u_i`` and ``s(t)`` is exactly quadratic in time there):

* joint velocity ``|q′_j| ṡ ≤ v_j`` bounds ``x``;
* joint acceleration ``q̈ = q′ u + q″ x`` with ``|q̈_j| ≤ a_j``;
* joint torque ``τ = a(s) u + b(s) x + c(s)`` (:mod:`.dynamics`) with ``|τ_j| ≤
  τ_max,j``.

The stages are closed-form 2-D LPs (:mod:`.stages`), the passes are TOPP-RA's
backward/forward passes (:mod:`.passes`), and the solution is checked on the
continuous motion between grid points (:mod:`.check`): intervals that
overshoot get their limits scaled down and the problem is re-solved, warm
started, until the overshoot is below ``tol`` (relative).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument

from ..checks import require_finite_acceleration
from ..errors import InfeasibleTrajectory, PlanningError
from ..limits import ResolvedLimits
from ..spline import JointPath
from .check import Checker, Ratios, Scales, curvature_feature
from .dynamics import BatchDynamics
from .passes import Solution, solve
from .stages import (
    ACC_FRACS,
    VFRACS,
    StageRows,
    Stages,
    TorqueTerms,
    followable,
    implied_rows,
    stage_rows,
    xvel_bound,
)

Array = NDArray[np.float64]

#: largest accepted ``n_grid`` (memory and time grow linearly: ~0.1 ms and ~20 kB
#: per grid interval)
MAX_GRID = 100_000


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


def grid(path: JointPath, n_grid: int) -> Array:
    """Grid containing every knot, with intervals of near-equal length."""
    L = path.length
    kn = path.knots
    per = np.maximum(2, np.ceil(np.diff(kn) / L * n_grid).astype(int))
    # the points of piece k: knots[k] + j (knots[k+1] - knots[k]) / per[k], j < per[k]
    piece = np.repeat(np.arange(per.size), per)
    j = np.arange(piece.size) - np.repeat(np.cumsum(per) - per, per)
    step = (kn[1:] - kn[:-1]) / per
    return np.append(kn[piece] + j * step[piece], L)


def _times(s: Array, x: Array) -> Array:
    sd = np.sqrt(np.maximum(x, 0.0))
    denom = sd[:-1] + sd[1:]
    dt = 2 * np.diff(s) / denom
    return np.concatenate([[0.0], np.cumsum(dt)])


@dataclass(frozen=True)
class _PathSamples:
    """Path derivatives on the grid, at the stage fractions and inside intervals."""

    q: Array  # (N+1, n) at the grid points (with torque limits only)
    dq: Array  # (N+1, n) q′ at the grid points
    pts: list[tuple[Array, Array]]  # (q′, q″) at ACC_FRACS, (N, n) each
    dqv: Array  # (N, len(VFRACS), n): q′ where velocity is imposed
    terms: TorqueTerms | None  # torque terms at the grid points
    tau_pts: list[TorqueTerms] | None  # and at each interval's ACC_FRACS


def _sample(s: Array, checker: Checker, dyn: BatchDynamics | None) -> _PathSamples:
    """The path at the grid points and inside every interval.

    Inside: on the interval's own spline piece, at :data:`ACC_FRACS` and
    :data:`VFRACS`, in one vectorised evaluation (q only with torque limits:
    the torque check's interior points).
    """
    assert ACC_FRACS == (0.0, 1.0) and np.array_equal(VFRACS, [0.25, 0.5, 0.75])
    qf, dqf, ddqf = checker.path_at_fractions(
        np.array([0.0, 0.25, 0.5, 0.75, 1.0]), with_q=dyn is not None
    )
    # the grid points: f = 0 of each interval is the spline at s_i on the piece
    # JointPath.evaluate picks (the same values), the last point evaluated
    end = checker.path.evaluate(s[-1:])
    dq = np.concatenate([dqf[:, 0], end[1]])
    q = np.concatenate([qf[:, 0], end[0]]) if dyn is not None else qf
    terms = tau_pts = None
    if dyn is not None:
        ddq = np.concatenate([ddqf[:, 0], end[2]])
        terms = dyn.path_terms(q, dq, ddq)
        tau_pts = [terms.rows(slice(0, -1)), terms.rows(slice(1, None))]
    return _PathSamples(
        q,
        dq,
        [(dqf[:, k], ddqf[:, k]) for k in (0, 4)],
        dqf[:, 1:4],
        terms,
        tau_pts,
    )


class _Rounds:
    """The solves of one :func:`topp` call: the first cold, then warm-started."""

    def __init__(self, s: Array) -> None:
        self.s = s
        self.stages: Stages | None = None
        self.sol: Solution | None = None
        self.prev: tuple[StageRows, Array] | None = None

    def solve(self, rows: StageRows, xvel: Array) -> int:
        """Solve with the new bounds; return -1 or the index of an empty set."""
        prev = self.prev
        if self.stages is None or prev is None or rows.lo.shape != prev[0].lo.shape:
            # first round: every stage, every interval
            self.stages = Stages(rows.A, rows.B, self.s)
            self.stages.update(rows.lo, rows.hi, xvel, None)
            self.sol, bad = solve(self.stages)
        else:
            # tightening round: only the stages whose bounds changed are rebuilt,
            # and the passes re-run only where the solution can differ
            ch = np.flatnonzero(
                (rows.lo != prev[0].lo).any(axis=1)
                | (rows.hi != prev[0].hi).any(axis=1)
                | (xvel[:-1] != prev[1][:-1])
            )
            self.stages.update(rows.lo, rows.hi, xvel, ch)
            self.sol, bad = solve(self.stages, self.sol, ch)
        self.prev = (rows, xvel)
        return bad


class _IncrementalCheck:
    """:class:`Checker` ratios, recomputed only on intervals whose x or u changed."""

    def __init__(self, checker: Checker) -> None:
        self.checker = checker
        self.x: Array | None = None
        self.u: Array | None = None
        self.ratios: Ratios | None = None

    def __call__(self, x: Array, u: Array) -> Ratios:
        if self.ratios is None or self.x is None or self.u is None:
            self.ratios = self.checker.ratios(x, u)
        else:
            # the check of an interval depends on its x at both ends and its u only
            changed = np.flatnonzero(
                (x[:-1] != self.x[:-1]) | (x[1:] != self.x[1:]) | (u != self.u)
            )
            if changed.size:
                new = self.checker.ratios(x, u, changed)
                self.ratios = self.ratios.updated(changed, new)
        self.x, self.u = x, u
        return self.ratios


def _speed(path: JointPath) -> float:
    """Typical ``‖q′‖`` of the path: waypoint chord length over path length."""
    chord = float(np.linalg.norm(np.diff(path.waypoints, axis=0), axis=1).sum())
    return chord / path.length if path.length > 0 else 1.0


def _round_rows(
    ps: _PathSamples, delta: Array, limits: ResolvedLimits, scales: Scales
) -> tuple[StageRows, Array]:
    """One round's stage rows and grid-point velocity bound on ``x``, (N+1,)."""
    vel = limits.velocity
    xvel = xvel_bound(ps.dq, vel, scales.vel)
    xvel_mid = xvel_bound(
        ps.dqv.reshape(-1, ps.dqv.shape[2]),
        vel,
        np.repeat(scales.vel_mid, VFRACS.size),
    ).reshape(delta.size, -1)
    xvel = followable(xvel, xvel_mid)
    rows = stage_rows(
        ps.pts,
        delta,
        limits.acceleration,
        scales.acc,
        ps.tau_pts,
        limits.torque,
        scales.tau,
        implied_rows(xvel, xvel_mid),
    )
    return rows, xvel


def _check_limits(limits: ResolvedLimits, use_tau: bool) -> None:
    """Every joint's acceleration must be bounded: by its limit or by torques."""
    if use_tau and np.isfinite(limits.torque).all():
        return
    require_finite_acceleration(limits.acceleration, "path")


def topp(
    path: JointPath,
    limits: ResolvedLimits,
    *,
    robot: object = None,
    n_grid: int = 400,
    tol: float = 1e-6,
    max_rounds: int = 30,
    margin: float = 3e-4,
) -> ToppResult:
    """Time-optimal parameterisation of ``path`` by reachability analysis.

    Args:
        path: the geometric path.
        limits: resolved per-joint limits; ``torque`` is used when finite (needs
            ``robot``). Every joint needs a finite acceleration limit unless all
            torques are limited.
        robot: the dynamics model for torque limits.
        n_grid: approximate number of grid intervals (each knot is a grid
            point), at most :data:`MAX_GRID`.
        tol: allowed relative overshoot of any limit between grid points.
        max_rounds: limit on tightening rounds.
        margin: smallest relative margin of the first solve (tightening starts
            there); acceleration and torque get more on stages whose path
            curvature term is large (:class:`.check.Scales`).

    Returns:
        The :class:`ToppResult`.

    Raises:
        InvalidArgument: ``n_grid`` above :data:`MAX_GRID`, or a joint without
            a finite acceleration (or torque) limit.
        InfeasibleTrajectory: the limits admit no motion along the path (the
            message gives s, normalised to [0, 1], and the path segment).
        PlanningError: the tightening did not converge.
    """
    if n_grid > MAX_GRID:
        raise InvalidArgument(
            f"n_grid must be at most {MAX_GRID} (grid intervals; time and memory "
            f"grow linearly with it), got {n_grid}",
            argument="n_grid",
        )
    vel, acc, tau = limits.velocity, limits.acceleration, limits.torque
    use_tau = robot is not None and bool(np.isfinite(tau).any())
    _check_limits(limits, use_tau)
    s = grid(path, n_grid)
    N = s.size - 1
    delta = np.diff(s)
    dyn = BatchDynamics(robot) if use_tau else None
    checker = Checker(path, s, vel, acc, tau, dyn)
    ps = _sample(s, checker, dyn)
    scales = Scales(N, margin, curvature_feature(checker.polys, _speed(path)))
    checker.terms = ps.terms
    check = _IncrementalCheck(checker)
    rounds = _Rounds(s)
    worst = np.inf
    for it in range(1, max_rounds + 1):
        rows, xvel = _round_rows(ps, delta, limits, scales)
        bad = rounds.solve(rows, xvel)
        if bad >= 0 or rounds.sol is None:
            raise _infeasible(path, s, bad, ps.terms, limits, it)
        x = np.array(rounds.sol.x)
        u = np.array(rounds.sol.u)
        ratios = check(x, u)
        worst = ratios.worst()
        if worst <= 1.0 + tol:
            return ToppResult(s, x, u, _times(s, x), max(worst - 1.0, 0.0), it)
        scales.tighten(ratios, tol)
    raise PlanningError(
        f"limits: TOPP-RA tightening did not bring the overshoot below tol={tol:g} "
        f"in {max_rounds} rounds (worst ratio {worst:.6g}); raise n_grid",
        argument="limits",
    )


def _infeasible(
    path: JointPath,
    s: Array,
    i: int,
    terms: TorqueTerms | None,
    limits: ResolvedLimits,
    rounds: int,
) -> InfeasibleTrajectory:
    """The error for an empty controllable set at grid point ``i``."""
    si = float(s[i])
    frac = si / path.length
    seg = int(path.piece(np.array([si]))[0])
    wp = path.waypoint_index
    joint = None
    detail = ""
    if terms is not None:
        # torque cannot even hold the arm at rest (gravity) somewhere near here
        c = terms.c
        lo, hi = max(i - 1, 0), min(i + 2, c.shape[0])
        over = np.abs(c[lo:hi]) / limits.torque
        k, j = np.unravel_index(int(np.argmax(over)), over.shape)
        if over[k, j] > 1.0:
            joint = int(j)
            si = float(s[lo + k])
            frac = si / path.length
            seg = min(int(path.piece(np.array([si]))[0]), wp.size - 2)
            detail = (
                f"; gravity torque on joint {joint + 1} (index {joint}) is "
                f"{c[lo + k, j]:.4g} N·m, above its limit {limits.torque[j]:.4g}"
            )
    return InfeasibleTrajectory(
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
