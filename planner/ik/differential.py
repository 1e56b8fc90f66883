r"""One differential-IK step as a QP: tool twist tracking under joint limits.

:func:`ik_step` solves

.. math::
    \min_{\Delta q} \tfrac12 \|J \Delta q - \xi\,dt\|^2
    + \tfrac12 \lambda^2 \|\Delta q - N s\|^2
    \quad \text{s.t.}\quad q_{lo} \le q + \Delta q \le q_{hi},\;
    |\Delta q| \le \dot q_{max}\, dt

with qpsolvers (OSQP by default, with a bounded-least-squares fallback where a
first-order solver stalls near a singularity). ``N s`` is a null-space motion
of redundant arms (manipulability gradient plus a pull to mid-range).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.validation import as_scalar, as_vector

from ..errors import PlanningError
from .problem import as_matrix

Array = NDArray[np.float64]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class QPStepFailure(PlanningError):
    """The differential-IK QP could not be solved; ``problem`` holds the QP."""


@dataclass(frozen=True)
class IKStepResult:
    """Outcome of :func:`ik_step`.

    Attributes:
        dq: (n,) joint step [rad or m]; ``q + dq`` within ``qlim`` and
            ``|dq| ≤ vlim · dt`` (verified after the solve).
        q_next: (n,) ``q + dq``.
        twist: (6,) achieved tool twist ``J dq / dt`` ``[v; ω]`` in the base frame
            [m/s, rad/s].
        sigma_min: σ_min of the task Jacobian at q.
        clipped: True if the solver's step had to be clipped to the bounds
            (solver tolerance), False if it satisfied them as returned.
        status: solver name and outcome, e.g. ``"osqp: solved"``.
    """

    dq: Array
    q_next: Array
    twist: Array
    sigma_min: float
    clipped: bool
    status: str


def _manipulability_gradient(
    robot: Any, data: Any, q: Array, rows: Any, h: float = 1e-6
) -> Array:
    """Central-difference gradient of ``sqrt(det(J Jᵀ))`` (task rows) [per rad]."""
    n = robot.n
    g = np.empty(n)
    m, d, fid = robot.model, data, robot.tool_frame_id
    for i in range(n):
        vals = []
        for s in (h, -h):
            qq = q.copy()
            qq[i] += s
            J = as_matrix(pin.computeFrameJacobian(m, d, qq, fid, _LWA))[rows]
            vals.append(math.sqrt(max(0.0, float(np.linalg.det(J @ J.T)))))
        g[i] = (vals[0] - vals[1]) / (2 * h)
    return g


def _null_space_motion(
    robot: Any, data: Any, q: Array, J: Array, rows: Any, gain: float
) -> Array:
    """Return ``N s``, the secondary motion projected on the null space of J.

    ``s`` is the manipulability gradient plus a pull to mid-range, times
    ``gain``; ``N = I − J⁺J``.
    """
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    grad = _manipulability_gradient(robot, data, q, rows)
    mid = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), q)
    width = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    grad = grad - (q - mid) / width**2
    N = np.eye(q.size) - np.linalg.pinv(J) @ J
    return N @ (gain * grad)


def _solve_box_qp(
    J: Array,
    target: Array,
    ref: Array,
    lam2: float,
    lb: Array,
    ub: Array,
    solver: str,
) -> tuple[Array, str]:
    """Solve ``min ½‖J x − target‖² + ½λ²‖x − ref‖², lb ≤ x ≤ ub``; (x, status).

    The unconstrained minimiser ``(JᵀJ + λ²I)⁻¹ (Jᵀ target + λ² ref)`` is the
    answer when it is inside the box (no bound active: no solver needed, and
    OSQP's polishing, which prints when it finds no active set, is not run).
    Otherwise the QP goes to ``solver``; where that finds no solution, the
    bounded least-squares problem is solved exactly (BVLS).
    """
    import qpsolvers

    n = J.shape[1]
    P = J.T @ J + lam2 * np.eye(n)
    c = -(J.T @ target) - lam2 * ref
    x = np.linalg.solve(P, -c)
    if np.isfinite(x).all() and np.all(x >= lb) and np.all(x <= ub):
        return x, f"{solver}: not needed (no bound active: closed-form optimum)"
    if solver == "osqp":
        from scipy import sparse

        P = sparse.csc_matrix(P)
    problem = qpsolvers.Problem(P, c, lb=lb, ub=ub)
    opts: dict[str, Any] = {}
    if solver == "osqp":
        opts = {
            "polishing": True,
            "raise_error": False,
            "eps_abs": 1e-10,
            "eps_rel": 1e-10,
            "max_iter": 20000,
            "verbose": False,
        }
    try:
        with warnings.catch_warnings():
            # a solver that stops early is handled below, not reported twice
            warnings.simplefilter("ignore", UserWarning)
            sol = qpsolvers.solve_problem(problem, solver=solver, **opts)
    except Exception as err:  # a backend error: wrap with the problem attached
        raise QPStepFailure(
            f"ik_step: solver {solver!r} raised {type(err).__name__}: {err}",
            argument="solver",
            problem=problem,
        ) from err
    if sol.found and sol.x is not None and np.isfinite(sol.x).all():
        return np.asarray(sol.x, dtype=float), f"{solver}: solved"
    # The box-constrained least squares always has a solution; a first-order
    # solver can stall on it near a singularity (P almost singular). Solve it
    # exactly as the bounded least-squares problem it is.
    from scipy.optimize import lsq_linear

    A = np.vstack([J, math.sqrt(lam2) * np.eye(n)])
    b = np.concatenate([target, math.sqrt(lam2) * ref])
    res = lsq_linear(A, b, bounds=(lb, ub), method="bvls", tol=1e-12)
    if not np.isfinite(res.x).all():
        raise QPStepFailure(
            f"ik_step: solver {solver!r} found no solution of the "
            "differential-IK QP, nor did the bounded least-squares fallback",
            argument="solver",
            problem=problem,
        )
    note = f"{solver}: solved (no {solver} solution; solved by bounded least squares)"
    return np.asarray(res.x, dtype=float), note


def ik_step(
    robot: Any,
    q: Any,
    twist: Any,
    dt: float,
    limits: Any = None,
    *,
    damping: float = 1e-3,
    secondary_gain: float = 1.0,
    solver: str = "osqp",
) -> IKStepResult:
    r"""Return one QP differential-IK step tracking a tool twist under joint limits.

    Solves

    .. math::
        \min_{\Delta q} \tfrac12 \|J \Delta q - \xi\,dt\|^2
        + \tfrac12 \lambda^2 \|\Delta q - N s\|^2
        \quad \text{s.t.}\quad q_{lo} \le q + \Delta q \le q_{hi},\;
        |\Delta q| \le \dot q_{max}\, dt

    with ``J`` the task rows of the base-frame Jacobian, ξ the twist, and — for
    redundant arms (n > task rows) — ``s`` a secondary motion (gradient of the
    manipulability ``sqrt(det(J Jᵀ))`` plus a pull toward mid-range of the joint
    limits, times ``secondary_gain · dt``) projected on the null space by
    ``N = I − J⁺J``, so it does not disturb the tracking. Without active limits
    and with λ → 0 the step is the pseudo-inverse step ``J⁺ ξ dt``.

    Args:
        robot: a :class:`robots.Robot`.
        q: (n,) current configuration [rad or m].
        twist: (6,) desired tool twist ``[v; ω]`` in the base frame [m/s, rad/s]
            (rows outside ``robot.task_rows`` are ignored).
        dt: step duration [s] (> 0).
        limits: :class:`planner.Limits` (its ``velocity``) or None for the
            robot's ``vlim``.
        damping: λ (≥ 0) of the regularization.
        secondary_gain: gain of the null-space objective (0 disables it).
        solver: qpsolvers solver name: ``"osqp"`` (default), ``"daqp"``,
            ``"proxqp"`` where installed.

    Returns:
        :class:`IKStepResult`.

    Raises:
        InvalidArgument: bad shapes, NaN, dt ≤ 0, an unknown solver.
        QPStepFailure: the solver found no solution (``.problem`` attached).
    """
    import qpsolvers

    from ..limits import resolve

    n = robot.n
    q = as_vector(q, n, "q")
    xi = as_vector(twist, 6, "twist")
    dt = as_scalar(dt, "dt", positive=True)
    damping = as_scalar(damping, "damping", nonnegative=True)
    secondary_gain = as_scalar(secondary_gain, "secondary_gain", nonnegative=True)
    if solver not in qpsolvers.available_solvers:
        raise InvalidArgument(
            f"solver must be one of the installed qpsolvers "
            f"{qpsolvers.available_solvers}, got {solver!r}",
            argument="solver",
        )
    vmax = resolve(limits, robot).velocity
    rows = list(robot.task_rows) if robot.task_rows is not None else list(range(6))
    data = robot.data
    fid = robot.tool_frame_id
    Jfull = as_matrix(pin.computeFrameJacobian(robot.model, data, q, fid, _LWA))
    J = Jfull[rows]
    target = xi[rows] * dt
    k = len(rows)
    s = np.linalg.svd(J, compute_uv=False)
    smin = float(s[-1]) if s.size >= min(k, n) else 0.0
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    big = 1e20
    lb = np.maximum(np.where(np.isfinite(lo), lo - q, -big), -vmax * dt)
    ub = np.minimum(np.where(np.isfinite(hi), hi - q, big), vmax * dt)
    lb = np.minimum(lb, ub)  # q outside its limits: move back as fast as allowed
    ref = np.zeros(n)
    if n > k and secondary_gain > 0:
        ref = _null_space_motion(robot, data, q, J, rows, secondary_gain * dt)
    lam2 = max(damping * damping, 1e-12)
    dq, note = _solve_box_qp(J, target, ref, lam2, lb, ub, solver)
    dq_c = np.minimum(np.maximum(dq, lb), ub)
    clipped = bool(np.any(dq_c != dq))
    q_next = q + dq_c
    # rounding of q + dq must not leave the limits either
    q_next = np.minimum(np.maximum(q_next, lo), hi)
    dq_c = q_next - q
    status = note + (" (step clipped to the bounds)" if clipped else "")
    return IKStepResult(
        dq=dq_c,
        q_next=q_next,
        twist=Jfull @ dq_c / dt,
        sigma_min=smin,
        clipped=clipped,
        status=status,
    )
