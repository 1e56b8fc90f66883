r"""Cartesian LIN/CIRC: straight tool lines and circular arcs solved to joint paths.

The tool path is sampled with slerp for orientation, warm-started IK is solved
at every sample, σ_min is watched and joint jumps (IK branch flips, ±π wraps)
that the path step does not warrant are rejected; the samples become a
:class:`planner.spline.JointPath` that the time parameterisation retimes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument

from .spline import JointPath, sample_path

Array = NDArray[np.float64]


# ---------------------------------------------------------------- Cartesian
@dataclass
class CartesianSamples:
    """A Cartesian path solved to joint space sample by sample.

    Attributes:
        s: (m,) path parameter in [0, 1].
        poses: (m, 4, 4) target tool poses.
        q: (m, n) joint solutions (continuous: no branch flips).
        sigma_min: (m,) σ_min of the task Jacobian at each solution.
        pos_error: (m,) tool position error [m].
        rot_error: (m,) tool rotation error [rad].
        deviation: largest position error accepted (``"damp"``) [m].
        singular: (m,) True where σ_min < threshold.
    """

    s: Array
    poses: Array
    q: Array
    sigma_min: Array
    pos_error: Array
    rot_error: Array
    deviation: float = 0.0
    singular: Array = field(default_factory=lambda: np.zeros(0, bool))


def _rotvec_from_matrix(R: Array) -> Array:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_rotvec()


def line_poses(T0: Array, T1: Array, s: Array) -> Array:
    """Return (m, 4, 4) poses on the straight line T0 → T1 (slerp orientation)."""
    from scipy.spatial.transform import Rotation, Slerp

    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([T0[:3, :3], T1[:3, :3]])))
    out = np.tile(np.eye(4), (s.size, 1, 1))
    out[:, :3, :3] = slerp(s).as_matrix()
    out[:, :3, 3] = T0[:3, 3] + s[:, None] * (T1[:3, 3] - T0[:3, 3])
    return out


def arc_geometry(p0: Array, p1: Array, p2: Array) -> tuple[Array, float, Array, Array]:
    """Return centre, radius, in-plane unit axes (e0, e1) and sweep of the arc.

    The arc starts at ``p0``, passes ``p1`` and ends at ``p2``; points are
    ``c + r (cos φ e0 + sin φ e1)``, φ from 0 to the sweep angle.

    Raises:
        InvalidArgument: the three points are (nearly) collinear.
    """
    a = p1 - p0
    b = p2 - p0
    nrm = np.cross(a, b)
    nn = float(nrm @ nrm)
    if nn < 1e-14 * max(float(a @ a) * float(b @ b), 1e-30):
        raise InvalidArgument(
            "via and target must not be collinear with the start position (a "
            "circle needs three non-collinear points); use lin for a line",
            argument="via",
        )
    centre = p0 + (
        np.cross(nrm, a) * float(b @ b) + np.cross(b, nrm) * float(a @ a)
    ) / (2 * nn)
    r = float(np.linalg.norm(p0 - centre))
    e0 = (p0 - centre) / r
    axis = nrm / math.sqrt(nn)
    e1 = np.cross(axis, e0)

    def ang(p: Array) -> float:
        v = p - centre
        phi = math.atan2(float(v @ e1), float(v @ e0))
        return phi if phi >= 0 else phi + 2 * math.pi

    sweep = ang(p2)
    return centre, r, np.stack([e0, e1]), np.array([ang(p1), sweep])


def arc_poses(T0: Array, Tv: Array, T1: Array, s: Array) -> Array:
    """Return (m, 4, 4) poses on the circular arc T0 → Tv → T1 (slerp orientation).

    The orientation is slerped from T0 to T1 over the swept angle; the via pose's
    orientation is not imposed (only its position defines the circle).
    """
    from scipy.spatial.transform import Rotation, Slerp

    centre, r, E, angs = arc_geometry(T0[:3, 3], Tv[:3, 3], T1[:3, 3])
    phi = s * angs[1]
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([T0[:3, :3], T1[:3, :3]])))
    out = np.tile(np.eye(4), (s.size, 1, 1))
    out[:, :3, :3] = slerp(s).as_matrix()
    out[:, :3, 3] = centre + r * (
        np.cos(phi)[:, None] * E[0] + np.sin(phi)[:, None] * E[1]
    )
    return out


def _line_fn(T0: Array, T1: Array) -> Any:
    """Return ``s ↦ line_poses(T0, T1, s)`` with the slerp built once."""
    from scipy.spatial.transform import Rotation, Slerp

    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([T0[:3, :3], T1[:3, :3]])))
    p0, dp = T0[:3, 3].copy(), T1[:3, 3] - T0[:3, 3]

    def fn(s: Array) -> Array:
        s = np.asarray(s, dtype=float)
        out = np.tile(np.eye(4), (s.size, 1, 1))
        out[:, :3, :3] = slerp(s).as_matrix()
        out[:, :3, 3] = p0 + s[:, None] * dp
        return out

    return fn


def _arc_fn(T0: Array, Tv: Array, T1: Array) -> Any:
    """Return ``s ↦ arc_poses(T0, Tv, T1, s)`` with the geometry built once."""
    from scipy.spatial.transform import Rotation, Slerp

    centre, r, E, angs = arc_geometry(T0[:3, 3], Tv[:3, 3], T1[:3, 3])
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([T0[:3, :3], T1[:3, :3]])))

    def fn(s: Array) -> Array:
        s = np.asarray(s, dtype=float)
        phi = s * angs[1]
        out = np.tile(np.eye(4), (s.size, 1, 1))
        out[:, :3, :3] = slerp(s).as_matrix()
        out[:, :3, 3] = centre + r * (
            np.cos(phi)[:, None] * E[0] + np.sin(phi)[:, None] * E[1]
        )
        return out

    return fn


def _unwrap(q: Array, ref: Array, robot: Any) -> Array:
    """Shift revolute joints by multiples of 2π toward ``ref`` when within qlim."""
    out = q.copy()
    types = getattr(robot, "joint_types", ("revolute",) * q.size)
    ql = robot.qlim
    for j in range(q.size):
        if types[j] != "revolute":
            continue
        k = round((ref[j] - q[j]) / (2 * math.pi))
        if k:
            cand = q[j] + 2 * math.pi * k
            if ql[j, 0] <= cand <= ql[j, 1]:
                out[j] = cand
    return out


def _task_rows(robot: Any) -> list[int]:
    rows = getattr(robot, "task_rows", None)
    return list(range(6)) if rows is None else list(rows)


def _pose_error(T: Array, Td: Array) -> Array:
    import pinocchio as pin

    e = np.empty(6)
    e[:3] = Td[:3, 3] - T[:3, 3]
    e[3:] = pin.log3(Td[:3, :3] @ T[:3, :3].T)
    return e


def solve_cartesian(
    robot: Any,
    q_start: Array,
    poses: Array,
    s: Array,
    *,
    on_singularity: str = "raise",
    singular_threshold: float = 0.01,
    max_deviation: float = 1e-3,
    tol_pos: float = 1e-6,
    tol_rot: float = 1e-6,
    jump_factor: float = 4.0,
    max_bisect: int = 6,
) -> CartesianSamples:
    """Solve warm-started IK at every pose of a finely sampled Cartesian path.

    Each sample starts from the previous solution. The joint step to the next
    sample is predicted to first order (``Δq ≈ J⁺ e``); a solution farther than
    ``jump_factor`` times that prediction (plus 1 mrad) is an IK branch flip or
    a ±π wrap and is never accepted: the step is bisected (up to ``max_bisect``
    levels, extra samples are inserted) and, if that does not help, the path is
    rejected. Revolute joints are unwrapped by 2π toward the previous sample.
    ``"slow"`` is delegated to :func:`solve_continuous` (exact continuation of
    the branch, poses between the given ones interpolated by line and slerp).

    Args:
        robot: the robot.
        q_start: (n,) start configuration; ``fk(q_start)`` must equal ``poses[0]``.
        poses: (m, 4, 4) tool poses along the path.
        s: (m,) path parameter of the poses in [0, 1].
        on_singularity: ``"raise"``, ``"slow"`` or ``"damp"`` (see :func:`lin`).
        singular_threshold: σ_min of the task Jacobian below which a sample is
            singular.
        max_deviation: largest tool position deviation [m] (and rotation [rad])
            that ``"damp"`` may accept.
        tol_pos: IK position tolerance [m].
        tol_rot: IK rotation tolerance [rad].
        jump_factor: allowed ratio of the joint step to its first-order prediction.
        max_bisect: bisection depth of a rejected step.

    Returns:
        The :class:`CartesianSamples` (possibly with inserted samples).

    Raises:
        SingularPath: ``"raise"`` and σ_min < threshold at some sample, or
            ``"slow"``/``"damp"`` could not follow the path there.
        PlanningError: an IK branch flip that bisection could not avoid, or IK
            failing away from singularities (names s and the pose).
    """
    from .errors import PlanningError, SingularPath
    from .ik import ik

    if on_singularity == "slow":
        # exact continuation of the branch (solve_continuous); poses between the
        # given ones are interpolated (straight line + slerp) for the bisection
        s_arr = np.asarray(s, dtype=float)
        P = np.asarray(poses, dtype=float)

        def poses_fn(sv: Array) -> Array:
            k = np.clip(np.searchsorted(s_arr, sv, side="right") - 1, 0, s_arr.size - 2)
            f = (sv - s_arr[k]) / (s_arr[k + 1] - s_arr[k])
            return np.array(
                [
                    line_poses(P[i], P[i + 1], np.array([fi]))[0]
                    for i, fi in zip(k, f, strict=True)
                ]
            )

        return solve_continuous(
            robot,
            q_start,
            poses_fn,
            s_arr,
            singular_threshold=singular_threshold,
            tol_pos=tol_pos,
            tol_rot=tol_rot,
        )[0]

    rows = _task_rows(robot)
    qs = [q_start.copy()]
    ss = [float(s[0])]
    Ts = [poses[0]]
    sig = [robot.singularity(q_start, singular_threshold).sigma_min]
    perr = [0.0]
    rerr = [0.0]
    dev = 0.0

    def singular_error(
        sk: float, T: Array, q: Array, sigma: float, reason: str = ""
    ) -> SingularPath:
        kind = robot.singularity(q, singular_threshold).kind
        rel = "<" if sigma < singular_threshold else "near"
        return SingularPath(
            f"the Cartesian path passes a singularity at s = {sk:.4f}: σ_min = "
            f"{sigma:.3g} {rel} singular_threshold = {singular_threshold:g}"
            + (f" ({kind} singularity)" if kind else "")
            + (f"; {reason}" if reason else "")
            + f", tool position {np.round(T[:3, 3], 4).tolist()}; use "
            "on_singularity='slow' or 'damp', or re-plan around it",
            argument="target",
            s=sk,
            pose=T.copy(),
            sigma_min=sigma,
            threshold=singular_threshold,
            kind=kind,
        )

    def accept_damped(q_prev: Array, T: Array, sk: float, sigma: float) -> None:
        # damped step: bounded joint motion, bounded tool deviation
        nonlocal dev
        q = _damped_step(robot, q_prev, T, rows, singular_threshold)
        err = _pose_error(robot.fk(q), T)
        d = max(float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:])))
        if d > max_deviation:
            raise singular_error(sk, T, q, sigma)
        dev = max(dev, d)
        qs.append(q)
        ss.append(sk)
        Ts.append(T)
        sig.append(robot.singularity(q, singular_threshold).sigma_min)
        perr.append(float(np.linalg.norm(err[:3])))
        rerr.append(float(np.linalg.norm(err[3:])))

    def step(q_prev: Array, T: Array, sk: float, depth: int) -> None:
        Tc, J = robot.fk_and_jacobian(q_prev)
        Jt = J[rows]
        e = _pose_error(Tc, T)[rows]
        pred = float(np.abs(np.linalg.lstsq(Jt, e, rcond=1e-10)[0]).max())
        res = ik(
            robot,
            T,
            q_prev,
            tol_pos=tol_pos,
            tol_rot=tol_rot,
            restarts=0,
            analytic_seed=False,
            singular_threshold=singular_threshold,
        )
        q = _unwrap(res.q, q_prev, robot)
        jump = float(np.abs(q - q_prev).max())
        if jump > jump_factor * pred + 1e-3 and len(qs) >= 2 and ss[-1] > ss[-2]:
            # retry from the linear extrapolation of the last two samples: the
            # continuation of the current branch (helps right past a singularity)
            guess = q_prev + (q_prev - qs[-2]) * (sk - ss[-1]) / (ss[-1] - ss[-2])
            guess = np.clip(guess, robot.qlim[:, 0], robot.qlim[:, 1])
            res2 = ik(
                robot,
                T,
                guess,
                tol_pos=tol_pos,
                tol_rot=tol_rot,
                restarts=0,
                analytic_seed=False,
                singular_threshold=singular_threshold,
            )
            q2 = _unwrap(res2.q, q_prev, robot)
            jump2 = float(np.abs(q2 - q_prev).max())
            if res2.success and jump2 < jump:
                res, q, jump = res2, q2, jump2
        sigma = robot.singularity(q, singular_threshold).sigma_min
        # a continuous motion shrinks with the step; a branch flip does not: after
        # a few bisections a small step is accepted even where the first-order
        # prediction is poor (near singularities)
        ok = res.success and (
            jump <= jump_factor * pred + 1e-3 or (depth >= 3 and jump <= 0.02)
        )
        if sigma < singular_threshold and on_singularity == "raise":
            raise singular_error(sk, T, q, sigma)
        if sigma < singular_threshold and on_singularity == "damp":
            accept_damped(q_prev, T, sk, sigma)
            return
        if not ok and depth < max_bisect:
            # bisect: an intermediate pose, then this one
            s_prev = ss[-1]
            sm = 0.5 * (s_prev + sk)
            Tm = _interp_pose(Ts[-1], T)
            step(q_prev, Tm, sm, depth + 1)
            step(qs[-1], T, sk, depth + 1)
            return
        if not ok:
            if on_singularity == "damp" and sigma < 2 * singular_threshold:
                accept_damped(q_prev, T, sk, sigma)
                return
            why = (
                res.message
                if not res.success
                else (
                    f"joint jump {jump:.3g} rad where {pred:.3g} was predicted "
                    "(IK branch flip or wrap)"
                )
            )
            if len(qs) >= 2 and ss[-1] > ss[-2]:
                # where the continuation of the current branch would go
                ext = q_prev + (q_prev - qs[-2]) * (sk - ss[-1]) / (ss[-1] - ss[-2])
                lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
                out = np.flatnonzero((ext < lo) | (ext > hi))
                if out.size:
                    j = int(out[0])
                    why += (
                        f"; the continuous IK branch leaves robot.qlim (joint {j} "
                        f"would reach {ext[j]:.4g}, limits [{lo[j]:.4g}, "
                        f"{hi[j]:.4g}])"
                    )
            if sigma < 2 * singular_threshold or res.sigma_min < singular_threshold:
                # report the σ_min of the failing sample itself (not the solver's
                # smallest iterate) and why it failed
                raise singular_error(sk, T, q, sigma, why)
            why = (
                res.message
                if not res.success
                else (
                    f"joint jump {jump:.3g} rad where {pred:.3g} was predicted "
                    "(IK branch flip or wrap)"
                )
            )
            raise PlanningError(
                f"target: the Cartesian path cannot be followed at s = {sk:.4f} "
                f"(tool position {np.round(T[:3, 3], 4).tolist()}): {why}",
                argument="target",
                s=sk,
                pose=T.copy(),
            )
        qs.append(q)
        ss.append(sk)
        Ts.append(T)
        sig.append(sigma)
        perr.append(res.pos_error)
        rerr.append(res.rot_error)

    for k in range(1, s.size):
        step(qs[-1], poses[k], float(s[k]), 0)
    Q = np.array(qs)
    sigma_arr = np.array(sig)
    return CartesianSamples(
        s=np.array(ss),
        poses=np.array(Ts),
        q=Q,
        sigma_min=sigma_arr,
        pos_error=np.array(perr),
        rot_error=np.array(rerr),
        deviation=dev,
        singular=sigma_arr < singular_threshold,
    )


def _interp_pose(T0: Array, T1: Array) -> Array:
    return line_poses(T0, T1, np.array([0.5]))[0]


def _damped_step(
    robot: Any, q: Array, T: Array, rows: list[int], threshold: float, iters: int = 5
) -> Array:
    """A few damped least-squares steps toward T with adaptive damping."""
    q = q.copy()
    for _ in range(iters):
        Tc, J = robot.fk_and_jacobian(q)
        Jt = J[rows]
        e = _pose_error(Tc, T)[rows]
        sv = np.linalg.svd(Jt, compute_uv=False)
        smin = float(sv[-1])
        lam2 = (threshold**2) * max(0.0, 1.0 - (smin / threshold) ** 2) + 1e-9
        dq = Jt.T @ np.linalg.solve(Jt @ Jt.T + lam2 * np.eye(len(rows)), e)
        q = q + dq
        ql = robot.qlim
        q = np.clip(q, ql[:, 0], ql[:, 1])
    return q


# ----------------------------------------------------- "slow": exact continuation
def _continuous_candidate(
    robot: Any,
    T: Array,
    q_prev: Array,
    guess: Array,
    tol_pos: float,
    tol_rot: float,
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
    Only solutions within the IK tolerances are candidates.
    """
    from .ik import ik
    from .ik.analytic import analytic_solutions

    types = getattr(robot, "joint_types", ("revolute",) * q_prev.size)
    rev = np.array([t == "revolute" for t in types])
    two_pi = 2.0 * math.pi
    cands: list[Array] = []
    for x in analytic_solutions(robot, T):
        x = np.where(rev, x + two_pi * np.round((q_prev - x) / two_pi), x)
        e = _pose_error(robot.fk(x), T)
        if np.linalg.norm(e[:3]) <= tol_pos and np.linalg.norm(e[3:]) <= tol_rot:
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
                tol_pos=tol_pos,
                tol_rot=tol_rot,
                restarts=0,
                analytic_seed=False,
                singular_threshold=threshold,
            )
            if res.success:
                cands.append(_unwrap(res.q, q_prev, robot))
            elif not why or why == "no closed-form solution":
                why = res.message
        best, dist = nearest()
    return best, why


