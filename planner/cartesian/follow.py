r"""Following a sampled tool path with warm-started IK, σ_min watched.

Each sample starts from the previous solution. The joint step to the next
sample is predicted to first order (``Δq ≈ J⁺ e``, J the task Jacobian at the
previous sample, from its SVD); a solution farther than ``jump_factor`` times
that prediction (plus 1 mrad) is an IK branch flip or a ±π wrap and is never
accepted: the step is bisected (up to ``max_bisect`` levels, extra samples are
inserted) and, if that does not help, the path is rejected. Revolute joints are
unwrapped by 2π toward the previous sample.

What happens where σ_min falls below ``singular_threshold`` is a policy object:
:class:`RaisePolicy` raises :class:`~planner.errors.SingularPath`;
:class:`DampPolicy` takes damped least-squares steps there (the IK's
:class:`~planner.ik.AdaptiveDamping` policy: bounded joint motion, a bounded
tool deviation ``≤ max_deviation``);
:class:`SlowPolicy` hands the whole path to the exact continuation
(:func:`planner.cartesian.continuous.solve_continuous`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..ik import AdaptiveDamping, ik
from .continuous import solve_continuous
from .geometry import SampledPath, midpoint
from .samples import (
    CartesianSamples,
    SampleList,
    Unwrap,
    follow_error,
    limit_reason,
    pose_error,
    singular_error,
    task_rows,
)

Array = NDArray[np.float64]


class _Kin:
    """Tool pose, σ_min and the pseudo-inverse factors of the task Jacobian at q."""

    __slots__ = ("T", "U", "S", "Vt", "sigma")

    def __init__(self, robot: Any, q: Array, rows: list[int]) -> None:
        self.T, J = robot.fk_and_jacobian(q)
        self.U, self.S, self.Vt = np.linalg.svd(J[rows], full_matrices=False)
        self.sigma = float(self.S[-1])

    def lstsq(self, e: Array) -> Array:
        """Return ``J⁺ e`` (singular values below 1e-10 · σ_max dropped)."""
        S = self.S
        inv = np.where(S > 1e-10 * S[0], 1.0 / np.where(S > 0, S, 1.0), 0.0)
        return self.Vt.T @ ((self.U.T @ e) * inv)


class _Follower:
    """State of one following run: accepted samples and the last sample's kinematics."""

    def __init__(
        self,
        robot: Any,
        q_start: Array,
        T0: Array,
        s0: float,
        policy: Any,
        threshold: float,
        tol: tuple[float, float],
        jump_factor: float,
        max_bisect: int,
    ) -> None:
        self.robot = robot
        self.rows = task_rows(robot)
        self.policy = policy
        self.threshold = threshold
        self.tol = tol
        self.jump_factor = jump_factor
        self.max_bisect = max_bisect
        self.unwrap = Unwrap(robot)
        self.lo, self.hi = self.unwrap.lo, self.unwrap.hi
        self.kin = _Kin(robot, q_start, self.rows)
        self.out = SampleList(q_start, s0, T0, self.kin.sigma)
        self.deviation = 0.0

    def solve(self, T: Array, start: Array) -> Any:
        return ik(
            self.robot,
            T,
            start,
            tol_pos=self.tol[0],
            tol_rot=self.tol[1],
            restarts=0,
            analytic_seed=False,
            singular_threshold=self.threshold,
        )

    def candidate(self, T: Array, sk: float, pred: float) -> tuple[Any, Array, float]:
        """IK from the last sample; from the branch's extrapolation if that jumps."""
        q_prev = self.out.qs[-1]
        res = self.solve(T, q_prev)
        q = self.unwrap(res.q, q_prev)
        jump = float(np.abs(q - q_prev).max())
        ext = self.out.extrapolate(sk)
        if jump > self.jump_factor * pred + 1e-3 and ext is not None:
            # the continuation of the current branch (helps right past a
            # singularity)
            res2 = self.solve(T, np.clip(ext, self.lo, self.hi))
            q2 = self.unwrap(res2.q, q_prev)
            jump2 = float(np.abs(q2 - q_prev).max())
            if res2.success and jump2 < jump:
                res, q, jump = res2, q2, jump2
        return res, q, jump

    def accept(self, q: Array, kin: _Kin, sk: float, T: Array, pe: float, re: float):
        self.out.append(q, sk, T, kin.sigma, pe, re)
        self.kin = kin

    def accept_damped(self, T: Array, sk: float, sigma: float, max_dev: float) -> None:
        """Append a damped step toward T; raise if it deviates by > max_dev."""
        q = damped_step(self.robot, self.out.qs[-1], T, self.rows, self.threshold)
        kin = _Kin(self.robot, q, self.rows)
        err = pose_error(kin.T, T)
        pe, re = float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:]))
        if max(pe, re) > max_dev:
            raise singular_error(self.robot, sk, T, q, self.threshold, sigma=sigma)
        self.deviation = max(self.deviation, pe, re)
        self.accept(q, kin, sk, T, pe, re)

    def step(self, T: Array, sk: float, depth: int) -> None:
        """Solve the sample (T, sk): accept, bisect, hand to the policy or raise."""
        pred = float(np.abs(self.kin.lstsq(pose_error(self.kin.T, T)[self.rows])).max())
        res, q, jump = self.candidate(T, sk, pred)
        kin = _Kin(self.robot, q, self.rows)
        sigma = kin.sigma
        # a continuous motion shrinks with the step; a branch flip does not: after
        # a few bisections a small step is accepted even where the first-order
        # prediction is poor (near singularities)
        ok = res.success and (
            jump <= self.jump_factor * pred + 1e-3 or (depth >= 3 and jump <= 0.02)
        )
        if sigma < self.threshold and self.policy.singular(self, T, sk, q, sigma):
            return
        if not ok and depth < self.max_bisect:
            # bisect: an intermediate pose, then this one
            sm = 0.5 * (self.out.ss[-1] + sk)
            self.step(midpoint(self.out.Ts[-1], T), sm, depth + 1)
            self.step(T, sk, depth + 1)
            return
        if not ok:
            if sigma < 2 * self.threshold and self.policy.unfollowable(
                self, T, sk, sigma
            ):
                return
            raise self.failure(res, T, sk, q, sigma, jump, pred)
        self.accept(q, kin, sk, T, res.pos_error, res.rot_error)

    def failure(
        self,
        res: Any,
        T: Array,
        sk: float,
        q: Array,
        sigma: float,
        jump: float,
        pred: float,
    ) -> Exception:
        """The error of a sample that bisection could not make continuous."""
        why = (
            res.message
            if not res.success
            else (
                f"joint jump {jump:.3g} rad where {pred:.3g} was predicted "
                "(IK branch flip or wrap)"
            )
        )
        if sigma < 2 * self.threshold or res.sigma_min < self.threshold:
            # where the continuation of the current branch would go; the σ_min
            # reported is the failing sample's (not the solver's smallest iterate)
            ext = self.out.extrapolate(sk)
            if ext is not None and ((ext < self.lo) | (ext > self.hi)).any():
                why += "; " + limit_reason(ext, self.lo, self.hi)
            return singular_error(self.robot, sk, T, q, self.threshold, why, sigma)
        return follow_error(sk, T, why)


