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

import functools
import itertools
import math
import time
from collections.abc import Iterator, Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.singularity import SINGULAR_THRESHOLD
from robots.validation import as_count, as_scalar, as_vector

from .attempt import AttemptResult, Settings, run_attempt
from .damping import POLICIES, ErrorDamping, make_policy
from .kernel import check_exact, check_transform, fast_attempt
from .problem import FULL_ROWS, Problem, joints_of
from .result import IKResult, PendingSigma, failure_message
from .seeds import ANALYTIC, Seed, first_seed, seeds

Array = NDArray[np.float64]
Damping = Literal["error", "adaptive", "fixed", "selective"]


_RNG_TYPES = (np.random.Generator, np.random.BitGenerator, np.random.SeedSequence)


def _check_seed(seed: Any) -> Any:
    """Return seed if it is None, an integer ≥ 0 or a numpy random generator."""
    if seed is None or (type(seed) is int and seed >= 0):
        return seed
    if isinstance(seed, _RNG_TYPES):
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


def _tuning_uncached(
    tol_pos: Any,
    tol_rot: Any,
    max_iter: Any,
    onset: Any,
    damping: Any,
    lam: Any,
    min_damping: Any,
    error_gain: Any,
    max_step: Any,
) -> tuple[Any, Settings]:
    """Check the numeric options of :func:`ik`; return (policy, Settings).

    The Settings have no deadline (``inf``); the caller sets it per call.
    """
    tol_pos = _positive(tol_pos, "tol_pos")
    tol_rot = _positive(tol_rot, "tol_rot")
    if damping not in POLICIES:
        raise InvalidArgument(
            f"damping must be one of {POLICIES}, got {damping!r}", argument="damping"
        )
    max_step = _positive(max_step, "max_step")
    policy = make_policy(
        damping,
        lam=_nonnegative(lam, "lam"),
        min_damping=_nonnegative(min_damping, "min_damping"),
        error_gain=_positive(error_gain, "error_gain"),
        max_step=max_step,
        onset=_positive(onset, "damping_onset"),
    )
    settings = Settings(
        max_iter=as_count(max_iter, "max_iter", 1),
        tol_pos=tol_pos,
        tol_rot=tol_rot,
        tp2=tol_pos * tol_pos,
        tr2=tol_rot * tol_rot,
        max_step=max_step,
        deadline=math.inf,
    )
    return policy, settings


# the checked options are a pure function of the (hashable, typed) arguments:
# memoised, so a call with the options of an earlier one skips the checks
_tuning_cached = functools.lru_cache(maxsize=64, typed=True)(_tuning_uncached)