def solve_continuous(
    robot: Any,
    q_start: Array,
    poses_fn: Any,
    s: Array,
    *,
    singular_threshold: float = 0.01,
    tol_pos: float = 1e-6,
    tol_rot: float = 1e-6,
    max_joint_step: float = 0.05,
    min_ds: float = 1e-7,
) -> tuple[CartesianSamples, int]:
    r"""Follow the IK branch continuous with ``q_start`` exactly along a path.

    This is ``on_singularity="slow"``. Every sample is an exact IK solution (within
    ``tol_pos``/``tol_rot``) of the path pose, the one nearest the previous sample
    (closed form where the structure has one: deterministic, and exact even at
    σ_min ≈ 1e-3 where Newton steps are ill-conditioned). A sample is accepted only
    when its largest joint step from the previous one is at most ``max_joint_step``;
    otherwise the path-parameter step is bisected (the pose at the midpoint is
    inserted) and the test repeated, down to ``min_ds``. Near a singularity the
    continuous branch may move very fast in ``s`` (the wrist joints θ4, θ6 of a
    spherical wrist swing by ≈ π while the line passes σ_min ≈ 1e-3); bisection
    resolves that swing with many samples, and the joint spline plus time-optimal
    retiming then slow the motion down there. A step that does not shrink under
    bisection is a genuine discontinuity (branch flip) and is never accepted.

    The first-order prediction ``Δq ≈ J⁺ Δx`` that :func:`solve_cartesian` uses is
    not reliable at near-singular poses; this continuity bound replaces it.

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
    from .errors import PlanningError, SingularPath

    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    qs = [np.asarray(q_start, dtype=float).copy()]
    ss = [float(s[0])]
    Ts = [poses_fn(np.array([s[0]]))[0]]
    inserted = 0

    def fail(sk: float, T: Array, q: Array, why: str) -> PlanningError:
        rep = robot.singularity(q, singular_threshold)
        sigma = float(rep.sigma_min)
        where = f"at s = {sk:.4f}"
        pos = np.round(T[:3, 3], 4).tolist()
        if sigma < 2 * singular_threshold:
            rel = "<" if sigma < singular_threshold else "near"
            kind = rep.kind
            return SingularPath(
                f"the Cartesian path passes a singularity {where}: σ_min = "
                f"{sigma:.3g} {rel} singular_threshold = {singular_threshold:g}"
                + (f" ({kind} singularity)" if kind else "")
                + f"; on_singularity='slow' cannot follow it: {why}, tool position "
                f"{pos}; use on_singularity='damp', or re-plan around it",
                argument="target",
                s=sk,
                pose=T.copy(),
                sigma_min=sigma,
                threshold=singular_threshold,
                kind=kind,
            )
        return PlanningError(
            f"target: the Cartesian path cannot be followed {where} (tool position "
            f"{pos}): {why}",
            argument="target",
            s=sk,
            pose=T.copy(),
        )

    def limit_reason(x: Array) -> str:
        j = int(np.flatnonzero((x < lo) | (x > hi))[0])
        return (
            f"the continuous IK branch leaves robot.qlim (joint {j} would reach "
            f"{x[j]:.4g}, limits [{lo[j]:.4g}, {hi[j]:.4g}])"
        )

    for s_target in np.asarray(s, dtype=float)[1:]:
        pending = [float(s_target)]
        while pending:
            sk = pending[-1]
            T = poses_fn(np.array([sk]))[0]
            q_prev = qs[-1]
            if len(qs) >= 2 and ss[-1] > ss[-2]:
                guess = q_prev + (q_prev - qs[-2]) * (sk - ss[-1]) / (ss[-1] - ss[-2])
            else:
                guess = q_prev
            q, why = _continuous_candidate(
                robot,
                T,
                q_prev,
                guess,
                tol_pos,
                tol_rot,
                singular_threshold,
                max_joint_step,
            )
            jump = math.inf if q is None else float(np.abs(q - q_prev).max())
            if jump <= max_joint_step:
                if ((q < lo) | (q > hi)).any():
                    raise fail(sk, T, q, limit_reason(q))
                qs.append(q)
                ss.append(sk)
                Ts.append(T)
                pending.pop()
                continue
            ds = sk - ss[-1]
            if 0.5 * ds < min_ds:
                if q is None:
                    reason = why or "IK found no solution"
                else:
                    reason = (
                        f"joint jump {jump:.3g} rad does not shrink under bisection "
                        f"(down to Δs = {ds:.2g}): an IK branch flip or a "
                        "discontinuous branch"
                    )
                    if len(qs) >= 2 and ss[-1] > ss[-2]:
                        if ((guess < lo) | (guess > hi)).any():
                            reason += "; " + limit_reason(guess)
                raise fail(sk, T, q_prev if q is None else q, reason)
            pending.append(ss[-1] + 0.5 * ds)
            inserted += 1
    Q = np.array(qs)
    P = np.array(Ts)
    sig = np.array([robot.singularity(x, singular_threshold).sigma_min for x in Q])
    perr = np.empty(Q.shape[0])
    rerr = np.empty(Q.shape[0])
    for k, (x, T) in enumerate(zip(Q, P, strict=True)):
        e = _pose_error(robot.fk(x), T)
        perr[k], rerr[k] = np.linalg.norm(e[:3]), np.linalg.norm(e[3:])
    return (
        CartesianSamples(
            s=np.array(ss),
            poses=P,
            q=Q,
            sigma_min=sig,
            pos_error=perr,
            rot_error=rerr,
            deviation=0.0,
            singular=sig < singular_threshold,
        ),
        inserted,
    )


def _rotvec(R: Array) -> Array:
    """Rotation vectors of (m, 3, 3) rotation matrices [rad]."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_rotvec()