class RaisePolicy:
    """``on_singularity="raise"``: a sample with σ_min < threshold is an error."""

    def singular(
        self, f: _Follower, T: Array, sk: float, q: Array, sigma: float
    ) -> bool:
        """Handle a singular sample (raise :class:`~planner.errors.SingularPath`)."""
        raise singular_error(f.robot, sk, T, q, f.threshold, sigma=sigma)

    def unfollowable(self, f: _Follower, T: Array, sk: float, sigma: float) -> bool:
        """Handle a near-singular sample bisection could not fix (not handled)."""
        return False


class DampPolicy:
    """``on_singularity="damp"``: damped steps, tool deviation ≤ ``max_deviation``.

    Args:
        max_deviation: largest tool position [m] and rotation [rad] error of a
            damped sample.
    """

    def __init__(self, max_deviation: float) -> None:
        self.max_deviation = max_deviation

    def singular(
        self, f: _Follower, T: Array, sk: float, q: Array, sigma: float
    ) -> bool:
        """Take a damped step instead of the exact solution."""
        f.accept_damped(T, sk, sigma, self.max_deviation)
        return True

    def unfollowable(self, f: _Follower, T: Array, sk: float, sigma: float) -> bool:
        """Take a damped step where the exact branch cannot be followed."""
        f.accept_damped(T, sk, sigma, self.max_deviation)
        return True


