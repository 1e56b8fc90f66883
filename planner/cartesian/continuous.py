r"""``on_singularity="slow"``: exact continuation of the IK branch along a path.

Every sample is an exact IK solution (within the IK tolerances) of the path
pose, the one nearest the previous sample in the max-norm (closed form where
the structure has one: deterministic, and exact even at σ_min ≈ 1e-3 where
Newton steps are ill-conditioned). A sample is accepted only when its largest
joint step from the previous one is at most ``max_joint_step``; otherwise the
path-parameter step is bisected (the pose at the midpoint is inserted) and the
test repeated, down to ``min_ds``. Near a singularity the continuous branch may
move very fast in ``s`` (the wrist joints θ4, θ6 of a spherical wrist swing by
≈ π while the line passes σ_min ≈ 1e-3); bisection resolves that swing with
many samples, and the joint spline plus time-optimal retiming then slow the
motion down there. A step that does not shrink under bisection is a genuine
discontinuity (branch flip) and is never accepted.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import PlanningError
from ..ik import ik
from ..ik.analytic import analytic_solutions
from .samples import (
    CartesianSamples,
    SampleList,
    Unwrap,
    follow_error,
    limit_reason,
    pose_error,
    revolute_mask,
    singular_error,
)

Array = NDArray[np.float64]


def _continuous_candidate(
    robot: Any,
    T: Array,
    q_prev: Array,
    guess: Array,
    tol: tuple[float, float],
    threshold: float,
    max_joint_step: float,
) -> tuple[Array | None, str]:
    """Return the exact IK solution of ``T`` nearest ``q_prev`` (max-norm), or None.

    Closed-form structures (:func:`planner.ik.analytic.analytic_solutions`): every
    branch, each revolute joint shifted by whole turns toward ``q_prev`` (joint
    limits are *not* applied here, so that the caller can tell when the
    continuous branch leaves them). Where no branch is within
    ``max_joint_step`` (or the structure has no closed form, or a branch is the
    degenerate representative at an exact singularity), warm-started numeric IK
    from ``q_prev`` and from the linear extrapolation ``guess`` adds candidates.
    Only solutions within the IK tolerances ``tol = (pos, rot)`` are candidates.
    """
    rev = revolute_mask(robot, q_prev.size)
    two_pi = 2.0 * math.pi
    cands: list[Array] = []
    for x in analytic_solutions(robot, T):
        x = np.where(rev, x + two_pi * np.round((q_prev - x) / two_pi), x)
        e = pose_error(robot.fk(x), T)
        if np.linalg.norm(e[:3]) <= tol[0] and np.linalg.norm(e[3:]) <= tol[1]:
            cands.append(x)
    why = "no closed-form solution" if not cands else ""

    def nearest() -> tuple[Array | None, float]:
        if not cands:
            return None, math.inf
        d = [float(np.abs(c - q_prev).max()) for c in cands]
        k = int(np.argmin(d))
        return cands[k], d[k]

    best, dist = nearest()
    if dist > max_joint_step:
        for start in (q_prev, guess):
            res = ik(
                robot,
                T,
                start,
                tol_pos=tol[0],
                tol_rot=tol[1],
                restarts=0,
                analytic_seed=False,
                singular_threshold=threshold,
            )
            if res.success:
                cands.append(Unwrap(robot)(res.q, q_prev))
            elif not why or why == "no closed-form solution":
                why = res.message
        best, dist = nearest()
    return best, why


def _fail(
    robot: Any, sk: float, T: Array, q: Array, why: str, threshold: float
) -> PlanningError:
    sigma = float(robot.singularity(q, threshold).sigma_min)
    if sigma < 2 * threshold:
        return singular_error(
            robot,
            sk,
            T,
            q,
            threshold,
            f"on_singularity='slow' cannot follow it: {why}",
            sigma=sigma,
            advice="use on_singularity='damp', or re-plan around it",
        )
    return follow_error(sk, T, why)


def _stuck_reason(
    q: Array | None,
    why: str,
    jump: float,
    ds: float,
    ext: Array | None,
    lo: Array,
    hi: Array,
) -> str:
    """Say why bisection down to ``min_ds`` did not make the step continuous."""
    if q is None:
        return why or "IK found no solution"
    reason = (
        f"joint jump {jump:.3g} rad does not shrink under bisection "
        f"(down to Δs = {ds:.2g}): an IK branch flip or a discontinuous branch"
    )
    if ext is not None and ((ext < lo) | (ext > hi)).any():
        reason += "; " + limit_reason(ext, lo, hi)
    return reason


def _finish(robot: Any, out: SampleList, threshold: float) -> CartesianSamples:
    """Fill σ_min and the pose errors of every sample and build the result."""
    for k, (x, T) in enumerate(zip(out.qs, out.Ts, strict=True)):
        Tc, J = robot.fk_and_jacobian(x)
        Jt = J[robot.task_rows] if robot.task_rows is not None else J
        out.sig[k] = float(np.linalg.svd(Jt, compute_uv=False)[-1])
        e = pose_error(Tc, T)
        out.perr[k] = float(np.linalg.norm(e[:3]))
        out.rerr[k] = float(np.linalg.norm(e[3:]))
    return out.build(threshold)


def solve_continuous(
    robot: Any,
    q_start: Array,
    poses_fn: Any,
    s: Array,
    *,
    singular_threshold: float,
    tol_pos: float = 1e-6,
    tol_rot: float = 1e-6,
    max_joint_step: float = 0.05,
    min_ds: float = 1e-7,
) -> tuple[CartesianSamples, int]:
    r"""Follow the IK branch continuous with ``q_start`` exactly along a path.

    See the module docstring. The first-order prediction ``Δq ≈ J⁺ Δx`` that
    :func:`planner.cartesian.follow.solve_cartesian` uses is not reliable at
    near-singular poses; the continuity bound replaces it. Inputs are checked by
    the caller.

    Args:
        robot: the robot.
        q_start: (n,) start configuration (``fk(q_start) = poses_fn([s[0]])[0]``).
        poses_fn: ``s`` (m,) → (m, 4, 4) path poses.
        s: (m,) increasing initial samples of the path parameter in [0, 1].
        singular_threshold: σ_min threshold (recorded, not enforced).
        tol_pos: IK position tolerance [m].
        tol_rot: IK rotation tolerance [rad].
        max_joint_step: largest accepted joint step between samples [rad or m].
        min_ds: smallest path-parameter step of the bisection.

    Returns:
        The samples (deviation 0) and the number of samples inserted by bisection.

    Raises:
        SingularPath: near a singularity (σ_min < 2 × threshold) the continuous
            branch leaves ``robot.qlim`` or cannot be followed.
        PlanningError: the same away from singularities, or the path is
            unreachable.
    """
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    out = SampleList(q_start, s[0], poses_fn(np.array([s[0]]))[0], 0.0)
    inserted = 0
    for s_target in np.asarray(s, dtype=float)[1:]:
        pending = [float(s_target)]
        while pending:
            sk = pending[-1]
            T = poses_fn(np.array([sk]))[0]
            q_prev = out.qs[-1]
            ext = out.extrapolate(sk)
            guess = q_prev if ext is None else ext
            q, why = _continuous_candidate(
                robot,
                T,
                q_prev,
                guess,
                (tol_pos, tol_rot),
                singular_threshold,
                max_joint_step,
            )
            jump = math.inf if q is None else float(np.abs(q - q_prev).max())
            if jump <= max_joint_step:
                if ((q < lo) | (q > hi)).any():
                    raise _fail(
                        robot, sk, T, q, limit_reason(q, lo, hi), singular_threshold
                    )
                out.append(q, sk, T, 0.0, 0.0, 0.0)
                pending.pop()
                continue
            ds = sk - out.ss[-1]
            if 0.5 * ds < min_ds:
                reason = _stuck_reason(q, why, jump, ds, ext, lo, hi)
                x = q_prev if q is None else q
                raise _fail(robot, sk, T, x, reason, singular_threshold)
            pending.append(out.ss[-1] + 0.5 * ds)
            inserted += 1
    return _finish(robot, out, singular_threshold), inserted
