"""The configuration a pose goal plans to: IK branches filtered and ranked.

Candidates are the closed-form branches of the arm's structure (polished by
:func:`planner.ik`) and the solutions of seeded IK restarts; each revolute joint
is shifted by multiples of 2π toward the start where the limits allow. A
candidate is admissible when it reaches the pose, lies within the limits, is
collision-free in the scene and has σ_min ≥ clearance. Among the admissible
ones the first choice are those in the start's aspect (a singularity-free path
to them can exist; to the others it cannot), then the nearest to the start in
the joint-space Euclidean distance.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import GoalUnreachable
from ..ik import ik
from .aspects import Aspects
from .validity import Validity

Array = NDArray[np.float64]

#: IK restarts tried from seeded random configurations (besides closed forms).
IK_SEEDS = 12


def _toward(q: Array, ref: Array, robot: Any) -> Array:
    """Shift revolute joints by 2π multiples toward ``ref`` within the limits."""
    out = q.copy()
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    for i, kind in enumerate(robot.joint_types):
        if kind != "revolute":
            continue
        k = round((ref[i] - q[i]) / (2 * math.pi))
        cand = q[i] + 2 * math.pi * k
        if lo[i] <= cand <= hi[i]:
            out[i] = cand
    return out


def _candidates(
    robot: Any, T: Array, q_start: Array, rng: np.random.Generator
) -> list[Array]:
    from ..ik.analytic import analytic_solutions

    seeds = [q_start, *analytic_solutions(robot, T)]
    lo, hi = robot.sampling_bounds()
    seeds += [rng.uniform(lo, hi) for _ in range(IK_SEEDS)]
    out: list[Array] = []
    for s in seeds:
        res = ik(robot, T, q0=s, restarts=0, analytic_seed=False)
        if not res.success:
            continue
        q = _toward(res.q, q_start, robot)
        if all(np.max(np.abs(q - o)) > 1e-6 for o in out):
            out.append(q)
    return out


def choose_goal(
    robot: Any,
    T: Array,
    q_start: Array,
    validity: Validity,
    aspects: Aspects | None,
    rng: np.random.Generator,
) -> tuple[Array, dict[str, Any]]:
    """Return the goal configuration for pose ``T`` and a report of the choice.

    Raises:
        GoalUnreachable: no admissible IK solution (the message counts the
            rejections by reason).
    """
    rejected = {"collision": 0, "clearance": 0, "limits": 0}
    admissible: list[Array] = []
    cands = _candidates(robot, T, q_start, rng)
    for q in cands:
        if not robot.within_limits(q, tol=1e-12):
            rejected["limits"] += 1
        elif validity.sigma(q) < validity.clearance:
            rejected["clearance"] += 1
        elif validity.scene.in_collision(q):
            rejected["collision"] += 1
        else:
            admissible.append(q)
    if not admissible:
        raise GoalUnreachable(
            f"goal: no IK solution of the pose is collision-free with sigma_min >= "
            f"{validity.clearance:g} ({len(cands)} solutions found; rejected: "
            + ", ".join(f"{v} {k}" for k, v in rejected.items())
            + ")",
            argument="goal",
            rejected=rejected,
        )
    start_signs = None if aspects is None else aspects.signs(q_start)
    same = [q for q in admissible if aspects is None or aspects.signs(q) == start_signs]
    pool = same or admissible
    best = min(pool, key=lambda q: float(np.linalg.norm(q - q_start)))
    report = {
        "ik_solutions": len(cands),
        "admissible": len(admissible),
        "same_aspect": len(same),
        "rejected": rejected,
    }
    return best, report