class SlowPolicy:
    """``on_singularity="slow"``: exact continuation of the branch (no deviation)."""


def make_policy(on_singularity: str, max_deviation: float) -> Any:
    """Return the policy object of a mode (checked by the caller)."""
    if on_singularity == "damp":
        return DampPolicy(max_deviation)
    if on_singularity == "slow":
        return SlowPolicy()
    return RaisePolicy()


def damped_step(
    robot: Any, q: Array, T: Array, rows: list[int], threshold: float, iters: int = 5
) -> Array:
    """Return ``q`` after a few damped least-squares steps toward pose T.

    The steps are the IK's σ_min-adaptive policy
    (:class:`~planner.ik.AdaptiveDamping` with onset and maximum ``threshold``
    and λ² floor 1e-9: ``λ² = threshold² (1 − (σ/threshold)²) + 1e-9``); joints
    are clipped to ``robot.qlim``.
    """
    policy = AdaptiveDamping(onset=threshold, lam_max=threshold, floor=1e-9)
    q = q.copy()
    ql = robot.qlim
    for _ in range(iters):
        Tc, J = robot.fk_and_jacobian(q)
        Jt = J[rows]
        e = pose_error(Tc, T)[rows]
        smin = float(np.linalg.svd(Jt, compute_uv=False)[-1])
        q = np.clip(q + policy.step(Jt, e, float(e @ e), smin), ql[:, 0], ql[:, 1])
    return q


def solve_cartesian(
    robot: Any,
    q_start: Array,
    poses: Array,
    s: Array,
    *,
    singular_threshold: float,
    on_singularity: str = "raise",
    max_deviation: float = 1e-3,
    tol_pos: float = 1e-6,
    tol_rot: float = 1e-6,
    jump_factor: float = 4.0,
    max_bisect: int = 6,
) -> CartesianSamples:
    """Solve warm-started IK at every pose of a finely sampled Cartesian path.

    See the module docstring; ``"slow"`` is delegated to
    :func:`~planner.cartesian.continuous.solve_continuous` (poses between the
    given ones interpolated by line and slerp). Inputs are checked by the caller.

    Args:
        robot: the robot.
        q_start: (n,) start configuration; ``fk(q_start)`` must equal ``poses[0]``.
        poses: (m, 4, 4) tool poses along the path.
        s: (m,) path parameter of the poses in [0, 1].
        singular_threshold: σ_min of the task Jacobian below which a sample is
            singular.
        on_singularity: ``"raise"``, ``"slow"`` or ``"damp"`` (see
            :func:`planner.lin`).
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
    policy = make_policy(on_singularity, max_deviation)
    s = np.asarray(s, dtype=float)
    if isinstance(policy, SlowPolicy):
        return solve_continuous(
            robot,
            q_start,
            SampledPath(poses, s),
            s,
            singular_threshold=singular_threshold,
            tol_pos=tol_pos,
            tol_rot=tol_rot,
        )[0]
    f = _Follower(
        robot,
        q_start,
        poses[0],
        float(s[0]),
        policy,
        singular_threshold,
        (tol_pos, tol_rot),
        jump_factor,
        max_bisect,
    )
    for k in range(1, s.size):
        f.step(poses[k], float(s[k]), 0)
    return f.out.build(singular_threshold, f.deviation)