def _rot_angle(R: Array) -> Array:
    """Rotation angles of (m, 3, 3) rotation matrices [rad] (accurate near 0)."""
    from scipy.spatial.transform import Rotation

    return np.linalg.norm(Rotation.from_matrix(R).as_rotvec(), axis=1)


def _golden_min(f: Any, a: Array, b: Array, iters: int) -> Array:
    """Vectorised golden-section minimisation of ``f`` (elementwise) on [a, b]."""
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    a, b = a.copy(), b.copy()
    c = b - g * (b - a)
    d = a + g * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(iters):
        left = fc < fd
        # left: [a, d] keeps c as its upper probe; right: [c, b] keeps d as lower
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        keep = np.where(left, c, d)
        fkeep = np.where(left, fc, fd)
        new = np.where(left, b - g * (b - a), a + g * (b - a))
        fnew = f(new)
        c = np.where(left, new, keep)
        fc = np.where(left, fnew, fkeep)
        d = np.where(left, keep, new)
        fd = np.where(left, fkeep, fnew)
    return 0.5 * (a + b)


def spline_deviation(
    robot: Any,
    path: JointPath,
    s_knots: Array,
    poses_fn: Any,
    *,
    per_piece: int = 12,
) -> tuple[Array, Array, float, float]:
    """Measure how far the tool on a joint spline leaves the geometric path.

    The spline ``q(u)`` is evaluated at the knots and ``per_piece`` interior
    points of every piece. For each point the tool position ``p = fk(q)[:3, 3]``
    is compared with the nearest point of the path among the parameters of the
    piece and its two neighbours (golden-section search of ``‖p(s) − p‖``; the
    restriction can only overestimate the distance), and the tool orientation
    with the path orientation at that nearest ``s``. The worst points are then
    refined by a local golden-section maximisation in ``u``.

    Args:
        robot: the robot.
        path: the joint spline (``path.knots[i]`` carries sample ``s_knots[i]``).
        s_knots: (K,) path parameters of the spline's knots.
        poses_fn: ``s`` → (m, 4, 4) path poses.
        per_piece: interior evaluation points per piece.

    Returns:
        ``(pos, rot, max_pos, max_rot)``: per-piece largest position [m] and
        rotation [rad] deviation, and the overall largest ones.
    """
    K = path.knots.size
    frac = np.arange(1, per_piece + 1) / (per_piece + 1)
    piece = np.repeat(np.arange(K - 1), per_piece)
    u = path.knots[piece] + np.tile(frac, K - 1) * np.diff(path.knots)[piece]
    u = np.concatenate([path.knots, u])
    piece = np.concatenate([np.minimum(np.arange(K), K - 2), piece])

    def measure(u: Array, piece: Array) -> tuple[Array, Array]:
        q, _, _ = path.evaluate(u)
        F = np.array([robot.fk(x) for x in q])
        p = F[:, :3, 3]
        Rt = np.transpose(F[:, :3, :3], (0, 2, 1))
        lo_s = s_knots[np.maximum(piece - 1, 0)]
        hi_s = s_knots[np.minimum(piece + 2, K - 1)]
        k0 = np.minimum(piece, K - 2)
        w = (u - path.knots[k0]) / (path.knots[k0 + 1] - path.knots[k0])
        sv = s_knots[k0] + np.clip(w, 0.0, 1.0) * (s_knots[k0 + 1] - s_knots[k0])

        def resid(sv: Array) -> Array:
            # the nearest point by position; the orientation (weighted by a tiny
            # 1e-6 m/rad) only decides where the path does not move the position
            Td = poses_fn(sv)
            r = np.empty((sv.size, 6))
            r[:, :3] = Td[:, :3, 3] - p
            r[:, 3:] = 1e-6 * _rotvec(np.einsum("mij,mjk->mik", Td[:, :3, :3], Rt))
            return r

        # Gauss–Newton on ‖r(s)‖² inside the window (exact in one step on a line)
        r = resid(sv)
        for _ in range(4):
            hs = 1e-8 * np.where(sv + 1e-8 <= 1.0, 1.0, -1.0)
            Jr = (resid(sv + hs) - r) / hs[:, None]
            jj = np.einsum("mi,mi->m", Jr, Jr)
            step = -np.einsum("mi,mi->m", Jr, r) / np.maximum(jj, 1e-300)
            sv = np.clip(sv + np.where(jj > 0, step, 0.0), lo_s, hi_s)
            r = resid(sv)
        # also the ends of the window (the minimum may sit on one)
        cand = np.stack([sv, lo_s, hi_s])
        rr = np.stack([r, resid(lo_s), resid(hi_s)])
        k = np.einsum("cmi,cmi->cm", rr, rr).argmin(axis=0)
        idx = np.arange(u.size)
        s_star = cand[k, idx]
        Rd = poses_fn(s_star)[:, :3, :3]
        rot = _rot_angle(np.einsum("mij,mkj->mik", F[:, :3, :3], Rd))
        return np.linalg.norm(rr[k, idx, :3], axis=1), rot

    pos, rot = measure(u, piece)
    # local refinement: maximise each measure around its worst few points
    h = np.diff(path.knots)[piece] / (per_piece + 1)
    top = np.concatenate([np.argsort(pos)[-6:], np.argsort(rot)[-6:]])
    which = np.repeat([0, 1], 6)
    pc = piece[top]
    idx = np.arange(top.size)

    def neg(uu: Array) -> Array:
        pp, rr = measure(uu, pc)
        return -np.stack([pp, rr])[which, idx]

    uu = _golden_min(
        neg,
        np.maximum(u[top] - h[top], 0.0),
        np.minimum(u[top] + h[top], path.length),
        30,
    )
    pp, rr = measure(uu, pc)
    piece = np.concatenate([piece, pc])
    pos = np.concatenate([pos, pp])
    rot = np.concatenate([rot, rr])
    pos_piece = np.zeros(K - 1)
    rot_piece = np.zeros(K - 1)
    np.maximum.at(pos_piece, piece, pos)
    np.maximum.at(rot_piece, piece, rot)
    return pos_piece, rot_piece, float(pos.max()), float(rot.max())


