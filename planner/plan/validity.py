r"""State and motion validity for planning: scene collisions plus a σ_min clearance.

A configuration is *valid* for a leg of a plan when it is inside the joint
limits, collision-free in the scene and its tool-Jacobian σ_min is at least the
clearance. A leg whose motions all keep σ_min ≥ clearance > 0 stays in the
aspect of its start (:mod:`planner.plan.aspects`): no factor of det J can change
sign without det J, hence σ_min, passing through zero.

A straight joint segment is valid when the scene's certified
``check_motion`` says it is collision-free and σ_min stays ≥ the clearance all
along it, which is certified the same way, by a Lipschitz bound:

.. math::
    |\sigma_{min}(J(q')) - \sigma_{min}(J(q))| \le \|J(q') - J(q)\|_2
    \le \sum_i L_i |q'_i - q_i|

(Weyl's inequality, then the path integral of ``∂J/∂q_i``). Turning joint i by
δ rotates the columns ``j ≥ i`` of J rigidly (each changes by at most
``|δ| √(ρ_j² + 1)``) and moves the tool point of the columns ``j < i`` by at most
``|δ| ρ_i``, where ``ρ_j`` bounds the distance of the tool point from axis j
(the sum of the fixed distances between consecutive joint frames beyond j), so
``L_i = √(ρ_i² + Σ_{j>i} (ρ_j² + 1) + i ρ_i²)`` (i counted from 0; column i's
own axis does not turn). The first joint turns (or shifts) the whole arm and
its tool point rigidly, ``J' = diag(R, R) J``, which leaves the singular values
unchanged: ``L_0 = 0``. A prismatic joint
translates the distal axes and the tool point together (their columns do not
change) and moves the tool point of the ``j < i`` columns by ``|δ|``:
``L_i = √i``; its stroke (``qlim``) adds to the distances ρ. The walk
along a segment steps by ``(σ(q) − clearance) / Σ L_i |u_i|`` and fails where
the margin falls below ``MIN_MARGIN``.

**Second order** (serial arms of revolute joints, the tool on the last body;
:func:`jacobian_curvature`). Along ``q(t) = q_a + t u`` Taylor's theorem with
the integral remainder and Weyl's inequality give, from any sample ``t_0``,

.. math::
    \sigma(t_0 + s) \ge \sigma(t_0) - s \|\dot J(t_0)\|_2
    - \tfrac{1}{2} s^2 \, |u|^\top K |u|,
    \qquad \Big\|\frac{\partial^2 J}{\partial q_a \partial q_b}\Big\|_2 \le K_{ab},

with the exact rate ``J̇(t_0) = Σ_i u_i ∂J/∂q_i`` (pinocchio's Jacobian time
variation) and the curvature bound K derived from the columns
``[ω_j × (p − c_j); ω_j]``: joint ``a < j`` turns column j rigidly (its
derivative is ``ω_a ×`` the column), a joint ``a ≥ j`` moves only the tool
point (derivative ``[ω_j × v_a; 0]``, ``v_a = ω_a × (p − c_a)``, ``‖v_a‖ ≤ ρ_a``);
differentiating once more, every term is a cross product of unit axes and at
most one ``v``, so

.. math::
    \|\partial_b \partial_a \text{col}_j\| \le
    \begin{cases}
    ([b<a] + [b<j]) \rho_j + [b \ge j] \rho_b \text{ (linear)},\;
    [b<a] + [b<j] \text{ (angular)} & a < j \\
    [b<j] \rho_a + [b<a] \rho_a + [b \ge a] \rho_b \text{ (linear)},\; 0
    & a \ge j
    \end{cases}

(the Frobenius norm over the columns bounds the spectral norm; K is the
smaller of the bounds for ``(a, b)`` and ``(b, a)``, the same derivative).
The first joint's part of u is dropped: it turns J rigidly. The walk steps by
the root ``s`` of that quadratic at the margin (at least the first-order
step), about three times fewer samples on the UR5.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg import lapack

Array = NDArray[np.float64]

#: σ_min margin below which the certified σ walk declares a segment invalid
#: (rather than taking ever smaller steps toward the clearance).
MIN_MARGIN = 1e-4
#: Scale of the σ Lipschitz bound in the search's motion checks. On 300 random
#: UR5 segments the largest |dσ/dt| seen was 0.27 of the bound (median 0.03).
SEARCH_RATE_FACTOR = 0.35

#: Joint step [rad] of the sampled collision pre-check of a motion (rejection
#: only: a segment is accepted by the certified check alone).
PRECHECK_STEP = 0.05

_dsyev = lapack.dsyev
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@functools.lru_cache(maxsize=512)
def _bisection_samples(m: int) -> Array:
    """:func:`_bisection_order` as a read-only (k, 1) column (cached per m)."""
    u = np.array(_bisection_order(m))[:, None]
    u.setflags(write=False)
    return u


def _bisection_order(m: int) -> list[float]:
    """Interior parameters k/m (0 < k < m) ordered coarse to fine (midpoint first)."""
    out: list[float] = []
    seen = {0, m}
    step = m
    while step > 1:
        step = max(step // 2, 1)
        for k in range(step, m, step):
            if k not in seen:
                seen.add(k)
                out.append(k / m)
    return out


def _tool_reach(robot: Any) -> Array:
    """ρ (n,): a bound on the tool point's distance from each joint's axis [m].

    The sum of the (constant) distances between consecutive joint origins from
    joint i on, and the tool point; a prismatic joint's stroke adds to it.
    """
    n = robot.n
    model = robot.model
    data = model.createData()
    q0 = np.asarray(robot.default_q, dtype=float)
    pin.forwardKinematics(model, data, q0)
    pin.updateFramePlacements(model, data)
    # consecutive joint origins and the tool point: rigid, q-independent gaps
    ids = list(range(1, model.njoints))
    pts = [data.oMi[i].translation.copy() for i in ids]
    pts.append(data.oMf[robot.tool_frame_id].translation.copy())
    gaps = [float(np.linalg.norm(pts[k + 1] - pts[k])) for k in range(len(ids))]
    lim = np.abs(robot.qlim)
    for k, kind in enumerate(robot.joint_types):
        if kind != "revolute":
            gaps[k] += float(np.max(np.where(np.isfinite(lim[k]), lim[k], 1.0)))
    return np.array([sum(gaps[j:]) for j in range(n)])


def jacobian_lipschitz(robot: Any) -> Array:
    """Return ``L`` (n,): ``‖J(q') − J(q)‖₂ ≤ Σ L_i |q'_i − q_i|`` for every q.

    Args:
        robot: a :class:`robots.Robot`.

    Returns:
        (n,) bounds [m/rad, 1/rad mixed like J's entries].
    """
    n = robot.n
    rho = _tool_reach(robot)
    L = np.empty(n)
    for i in range(n):
        if i == 0:
            L[i] = 0.0  # J' = diag(R, R) J: the singular values do not change
        elif robot.joint_types[i] == "revolute":
            distal = float(np.sum(rho[i + 1 :] ** 2 + 1.0))
            L[i] = math.sqrt(rho[i] ** 2 + distal + i * rho[i] ** 2)
        else:
            L[i] = math.sqrt(i)
    return L


def jacobian_curvature(robot: Any) -> Array | None:
    """Return K (n, n): ``‖∂²J/∂q_a∂q_b‖₂ ≤ K_ab`` for every q, or None.

    The bound of the module docstring, for a serial chain of revolute joints
    with the tool on the last body (None for any other arm: its σ walk stays
    first order).

    Args:
        robot: a :class:`robots.Robot`.

    Returns:
        (n, n) symmetric bounds [m/rad², 1/rad² mixed like J's entries], or None.
    """
    n, model = robot.n, robot.model
    serial = model.nq == model.nv == n and model.njoints == n + 1
    serial = serial and all(model.parents[j] == j - 1 for j in range(1, n + 1))
    tool = model.frames[robot.tool_frame_id].parentJoint
    if not serial or tool != n or any(k != "revolute" for k in robot.joint_types):
        return None
    rho = _tool_reach(robot)
    K = np.empty((n, n))
    for a in range(n):
        for b in range(n):
            total = 0.0
            for j in range(n):
                if a < j:
                    lin = ((b < a) + (b < j)) * rho[j] + (b >= j) * rho[b]
                    ang = float((b < a) + (b < j))
                else:
                    lin = (b < j) * rho[a] + (b < a) * rho[a] + (b >= a) * rho[b]
                    ang = 0.0
                total += lin**2 + ang**2
            K[a, b] = math.sqrt(total)
    return np.minimum(K, K.T)


class Validity:
    """Validity checks of one planning leg (collision and clearance).

    Args:
        robot: the robot.
        scene: a :class:`robots.Scene` of that robot.
        clearance: the σ_min below which a configuration is invalid.
        rate_factor: scale of the σ bound in :meth:`motion` (1: certified;
            the search uses :data:`SEARCH_RATE_FACTOR`).
        lazy: accept motions on the sampled collision pre-check alone (the
            search's first pass; its path is then certified segment by
            segment, see :func:`planner.plan.api`).

    Attributes:
        states_checked: configurations tested (states and σ-walk points).
        motions_checked: segments tested.
    """

    def __init__(
        self,
        robot: Any,
        scene: Any,
        clearance: float,
        rate_factor: float = 1.0,
        lazy: bool = False,
    ) -> None:
        self.robot = robot
        self.scene = scene
        self.clearance = float(clearance)
        self.rate_factor = float(rate_factor)
        #: σ_min the states other than ``ends`` must clear (set by the search:
        #: a waypoint just at the clearance leaves the spline through it no room)
        self.state_clearance = self.clearance
        self.ends: tuple[Array, ...] = ()
        self.lazy = bool(lazy)
        lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
        self.lo, self.hi = lo, hi
        self.L = jacobian_lipschitz(robot)
        self.K = jacobian_curvature(robot)
        self._model, self._tool = robot.model, robot.tool_frame_id
        self.rows = None if robot.task_rows is None else list(robot.task_rows)
        self.states_checked = 0
        self.motions_checked = 0
        self._known: dict[tuple[bytes, bytes], bool] = {}

    def sigma(self, q: Array) -> float:
        """Return σ_min of the task Jacobian at ``q``.

        The square root of the smallest eigenvalue of the Gram matrix (``J Jᵀ``,
        or ``Jᵀ J`` when J has fewer columns than rows), accurate to about
        1e-8 (ample for clearances ≥ 1e-4).
        """
        # the robot's jacobian without re-validating q (checked by the caller)
        J = pin.computeFrameJacobian(self._model, self.robot.data, q, self._tool, _LWA)
        J = J.reshape(6, -1)  # pinocchio returns (6,) for a one-joint arm
        if self.rows is not None:
            J = J[self.rows]
        G = J @ J.T if J.shape[0] <= J.shape[1] else J.T @ J
        return math.sqrt(max(float(_dsyev(G, compute_v=0)[0][0]), 0.0))

    def sigmas(self, Q: Array) -> Array:
        """Return σ_min at each row of ``Q`` (m, n), by one batched eigensolve.

        As :meth:`sigma`: the square roots of the smallest eigenvalues of the
        Gram matrices (rows of Q already validated).
        """
        model, data, tool = self._model, self.robot.data, self._tool
        jac = pin.computeFrameJacobian
        Js = np.array([jac(model, data, q, tool, _LWA) for q in Q])
        Js = Js.reshape(len(Q), 6, -1)
        if self.rows is not None:
            Js = Js[:, self.rows]
        Jt = np.swapaxes(Js, 1, 2)
        G = Js @ Jt if Js.shape[1] <= Js.shape[2] else Jt @ Js
        return np.sqrt(np.maximum(np.linalg.eigvalsh(G)[:, 0], 0.0))

    def state(self, q: Array) -> bool:
        """Return True when ``q`` is valid (limits, clearance, collision-free).

        The aspect is not tested here: a leg's motions are certified to keep
        σ_min ≥ clearance > 0, so no state reached from the leg's start can lie
        in another aspect.
        """
        self.states_checked += 1
        if np.any(q < self.lo) or np.any(q > self.hi):
            return False
        c = self.clearance
        if not any(np.array_equal(q, e) for e in self.ends):
            c = self.state_clearance  # interior waypoints keep a margin
        if self.sigma(q) < c:
            return False
        return not self.scene.in_collision(q)

    def sigma_clear(
        self,
        qa: Array,
        qb: Array,
        clearance: float | None = None,
        rate_factor: float = 1.0,
    ) -> bool:
        """Return True when σ_min ≥ clearance along the segment.

        Certified with the default ``rate_factor = 1`` (the Lipschitz walk of the
        module docstring). The search uses :data:`SEARCH_RATE_FACTOR` (< 1:
        longer steps, the bound scaled down toward the rates actually seen);
        the final path is then verified with the certified walk.

        Args:
            qa: (n,) start of the segment.
            qb: (n,) end of the segment.
            clearance: the bound to check (default: this leg's clearance).
            rate_factor: scale of the Lipschitz bound (1: certified).
        """
        c = self.clearance if clearance is None else clearance
        dq = qb - qa
        rate = rate_factor * float(self.L @ np.abs(dq))
        if rate == 0.0:
            return self.sigma(qa) >= c
        if rate_factor == 1.0 and self.K is not None:
            return self._second_order_walk(qa, qb, c, rate)
        t = 0.0
        while True:
            self.states_checked += 1
            margin = self.sigma(qa + t * dq) - c
            if margin < MIN_MARGIN:
                return False
            t += margin / rate
            if t >= 1.0:
                self.states_checked += 1
                return self.sigma(qb) >= c

    def _smallest(self, J: Array, largest: bool = False) -> float:
        """σ_min (or σ_max) of the task rows of J through its Gram matrix."""
        if self.rows is not None:
            J = J[self.rows]
        G = J @ J.T if J.shape[0] <= J.shape[1] else J.T @ J
        lam = _dsyev(G, compute_v=0)[0]
        return math.sqrt(max(float(lam[-1] if largest else lam[0]), 0.0))

    def _second_order_walk(self, qa: Array, qb: Array, c: float, rate: float) -> bool:
        """The certified σ walk with the exact rate and the curvature bound K."""
        dq = qb - qa
        u = dq.copy()
        u[0] = 0.0  # the first joint turns J rigidly
        au = np.abs(u)
        curv = float(au @ self.K @ au)
        model, tool, data = self._model, self._tool, self.robot.data
        t = 0.0
        while True:
            self.states_checked += 1
            pin.computeJointJacobiansTimeVariation(model, data, qa + t * dq, u)
            pin.updateFramePlacement(model, data, tool)
            J = pin.getFrameJacobian(model, data, tool, _LWA).reshape(6, -1)
            margin = self._smallest(J) - c
            if margin < MIN_MARGIN:
                return False
            Jd = pin.getFrameJacobianTimeVariation(model, data, tool, _LWA)
            r0 = self._smallest(Jd.reshape(6, -1), largest=True)
            step = 2.0 * margin / (r0 + math.sqrt(r0 * r0 + 2.0 * curv * margin))
            t += max(step, margin / rate)
            if t >= 1.0:
                self.states_checked += 1
                return self.sigma(qb) >= c

    def motion(self, qa: Array, qb: Array, precheck: bool = True) -> bool:
        """Return True when the straight segment qa→qb is valid for this leg.

        Collision: the scene's certified ``check_motion`` (skipped when
        ``lazy``: then only the sampled pre-check); clearance: the σ walk
        (certified when ``rate_factor`` is 1); aspect: implied by the clearance
        (σ_min > 0 all along, so no factor of det J changes sign). Results are
        remembered per segment (the smoothing asks for some segments twice).

        Args:
            qa: (n,) start of the segment.
            qb: (n,) end of the segment.
            precheck: sample the segment for collisions first (a fast
                rejection; False for a segment whose samples were checked).
        """
        key = (qa.tobytes(), qb.tobytes())
        known = self._known.get(key)
        if known is None:
            known = self._motion(qa, qb, precheck)
            self._known[key] = known
        return known

    def _motion(self, qa: Array, qb: Array, precheck: bool) -> bool:
        self.motions_checked += 1
        # cheap rejection first: a sampled configuration in collision refutes
        # the segment at once (the certified check would creep up to it)
        m = int(np.max(np.abs(qb - qa)) / PRECHECK_STEP) if precheck else 0
        if m > 1:
            u = _bisection_samples(m)
            hit = self.scene.first_collision(qa + u * (qb - qa))
            self.states_checked += u.size if hit < 0 else hit + 1
            if hit >= 0:
                return False
        c = self.clearance
        if self.state_clearance > c:
            # keep the margin of the waypoints along the segment too (less of it
            # next to an end that has less): a path hugging the clearance leaves
            # the spline rounding its corners no room
            ends = min(self.sigma(qa), self.sigma(qb))
            c = min(self.state_clearance, c + 0.5 * max(ends - c, 0.0))
        if not self.sigma_clear(qa, qb, c, rate_factor=self.rate_factor):
            return False
        return self.lazy or bool(self.scene.check_motion(qa, qb))
