r"""State and motion validity for planning: scene collisions plus a σ_min clearance.

A configuration is *valid* for a leg of a plan when it is inside the joint
limits, collision-free in the scene, its tool-Jacobian σ_min is at least the
clearance and, where the arm has aspects (:mod:`planner.plan.aspects`), the
signs of its singular factors are those of the leg's aspect.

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
``L_i = √(Σ_{j≥i} (ρ_j² + 1) + i ρ_i²)`` (i counted from 0). A prismatic joint
translates the distal axes and the tool point together (their columns do not
change) and moves the tool point of the ``j < i`` columns by ``|δ|``:
``L_i = √i``; its stroke (``qlim``) adds to the distances ρ. The walk
along a segment steps by ``(σ(q) − clearance) / Σ L_i |u_i|`` and fails where
the margin falls below ``MIN_MARGIN``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .aspects import Aspects

Array = NDArray[np.float64]

#: σ_min margin below which the certified σ walk declares a segment invalid
#: (rather than taking ever smaller steps toward the clearance).
MIN_MARGIN = 1e-4


def jacobian_lipschitz(robot: Any) -> Array:
    """Return ``L`` (n,): ``‖J(q') − J(q)‖₂ ≤ Σ L_i |q'_i − q_i|`` for every q.

    Args:
        robot: a :class:`robots.Robot`.

    Returns:
        (n,) bounds [m/rad, 1/rad mixed like J's entries].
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
    rho = np.array([sum(gaps[j:]) for j in range(n)])
    L = np.empty(n)
    for i in range(n):
        if robot.joint_types[i] == "revolute":
            L[i] = math.sqrt(float(np.sum(rho[i:] ** 2 + 1.0)) + i * rho[i] ** 2)
        else:
            L[i] = math.sqrt(i)
    return L


class Validity:
    """Validity checks of one planning leg (collision, clearance, aspect).

    Args:
        robot: the robot.
        scene: a :class:`robots.Scene` of that robot.
        clearance: the σ_min below which a configuration is invalid.
        aspects: the arm's aspect map, or None when it has none.
        signs: the sign vector (one ±1 per factor) the leg must keep, or None.

    Attributes:
        states_checked: configurations tested (states and σ-walk points).
        motions_checked: segments tested.
    """

    def __init__(
        self,
        robot: Any,
        scene: Any,
        clearance: float,
        aspects: Aspects | None,
        signs: Sequence[float] | None,
    ) -> None:
        self.robot = robot
        self.scene = scene
        self.clearance = float(clearance)
        self.aspects = aspects
        self.signs = None if signs is None else tuple(signs)
        lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
        self.lo, self.hi = lo, hi
        self.L = jacobian_lipschitz(robot)
        self.rows = None if robot.task_rows is None else list(robot.task_rows)
        self.states_checked = 0
        self.motions_checked = 0

    def sigma(self, q: Array) -> float:
        """Return σ_min of the task Jacobian at ``q``."""
        J = self.robot.jacobian(q)
        if self.rows is not None:
            J = J[self.rows]
        return float(np.linalg.svd(J, compute_uv=False)[-1])

    def state(self, q: Array) -> bool:
        """Return True when ``q`` is valid for this leg (cheapest test first)."""
        self.states_checked += 1
        if np.any(q < self.lo) or np.any(q > self.hi):
            return False
        if self.sigma(q) < self.clearance:
            return False
        if self.signs is not None and self.aspects is not None:
            if self.aspects.signs(q) != self.signs:
                return False
        return not self.scene.in_collision(q)

    def sigma_clear(self, qa: Array, qb: Array, clearance: float | None = None) -> bool:
        """Return True when σ_min ≥ clearance along the segment (certified walk).

        Args:
            qa: (n,) start of the segment.
            qb: (n,) end of the segment.
            clearance: the bound to certify (default: this leg's clearance).
        """
        c = self.clearance if clearance is None else clearance
        dq = qb - qa
        rate = float(self.L @ np.abs(dq))  # σ change per unit of the parameter
        if rate == 0.0:
            return self.sigma(qa) >= c
        t = 0.0
        while True:
            q = qa + t * dq
            self.states_checked += 1
            margin = self.sigma(q) - c
            if margin < MIN_MARGIN:
                return False
            t += margin / rate
            if t >= 1.0:
                return self.sigma(qb) >= c

    def motion(self, qa: Array, qb: Array) -> bool:
        """Return True when the straight segment qa→qb is valid for this leg.

        Collision: the scene's certified ``check_motion``; clearance: the
        certified σ walk; aspect: implied by the clearance (σ_min > 0 all along,
        so no factor of det J can change sign) and checked at the end.
        """
        self.motions_checked += 1
        if self.signs is not None and self.aspects is not None:
            if self.aspects.signs(qb) != self.signs:
                return False
        if not self.sigma_clear(qa, qb):
            return False
        return bool(self.scene.check_motion(qa, qb))