_MODES = ("raise", "slow", "damp")
_IK_TOL = 1e-6  # default IK tolerance of the samples [m, rad]


def _cartesian(
    robot: Any,
    q_start: Any,
    poses_fn: Any,
    length: float,
    limits: Any,
    *,
    on_singularity: str,
    singular_threshold: float,
    step: float,
    max_deviation: float,
    n_grid: int | None,
    label: str,
    path_tol: float = 1e-5,
) -> Any:
    from robots.validation import as_scalar, as_vector

    from .checks import check_within_qlim
    from .limits import resolve
    from .topp import path_trajectory, topp
    from .trajectory import SigmaProfile

    n = robot.n
    q0 = as_vector(q_start, n, "q_start")
    check_within_qlim(q0, robot, "q_start")
    if on_singularity not in _MODES:
        raise InvalidArgument(
            f"on_singularity must be one of {list(_MODES)}, got {on_singularity!r}",
            argument="on_singularity",
        )
    singular_threshold = as_scalar(
        singular_threshold, "singular_threshold", nonnegative=True
    )
    step = as_scalar(step, "step", positive=True)
    max_deviation = as_scalar(max_deviation, "max_deviation", positive=True)
    lim = resolve(limits, robot)
    m = max(int(math.ceil(length / step)), 4) + 1
    s = np.linspace(0.0, 1.0, m)
    slow = on_singularity == "slow"
    n_inserted = 0
    for _ in range(8):
        if slow:
            samples, n_bis = solve_continuous(
                robot, q0, poses_fn, s, singular_threshold=singular_threshold
            )
            n_inserted += n_bis
        else:
            samples = solve_cartesian(
                robot,
                q0,
                poses_fn(s),
                s,
                on_singularity=on_singularity,
                singular_threshold=singular_threshold,
                max_deviation=max_deviation,
            )
        # the joint spline between samples must keep the tool on the path too:
        # measure the tool's distance from the path (and from the path's
        # orientation at the nearest s) densely on the spline, and where a piece
        # leaves the path by more than path_tol beyond the deviation already
        # accepted at its ends, add a sample in it and solve again
        path = sample_path(samples.q)
        kk = path.waypoint_index
        sk = samples.s[kk]
        pos_dev, rot_dev, max_pos, max_rot = spline_deviation(robot, path, sk, poses_fn)
        pe, re = samples.pos_error[kk], samples.rot_error[kk]
        bad = (pos_dev > path_tol + np.maximum(pe[:-1], pe[1:])) | (
            rot_dev > path_tol + np.maximum(re[:-1], re[1:])
        )
        if on_singularity == "damp":
            # refine only between exact samples: where damped samples sit,
            # more of them concentrate the catch-up of the exact branch (the
            # wrist joints the damping held back) into a shorter piece, which
            # makes the excursion larger, not smaller; there the excursion is
            # measured and reported as the deviation instead
            exact = (pe <= 10 * _IK_TOL) & (re <= 10 * _IK_TOL)
            bad &= exact[:-1] & exact[1:]
        if not bad.any():
            break
        s = np.union1d(samples.s, 0.5 * (sk[:-1] + sk[1:])[bad])
    deviation = 0.0
    if on_singularity == "damp":
        # the deviation of the final trajectory, measured on the spline itself
        deviation = max(float(samples.deviation), max_pos, max_rot)
        if deviation > max_deviation:
            from .errors import SingularPath

            kb = int(np.argmax(np.maximum(pos_dev, rot_dev)))
            s_bad = float(sk[kb])
            q_bad = samples.q[kk[kb]]
            raise SingularPath(
                f"target: on_singularity='damp' cannot keep the tool within "
                f"max_deviation = {max_deviation:g} near s = {s_bad:.4f}: the "
                f"trajectory leaves the path by {deviation:.3g}",
                argument="target",
                s=s_bad,
                pose=poses_fn(np.array([s_bad]))[0],
                sigma_min=float(robot.singularity(q_bad, singular_threshold).sigma_min),
                threshold=singular_threshold,
                kind=robot.singularity(q_bad, singular_threshold).kind,
            )
    keep = path.waypoint_index
    grid = n_grid if n_grid is not None else max(400, 3 * keep.size)
    use_tau = bool(np.isfinite(lim.torque).any())
    res = topp(path, lim, robot=robot if use_tau else None, n_grid=grid)
    traj = path_trajectory(path, res, label=label)
    t_knots = traj.waypoint_times
    traj.sigma = SigmaProfile(t_knots, samples.s[keep], samples.sigma_min[keep])
    sig_k = samples.sigma_min[keep]
    below = np.flatnonzero(sig_k < singular_threshold)
    region = (
        (float(samples.s[keep][below[0]]), float(samples.s[keep][below[-1]]))
        if below.size
        else None
    )
    traj.metadata.update(
        {
            "cartesian": label,
            "on_singularity": on_singularity,
            "singular_threshold": singular_threshold,
            "min_sigma": float(samples.sigma_min.min()),
            "deviation": float(deviation),
            "path_error": {"position": max_pos, "rotation": max_rot},
            "max_pos_error": float(samples.pos_error.max()),
            "max_rot_error": float(samples.rot_error.max()),
            "n_samples": int(samples.q.shape[0]),
            "singular_region": region,
        }
    )
    if slow:
        traj.metadata["singular_handling"] = {
            "method": "exact continuation of the IK branch (nearest closed-form "
            "or warm-started solution), bisection to joint steps <= 0.05 rad, "
            "C2 joint spline, time-optimal retiming",
            "region": region,
            "min_sigma": float(samples.sigma_min.min()),
            # samples added to the uniform grid of m: by the continuation's
            # bisection (bisected_samples) and by the spline check
            "refined_samples": int(samples.q.shape[0] - m),
            "bisected_samples": int(n_inserted),
        }
    return traj


