r"""Inverse kinematics: :func:`ik` = validate once → attempts from each start → result.

:func:`ik` solves ``fk(q) = target`` for a :class:`robots.Robot` by damped Newton
(Levenberg–Marquardt) attempts (:mod:`planner.ik.attempt`) on the pose error
(:mod:`planner.ik.problem`), with a damping policy (:mod:`planner.ik.damping`),
joint limits enforced on every iterate, and starts from closed-form branches,
the caller's guess and seeded random restarts (:mod:`planner.ik.seeds`). The
default case (six rows, ``"error"`` damping) runs the same attempt through
:mod:`planner.ik.kernel`.

Conventions: SI units and radians; poses are 4x4 ``T_world_tool``; Jacobians are
6xn ``[linear; angular]``.

The default ``"error"`` damping (``λ² = c ‖e‖² + w``, c = 0.05) earns its place
in ``benchmarks/bench_ik.py`` (highest success, fastest); ``"adaptive"`` is a
close second away from singularities. Revolute joints whose range spans 2π or
more are returned on the turn nearest the reference (``q0``, else
``default_q``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.singularity import SINGULAR_THRESHOLD
from robots.validation import as_scalar, as_vector

from .attempt import AttemptResult, Settings, run_attempt
from .damping import POLICIES, ErrorDamping, make_policy
from .kernel import check_transform, fast_attempt
from .problem import FULL_ROWS, Problem, joints_of
from .result import IKResult, PendingSigma, failure_message
from .seeds import ANALYTIC, seeds

Array = NDArray[np.float64]
Damping = Literal["error", "adaptive", "fixed", "selective"]


@dataclass(frozen=True)
class _Call:
    """The validated arguments of one call (internal)."""

    settings: Settings
    policy: Any
    rows: tuple[int, ...]
    q0: Array | None
    analytic: bool


def _as_count(x: Any, name: str, minimum: int) -> int:
    """Return x as a Python int ≥ minimum (int or numpy integer, not bool)."""
    if type(x) is int and x >= minimum:
        return x
    if isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_)):
        if int(x) >= minimum:
            return int(x)
    raise InvalidArgument(
        f"{name} must be an integer >= {minimum}, got {x!r}", argument=name
    )


def _check_seed(seed: Any) -> Any:
    """Return seed if it is None, an integer ≥ 0 or a numpy random generator."""
    if seed is None or isinstance(
        seed, (np.random.Generator, np.random.BitGenerator, np.random.SeedSequence)
    ):
        return seed
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
        if int(seed) >= 0:
            return int(seed)
    raise InvalidArgument(
        f"seed must be None, an integer >= 0 or a numpy.random.Generator, got {seed!r}",
        argument="seed",
    )


def _positive(x: Any, name: str) -> float:
    if type(x) is float and 0.0 < x < math.inf:
        return x
    return as_scalar(x, name, positive=True)


def _nonnegative(x: Any, name: str) -> float:
    if type(x) is float and 0.0 <= x < math.inf:
        return x
    return as_scalar(x, name, nonnegative=True)


def rows_of(robot: Any, mask: Any, position_only: bool) -> tuple[int, ...]:
    """Return the task rows: ``robot.task_rows`` ∩ mask (∩ position rows)."""
    if mask is None and not position_only and robot.task_rows is None:
        return FULL_ROWS
    rows = tuple(int(r) for r in (robot.task_rows or FULL_ROWS))
    if mask is not None:
        m = np.asarray(mask)
        if m.shape != (6,) or not np.isin(m, (0, 1, True, False)).all():
            raise InvalidArgument(
                "mask must be 6 booleans (or 0/1) selecting [x, y, z, rx, ry, rz], got "
                f"{mask!r}",
                argument="mask",
            )
        rows = tuple(r for r in rows if m[r])
    if position_only:
        rows = tuple(r for r in rows if r < 3)
    if not rows:
        raise InvalidArgument(
            "mask/position_only leave no task rows to solve for; keep at least one of "
            "[x, y, z, rx, ry, rz]",
            argument="mask",
        )
    return rows


def _q0(q0: Any, n: int) -> Array | None:
    if q0 is None:
        return None
    if (
        type(q0) is np.ndarray
        and q0.dtype == np.float64
        and q0.shape == (n,)
        and math.isfinite(sum(q0.tolist()))
    ):
        return q0
    return as_vector(q0, n, "q0")


_DEFAULT_POLICY = ErrorDamping()


def _validate(robot: Any, t_start: float, **kw: Any) -> _Call:
    """Check every argument of :func:`ik` but the target (once, at the boundary)."""
    tol_pos = _positive(kw["tol_pos"], "tol_pos")
    tol_rot = _positive(kw["tol_rot"], "tol_rot")
    damping = kw["damping"]
    if damping not in POLICIES:
        raise InvalidArgument(
            f"damping must be one of {POLICIES}, got {damping!r}", argument="damping"
        )
    lam = _nonnegative(kw["lam"], "lam")
    min_damping = _nonnegative(kw["min_damping"], "min_damping")
    error_gain = _positive(kw["error_gain"], "error_gain")
    max_step = _positive(kw["max_step"], "max_step")
    onset = _positive(kw["singular_threshold"], "singular_threshold")
    budget = kw["time_budget"]
    deadline = (
        math.inf
        if budget is None
        else t_start + as_scalar(budget, "time_budget", positive=True)
    )
    if damping == "error" and error_gain == 0.05 and min_damping == 1e-9:
        policy: Any = _DEFAULT_POLICY
    else:
        policy = make_policy(
            damping,
            lam=lam,
            min_damping=min_damping,
            error_gain=error_gain,
            max_step=max_step,
            onset=onset,
        )
    settings = Settings(
        max_iter=_as_count(kw["max_iter"], "max_iter", 1),
        tol_pos=tol_pos,
        tol_rot=tol_rot,
        tp2=tol_pos * tol_pos,
        tr2=tol_rot * tol_rot,
        max_step=max_step,
        deadline=deadline,
    )
    return _Call(
        settings=settings,
        policy=policy,
        rows=rows_of(robot, kw["mask"], kw["position_only"]),
        q0=_q0(kw["q0"], robot.n),
        analytic=bool(kw["analytic_seed"]) and robot.structure in ANALYTIC,
    )


def ik(
    robot: Any,
    target: Any,
    q0: Any = None,
    *,
    tol_pos: float = 1e-6,
    tol_rot: float = 1e-6,
    max_iter: int = 30,
    restarts: int = 10,
    seed: int | np.random.Generator | None = None,
    singular_threshold: float = SINGULAR_THRESHOLD,
    damping: Damping = "error",
    lam: float = 0.02,
    min_damping: float = 1e-9,
    error_gain: float = 0.05,
    max_step: float = 1.0,
    mask: Sequence[bool] | None = None,
    position_only: bool = False,
    time_budget: float | None = None,
    analytic_seed: bool = True,
) -> IKResult:
    """Solve ``robot.fk(q) = target`` by damped Newton steps with restarts.

    Args:
        robot: a :class:`robots.Robot`.
        target: 4x4 rigid transform ``T_world_tool`` (world = robot base frame).
        q0: (n,) initial guess [rad or m]; default: a closed-form solution near
            ``robot.default_q`` where the structure has one, else ``default_q``.
        tol_pos: position tolerance [m] (> 0).
        tol_rot: rotation tolerance [rad] (> 0).
        max_iter: Newton iterations per attempt (integer ≥ 1).
        restarts: extra attempts from random configurations (integer ≥ 0), each
            from the best of 6 uniform samples of ``robot.sampling_bounds()``.
        seed: seed (integer ≥ 0) or Generator of the restart configurations.
        singular_threshold: the σ_min below which the failure message reports a
            singularity (default ``robots.singularity.SINGULAR_THRESHOLD``); also
            the damping onset ε of ``"adaptive"``.
        damping: ``"error"`` (default, Sugihara LM), ``"adaptive"``
            (Nakamura–Hanafusa/Chiaverini), ``"fixed"`` or ``"selective"`` (SDLS);
            see :mod:`planner.ik.damping`.
        lam: λ of ``"fixed"`` and λ_max of ``"adaptive"`` (≥ 0).
        min_damping: the constant ``w`` of ``"error"`` damping (≥ 0).
        error_gain: the factor ``c`` of ``"error"`` damping (> 0).
        max_step: cap of one joint step (∞-norm) [rad or m] (> 0).
        mask: 6 booleans selecting the task rows ``[x, y, z, rx, ry, rz]`` to
            solve for (intersected with ``robot.task_rows``).
        position_only: solve for the tool position only.
        time_budget: wall-time budget of the call [s] (None = unlimited); checked
            every few iterations.
        analytic_seed: start from the closed-form solutions of known structures
            (``"elbow_spherical_wrist"``, ``"ur"``, ``"planar"`` 2R).

    Returns:
        :class:`IKResult`. An unreachable target is not an error: ``success`` is
        False and ``message`` says why.

    Raises:
        InvalidArgument: target not a 4x4 rigid transform, q0 of the wrong shape or
            not finite, an unknown damping policy, bad tolerances, counts or seed.
    """
    t_start = time.perf_counter()
    T = check_transform(target, "target")
    call = _validate(
        robot,
        t_start,
        q0=q0,
        tol_pos=tol_pos,
        tol_rot=tol_rot,
        max_iter=max_iter,
        singular_threshold=singular_threshold,
        damping=damping,
        lam=lam,
        min_damping=min_damping,
        error_gain=error_gain,
        max_step=max_step,
        mask=mask,
        position_only=position_only,
        time_budget=time_budget,
        analytic_seed=analytic_seed,
    )
    n_restarts = _as_count(restarts, "restarts", 0)
    rng_seed = _check_seed(seed)
    data = robot.data
    jn, near = joints_of(robot)
    P = Problem(robot, data, T, call.rows, jn)
    S = call.settings
    run = fast_attempt if P.full and type(call.policy) is ErrorDamping else run_attempt
    best: AttemptResult | None = None
    best_score = math.inf
    attempts = total_it = 0
    probe_rejected = False
    for s in seeds(robot, P, call.q0, n_restarts, rng_seed, call.analytic, near):
        if s.retry and not probe_rejected:
            continue
        q = s.q if s.exact else s.q.copy()
        if not s.exact:
            jn.project(q)
        a = run(P, q, call.policy, S, s.probe)
        if a.rejected:
            probe_rejected = True
            continue
        attempts += 1
        total_it += a.iterations
        score = a.pos_error / S.tol_pos + a.rot_error / S.tol_rot
        if best is None or score < best_score:
            best, best_score = a, score
        if a.converged or time.perf_counter() > S.deadline:
            break
    assert best is not None  # a retry of a rejected probe is never rejected
    return _result(
        robot, P, best, call, singular_threshold, attempts, total_it, t_start
    )


def _result(
    robot: Any,
    P: Problem,
    best: AttemptResult,
    call: _Call,
    threshold: float,
    attempts: int,
    total_it: int,
    t_start: float,
) -> IKResult:
    """Project the best attempt's q, check it by FK, and build the result."""
    S, jn = call.settings, P.joints
    q, ok = best.q, best.converged
    moved = (not ok or jn.has_wrap) and jn.project(q)
    ref = jn.default_q if call.q0 is None else call.q0
    moved = jn.nearest_turns(q, ref) or moved
    pe, re, Js = best.pos_error, best.rot_error, best.jacobians
    if moved or not ok:
        # FK check of the returned configuration (shifted after its last
        # evaluation, or a failure: σ_min there too)
        pe, re, J = P.fk_errors(q)
        if not ok:
            Js = (*Js, J)
    success = pe <= S.tol_pos and re <= S.tol_rot
    if success:
        sigma: Any = PendingSigma(Js)
        msg = f"converged in {total_it} iterations ({attempts} attempt(s))"
    else:
        sigma = PendingSigma(Js).value()
        timed_out = time.perf_counter() > S.deadline
        counts = (attempts, total_it)
        msg = failure_message(robot, P, S, pe, re, sigma, threshold, counts, timed_out)
    return IKResult(
        q=q,
        success=success,
        iterations=total_it,
        pos_error=pe,
        rot_error=re,
        sigma_min=sigma,
        message=msg,
        attempts=attempts,
        elapsed=time.perf_counter() - t_start,
    )