def _tuning(*args: Any) -> tuple[Any, Settings]:
    try:
        return _tuning_cached(*args)
    except TypeError:  # an unhashable argument (e.g. an array): check it directly
        return _tuning_uncached(*args)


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
    damping_onset: float = 0.01,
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
            singularity (default ``robots.singularity.SINGULAR_THRESHOLD``).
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
        damping_onset: ε of ``"adaptive"`` damping, the σ_min below which it
            damps (> 0); a tuning knob, not the singularity threshold.

    Returns:
        :class:`IKResult`. An unreachable target is not an error: ``success`` is
        False and ``message`` says why.

    Raises:
        InvalidArgument: target not a 4x4 rigid transform, q0 of the wrong shape or
            not finite, an unknown damping policy, bad tolerances, counts or seed.
    """
    t_start = time.perf_counter()
    T = check_transform(target, "target")
    threshold = _positive(singular_threshold, "singular_threshold")
    policy, S = _tuning(
        tol_pos,
        tol_rot,
        max_iter,
        damping_onset,
        damping,
        lam,
        min_damping,
        error_gain,
        max_step,
    )
    if time_budget is not None:
        budget = as_scalar(time_budget, "time_budget", positive=True)
        S = S._replace(deadline=t_start + budget)
    rows = rows_of(robot, mask, position_only)
    q0 = _q0(q0, robot.n)
    n_restarts = as_count(restarts, "restarts", 0)
    rng_seed = _check_seed(seed)
    analytic = bool(analytic_seed) and robot.structure in ANALYTIC
    jn, near = joints_of(robot)
    P = Problem(robot, robot.data, T, rows, jn)
    first = first_seed(robot, P, q0, analytic, near)
    done = None
    if first is not None and P.full and type(policy) is ErrorDamping:
        # the default case: its first start (usually the answer) run at once,
        # without the search machinery
        a = run_start(P, S, policy, first, fast_attempt, True)
        if a.converged:
            exact = first.exact and a.iterations == 0
            ref = None if exact else (jn.default_q if q0 is None else q0)
            return _result(robot, P, S, a, ref, threshold, (1, a.iterations), t_start)
        done = (first, a)
    starts = seeds(
        robot, P, q0, n_restarts, rng_seed, analytic, first, done is not None
    )
    best, exact, counts = _search(P, S, policy, starts, done)
    ref = None if exact else (jn.default_q if q0 is None else q0)
    return _result(robot, P, S, best, ref, threshold, counts, t_start)


def run_start(
    P: Problem, S: Settings, policy: Any, s: Seed, run: Any, fast: bool
) -> AttemptResult:
    """Run one start: the FK check of a closed-form branch, else an attempt.

    ``run``: the attempt (:func:`~planner.ik.kernel.fast_attempt` when ``fast``,
    the default case, else :func:`~planner.ik.attempt.run_attempt`).
    """
    q = s.q if s.exact else s.q.copy()
    if not s.exact:
        P.joints.project(q)
    a = check_exact(P, q, S) if s.exact and fast else None
    if a is None or not a.converged:
        a = run(P, q, policy, S, s.probe)
    return a


def _search(
    P: Problem,
    S: Settings,
    policy: Any,
    starts: Iterator[Seed],
    done: tuple[Seed, AttemptResult] | None = None,
) -> tuple[AttemptResult, bool, tuple[int, int]]:
    """Run attempts from the starts until one converges (or the budget ends).

    ``done``: a start already run and its outcome, counted first.

    Returns:
        (the best attempt by ``pos_error/tol_pos + rot_error/tol_rot``, whether
        it is a closed-form branch that converged as it was, (attempts, total
        iterations)).
    """
    fast = P.full and type(policy) is ErrorDamping
    run = fast_attempt if fast else run_attempt
    best: AttemptResult | None = None
    best_score = math.inf
    best_exact = probe_rejected = False
    attempts = total_it = 0
    todo = starts if done is None else itertools.chain((done[0],), starts)
    for s in todo:
        if s.retry and not probe_rejected:
            continue
        if done is not None:
            a, done = done[1], None
        else:
            a = run_start(P, S, policy, s, run, fast)
        if a.rejected:
            probe_rejected = True
            continue
        attempts += 1
        total_it += a.iterations
        score = a.pos_error / S.tol_pos + a.rot_error / S.tol_rot
        if best is None or score < best_score:
            exact = s.exact and a.converged and a.iterations == 0
            best, best_score, best_exact = a, score, exact
        if a.converged or time.perf_counter() > S.deadline:
            break
    assert best is not None  # a retry of a rejected probe is never rejected
    return best, best_exact, (attempts, total_it)


def _result(
    robot: Any,
    P: Problem,
    S: Settings,
    best: AttemptResult,
    ref: Array | None,
    threshold: float,
    counts: tuple[int, int],
    t_start: float,
) -> IKResult:
    """Project the best attempt's q, check it by FK, and build the result.

    ``ref``: the configuration whose turns the full-turn joints take (None: q
    is a converged closed-form branch, already inside the limits and on the
    turns nearest the reference).
    """
    jn = P.joints
    q, ok = best.q, best.converged
    moved = False
    if ref is not None:  # (a closed-form branch is inside the limits already)
        moved = (not ok or jn.has_wrap) and jn.project(q)
        if jn.has_wrap:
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
        sigma: Any = PendingSigma(Js, robot, best.at)
        msg = f"converged in {counts[1]} iterations ({counts[0]} attempt(s))"
    else:
        sigma = PendingSigma(Js, robot, best.at).value()
        timed_out = time.perf_counter() > S.deadline
        msg = failure_message(robot, P, S, pe, re, sigma, threshold, counts, timed_out)
    # (positional: the field order of IKResult, cheaper than keywords)
    return IKResult(
        q,
        success,
        counts[1],
        pe,
        re,
        sigma,
        msg,
        counts[0],
        time.perf_counter() - t_start,
    )