def lin(
    robot: Any,
    q_start: Any,
    target: Any,
    limits: Any = None,
    *,
    on_singularity: str = "raise",
    singular_threshold: float = 0.01,
    step: float = 0.005,
    rot_scale: float = 0.1,
    max_deviation: float = 5e-3,
    n_grid: int | None = None,
    label: str = "lin",
) -> Any:
    r"""Return a time-optimal straight-line tool motion from ``fk(q_start)``.

    The tool position moves on the segment to ``target``'s, the orientation by
    slerp, both with the same parameter s ∈ [0, 1]. The path is sampled every
    ``step`` (of ``‖Δp‖ + rot_scale·Δθ``), solved by warm-started IK with σ_min
    watched and branch flips rejected (:func:`solve_cartesian`), interpolated by a
    C² joint spline through the samples and time-parameterised like
    :func:`planner.through` (joint velocity/acceleration/torque limits).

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
        singular_threshold: σ_min threshold (units of the task Jacobian).
        step: Cartesian sampling step [m].
        rot_scale: metres per radian of rotation in the step measure [m/rad].
        max_deviation: bound of the ``"damp"`` deviation [m and rad].
        n_grid: TOPP grid intervals (default max(400, 3 × samples)).
        label: segment label.

    Returns:
        The trajectory, with ``sigma`` (σ_min at the samples) and metadata.

    Raises:
        InvalidArgument: bad shapes, a non-rigid target, an unknown mode.
        SingularPath: see above.
        PlanningError: IK cannot follow the line (unreachable, branch flip).
    """
    from robots.validation import as_scalar, as_transform, as_vector

    T1 = as_transform(target, "target")
    q0 = as_vector(q_start, robot.n, "q_start")
    rot_scale = as_scalar(rot_scale, "rot_scale", nonnegative=True)
    T0 = robot.fk(q0)
    ang = float(np.linalg.norm(_rotvec_from_matrix(T1[:3, :3] @ T0[:3, :3].T)))
    length = float(np.linalg.norm(T1[:3, 3] - T0[:3, 3])) + rot_scale * ang
    if length < 1e-9:
        raise InvalidArgument(
            "target must differ from the start pose fk(q_start)", argument="target"
        )
    return _cartesian(
        robot,
        q0,
        _line_fn(T0, T1),
        length,
        limits,
        on_singularity=on_singularity,
        singular_threshold=singular_threshold,
        step=step,
        max_deviation=max_deviation,
        n_grid=n_grid,
        label=label,
    )


