r"""One damped Newton (Levenberg–Marquardt) attempt of :func:`planner.ik`.

From a start ``q`` the attempt iterates ``q ← clip(q + Δq)`` with ``Δq`` the
damping policy's step (:mod:`planner.ik.damping`) on the task error and
Jacobian of :class:`planner.ik.problem.Problem`, until the error is within the
tolerances or one of the stall rules ends it. The rules, the same for every
policy and every task:

* **Step cap**: a step longer than ``max_step`` (∞-norm) is scaled down to it.
* **Gauss–Newton near convergence**: once ``‖e‖² < GN_E`` a square Jacobian with
  no clipped joints takes the undamped step ``J⁻¹ e`` (the damping is negligible
  there), unless it is not finite or longer than ``max_step``.
* **Active set**: a limited joint at a bound that the step pushes outward is
  frozen (its Jacobian column zeroed) and the step re-solved on the free joints
  (up to three passes), so the attempt slides along the limits.
* **Stall**: ``STALL_N`` steps in a row that cut ``‖e‖²`` by less than
  ``1 − STALL_RATIO`` end the attempt (a local minimum; a restart is cheaper) —
  except, at most twice:

  - *gap jump* (at the first stall): a stall with a near-full-turn joint (range > 2π −
    ``JUMP_GAP``) pinned at a bound has most often been pulled there by the
    rotation error going the short way round, through the gap between the
    bounds; the highest such joint jumps to its other bound;
  - *bounce* (at the next stall, or the first one without a jump): a stall
    with limited joints pinned at their bounds is most often a local minimum
    that the limits made; each pinned joint moves ``BOUNCE`` of its range away
    from its bound, the rest of the iterate (which usually has the right
    aspect) is kept.

  Each counts as an iteration and the attempt goes on. Neither happens from a
  *local* start (initial ``‖e‖² ≤ LOCAL_E``): a caller whose guess is that near
  the target (a warm start, e.g. the previous sample of a Cartesian line) wants
  the solution on its side of every bound, and a jump or bounce moves a joint
  by radians where the error warrants millimetres; such an attempt stops at the
  stall (the solver tries its other starts).
* **Probe**: an attempt whose initial ``‖e‖²`` exceeds ``probe`` ends at once
  with 0 iterations (the solver tries such a start later, if at all).
* **Budget**: ``max_iter`` iterations, and the deadline checked every 8.

:func:`run_attempt` is the plain reference; :mod:`planner.ik.kernel` runs the
same iteration faster for the default case (six rows, ``"error"`` damping), and
a test checks that both give the same iterates.
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .damping import DampingPolicy
from .problem import Joints, Problem

Array = NDArray[np.float64]

GN_E = 1e-4
STALL_RATIO = 0.95
STALL_N = 3
#: initial ‖e‖² [m², rad²] up to which a start is local (≈ 0.1 m or 0.1 rad
#: away): its attempt never takes the gap jump
LOCAL_E = 0.01
#: fraction of its range a pinned joint moves away from its bound in a bounce
BOUNCE = 0.4


class Settings(NamedTuple):
    """The validated per-call numbers of an attempt (immutable).

    Attributes:
        max_iter: iteration cap (≥ 1).
        tol_pos: position tolerance [m].
        tol_rot: rotation tolerance [rad].
        tp2: squared position tolerance [m²].
        tr2: squared rotation tolerance [rad²].
        max_step: cap of one joint step (∞-norm) [rad or m].
        deadline: ``time.perf_counter()`` value at which to stop.
    """

    max_iter: int
    tol_pos: float
    tol_rot: float
    tp2: float
    tr2: float
    max_step: float
    deadline: float


class AttemptResult(NamedTuple):
    """Outcome of one attempt (immutable).

    A NamedTuple rather than a frozen dataclass: one is built per attempt, at a
    third of the cost.

    Attributes:
        q: (n,) last iterate, inside the clip bounds (wrapped joints may be out
            of their range: the caller projects).
        iterations: steps taken (a gap jump counts as one).
        pos_error: position error of the last evaluation [m] (``‖t‖`` when
            converged; the error row norm otherwise).
        rot_error: rotation error of the last evaluation [rad].
        converged: within both tolerances at ``q``.
        jacobians: the task Jacobians whose smallest σ_min is the attempt's: at
            the start and (after steps, if converged) at the end; empty for a
            rejected probe.
        at: a configuration whose Jacobian's σ_min also counts, not computed
            yet (the FK-only check of a closed-form start), or None.
    """

    q: Array
    iterations: int
    pos_error: float
    rot_error: float
    converged: bool
    jacobians: tuple[Array, ...]
    at: Array | None = None

    @property
    def rejected(self) -> bool:
        """True for a probe rejected on its first error (not an attempt)."""
        return not self.jacobians and self.at is None


class Stall:
    """The stall rule of one attempt (module docstring), one call per iterate.

    Args:
        jn: the joint data (``jump_j``, ``bounce_j`` and the clip bounds).
        E0: the start's ``‖e‖²``; a local start (``E0 ≤ LOCAL_E``) never jumps
            nor bounces.
    """

    __slots__ = ("prev", "count", "jumped", "bounced", "jump_j", "bounce_j")
    __slots__ += ("lo", "hi")

    def __init__(self, jn: Joints, E0: float) -> None:
        self.prev, self.count = math.inf, 0
        self.jumped = self.bounced = E0 <= LOCAL_E
        self.jump_j, self.bounce_j = jn.jump_j, jn.bounce_j
        self.lo, self.hi = jn.clo_l, jn.chi_l

    def check(self, E: float, q: Array) -> Array | None:
        """Return where the attempt goes on from q, or None to stop.

        q itself means a step from q; another array is the jumped or bounced
        iterate (an iteration without a step).
        """
        if E <= STALL_RATIO * self.prev:
            self.count, self.prev = 0, E
            return q
        self.count += 1
        if self.count < STALL_N:
            self.prev = E
            return q
        if self.bounced:
            return None
        ql, lo, hi = q.tolist(), self.lo, self.hi
        self.count, self.prev = 0, math.inf
        if not self.jumped:
            self.jumped = True
            for j in reversed(self.jump_j):
                if ql[j] <= lo[j] or ql[j] >= hi[j]:
                    q = q.copy()
                    q[j] = hi[j] if ql[j] <= lo[j] else lo[j]
                    return q
        self.bounced = True
        out = None
        for j in self.bounce_j:
            a, b = lo[j], hi[j]
            if ql[j] <= a or ql[j] >= b:
                out = q.copy() if out is None else out
                out[j] = a + BOUNCE * (b - a) if ql[j] <= a else b - BOUNCE * (b - a)
        return out


def clip_pushed(
    nl: list[float], ql: list[float], clip_j: tuple[int, ...], lo: list, hi: list
) -> list[int]:
    """Clip the new iterate ``nl`` in place; return the joints pushed outward.

    A joint is pushed when it is already at the bound (in ``ql``) that the step
    crosses: the active-set rule freezes it.
    """
    push = []
    for j in clip_j:
        x = nl[j]
        if x < lo[j]:
            if ql[j] <= lo[j]:
                push.append(j)
            nl[j] = lo[j]
        elif x > hi[j]:
            if ql[j] >= hi[j]:
                push.append(j)
            nl[j] = hi[j]
    return push


def _sigma_min(J: Array) -> float:
    s = np.linalg.svd(J, compute_uv=False)
    return float(s[-1]) if s.size == min(J.shape) else 0.0


def _gauss_newton(J: Array, e: Array, ms2: float) -> Array | None:
    """The undamped step ``J⁻¹ e`` of a square J, or None (singular or too long)."""
    try:
        dq = np.linalg.solve(J, e)
    except np.linalg.LinAlgError:
        return None
    return dq if float(dq @ dq) <= ms2 else None


def _active_set_step(
    P: Problem,
    q: Array,
    J: Array,
    e: Array,
    E: float,
    policy: DampingPolicy,
    S: Settings,
) -> Array | None:
    """Return the next iterate (the active-set rule), or None for a bad step."""
    jn = P.joints
    lo, hi = jn.clo_l, jn.chi_l
    ms2 = S.max_step * S.max_step
    smin = _sigma_min(J) if policy.needs_sigma else math.nan
    frozen = 0
    nl = q.tolist()
    for _ in range(3):
        dq = policy.step(J, e, E, smin)
        s2 = float(dq @ dq)
        if not s2 <= ms2:
            if not math.isfinite(s2):
                return None
            big = float(np.abs(dq).max())
            if big > S.max_step:
                dq = dq * (S.max_step / big)
        qn = q + dq
        if not jn.clip_j:
            return qn
        nl = qn.tolist()
        push = clip_pushed(nl, q.tolist(), jn.clip_j, lo, hi)
        if not push or frozen + len(push) >= jn.n:
            break
        if not frozen:
            J = J.copy()  # (the caller keeps the Jacobian for σ_min)
        frozen += len(push)
        J[:, push] = 0.0
    return np.array(nl)


def run_attempt(
    P: Problem, q: Array, policy: DampingPolicy, S: Settings, probe: float = math.inf
) -> AttemptResult:
    """Run one attempt from q (the reference implementation; module docstring).

    Args:
        P: the problem (target, rows, model/data, joint data).
        q: (n,) start, inside the clip bounds; not modified.
        policy: the damping policy.
        S: the per-call settings.
        probe: reject the start when its initial ``‖e‖²`` exceeds this.

    Returns:
        :class:`AttemptResult`.
    """
    jn = P.joints
    square = len(P.rows) == jn.n
    it, stall = 0, None
    J0 = None
    while True:
        ev = P.evaluate(q)
        J0 = ev.J if J0 is None else J0
        if ev.pe2 <= S.tp2 and ev.re2 <= S.tr2 and ev.t2 <= S.tp2:
            Js = (J0,) if ev.J is J0 else (J0, ev.J)
            return AttemptResult(q, it, math.sqrt(ev.t2), math.sqrt(ev.re2), True, Js)
        E = ev.pe2 + ev.re2
        if stall is None:
            if E > probe:
                return AttemptResult(
                    q, 0, math.sqrt(ev.pe2), math.sqrt(ev.re2), False, ()
                )
            stall = Stall(jn, E)
        if it >= S.max_iter or (it & 7 == 7 and time.perf_counter() > S.deadline):
            break
        qn = stall.check(E, q)  # (q: step from q; another array: jumped)
        if qn is None:
            break
        if qn is q and square and not jn.clip_j and E < GN_E and it:
            dq = _gauss_newton(ev.J, ev.e, S.max_step * S.max_step)
            qn = q if dq is None else q + dq
        if qn is q:
            qn = _active_set_step(P, q, ev.J, ev.e, E, policy, S)
            if qn is None:
                break
        it += 1
        q = qn
    return AttemptResult(q, it, math.sqrt(ev.pe2), math.sqrt(ev.re2), False, (J0,))