def circ(
    robot: Any,
    q_start: Any,
    via: Any,
    target: Any,
    limits: Any = None,
    *,
    on_singularity: str = "raise",
    singular_threshold: float = 0.01,
    step: float = 0.005,
    rot_scale: float = 0.1,
    max_deviation: float = 5e-3,
    n_grid: int | None = None,
    label: str = "circ",
) -> Any:
    r"""Return a time-optimal circular-arc tool motion through ``via`` to ``target``.

    The tool position follows the circle through ``fk(q_start)``, ``via`` and
    ``target`` (positions), from the start through the via point to the target;
    the orientation is slerped from the start to ``target`` (the via pose's
    orientation is not imposed). Sampling, singularity handling and timing are
    as in :func:`lin`.

    Args:
        robot: the robot.
        q_start: (n,) start configuration.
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

    Returns:
        The trajectory (see :func:`lin`).

    Raises:
        InvalidArgument: bad input, or start, via and target collinear.
        SingularPath: near a singularity with ``"raise"``.
        PlanningError: IK cannot follow the arc.
    """
    from robots.validation import as_scalar, as_transform, as_vector

    Tv = as_transform(via, "via")
    T1 = as_transform(target, "target")
    q0 = as_vector(q_start, robot.n, "q_start")
    rot_scale = as_scalar(rot_scale, "rot_scale", nonnegative=True)
    T0 = robot.fk(q0)
    _, r, _, angs = arc_geometry(T0[:3, 3], Tv[:3, 3], T1[:3, 3])
    ang = float(np.linalg.norm(_rotvec_from_matrix(T1[:3, :3] @ T0[:3, :3].T)))
    length = r * float(angs[1]) + rot_scale * ang
    return _cartesian(
        robot,
        q0,
        _arc_fn(T0, Tv, T1),
        length,
        limits,
        on_singularity=on_singularity,
        singular_threshold=singular_threshold,
        step=step,
        max_deviation=max_deviation,
        n_grid=n_grid,
        label=label,
    )
