r"""The certified motion check: a joint segment is free only when distances prove it.

**Displacement bound.** Along a straight joint segment ``q(s) = q_a + s Δq``,
``s ∈ [0, 1]``, a robot point p moves with velocity
``ṗ = Σ_{i revolute} ω_i × (p − c_i) Δq_i + Σ_{i prismatic} u_i Δq_i`` (``c_i`` a
point on joint i's axis, ``u_i`` a prismatic joint's unit axis), so its path
length is at most ``Σ_i r_i |Δq_i|`` when ``r_i`` bounds the distance of any point
carried by joint i from joint i's axis, for every configuration (``r_i = 1`` for a
prismatic joint). The bound is computed once per geometry from bounding points
(:func:`robots.shapes.support_points`: capsule ends and spheres exactly, box or
mesh corners) by the triangle inequality along the kinematic chain: for a point
p on the body of joint j, a descendant of joint i through joints
``i = k_0, k_1, ..., k_m = j``,

.. math::

    \operatorname{dist}(p, \text{axis}_i) \le \rho_i(t_{k_1}) + e_{k_1}
        + \sum_{l=2}^{m} (\lVert t_{k_l} \rVert + e_{k_l}) + \lVert p \rVert_j

with ``t_k`` the constant placement of joint k in its parent's frame, ``ρ_i`` the
distance from joint i's axis in its own frame, ``e_k`` the largest ``|q_k|`` of a
prismatic joint k (its limits; 0 for a revolute joint) and ``‖p‖_j`` the distance
of p from joint j's origin (for ``j = i``: ``ρ_i(p)`` itself, exact).

The robot-wide ``r_i`` is the largest such bound ``R_{k,i}`` over the pieces
of geometry k (:func:`geometry_radii`; ``Scene.displacement_bound``).

**Per pair.** The joints that carry both bodies of a pair (their common
ancestors) move the pair rigidly; seen from the deepest common ancestor's frame
each body moves only through the other joints. So the distance ``d_p`` of pair
``p = (a, b)`` shrinks by at most ``B_p = Σ_i M_{p,i} |Δq_i|`` with
``M_{p,i} = R_{a,i} + R_{b,i}`` for i not a common ancestor, 0 otherwise (an
obstacle's R is 0; :func:`pair_radii`). Around a sample ``q(s)`` every ``s'`` with
``|s' − s| · B_p < d_p − ε`` for every pair p is free (``ε``:
:data:`DISTANCE_MARGIN`, the distance solver's absolute accuracy; distances are
also shrunk by 1e-5 relative, ten times coal's relative GJK tolerance). With the single
robot-wide bound this is the rule "the smallest distance d clears every step with
``Σ r_i|Δq_i| < d``"; per pair it is sharper (a wrist pair that is always 1 cm
apart does not slow a shoulder motion).

**Stepping.** Both ends are sampled first (a blocked end fails at once); then,
from ``q_a``, each sample clears the interval its distances cover and the next
sample sits at the edge of that interval, until the cleared intervals reach the
one around ``q_b`` (free) or a sample's distance is below :data:`DISTANCE_FLOOR`
(not certified: in collision, or too close to tell —
the check always terminates, after at most about ``max_p B_p / floor`` samples).
Which pairs need an exact distance at a sample is decided lazily from their
earlier distances (:mod:`robots.distance`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .shapes import support_points

Array = NDArray[np.float64]

#: Below this distance [m] a configuration is not certified free (the check stops).
DISTANCE_FLOOR = 1e-5
#: Subtracted from every distance [m] before it clears an interval.
DISTANCE_MARGIN = 1e-6


@dataclass(frozen=True)
class MotionReport:
    """Outcome of a certified check of a joint path.

    Attributes:
        free: True when every segment is proved free.
        segment: index of the first segment not certified (None when free).
        s: path parameter in [0, 1] of that segment's blocking sample (None when
            free).
        distance: smallest distance [m] seen at the samples (the blocking one's
            when not free).
        checks: number of distance evaluations.
    """

    free: bool
    segment: int | None
    s: float | None
    distance: float
    checks: int


def joint_axes(model: pin.Model) -> list[tuple[bool, Array]]:
    """Return per joint (1..n): (is_revolute, unit axis in the joint's frame)."""
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    out = []
    for j in range(1, model.njoints):
        J = pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL)
        col = J.reshape(6, model.nv)[:, model.idx_vs[j]]  # (6,) for one joint
        lin, ang = col[:3], col[3:]
        if np.linalg.norm(ang) > 0.5:
            out.append((True, ang / np.linalg.norm(ang)))
        else:
            out.append((False, lin / np.linalg.norm(lin)))
    return out


def _axis_distance(points: Array, axis: Array) -> Array:
    """Distance of each point (k, 3) from the line through 0 along ``axis``."""
    return np.linalg.norm(points - np.outer(points @ axis, axis), axis=1)


def geometry_radii(
    model: pin.Model,
    geometries: Sequence[tuple[int, pin.SE3, object]],
    extent: Array,
) -> Array:
    """Return R (g, n): per piece of geometry, its distance bound from each axis.

    ``R[k, i]`` bounds the distance of geometry k from joint i's axis over all
    configurations (module docstring); 1 for a prismatic ancestor joint, 0 for a
    joint that does not carry the geometry.

    Args:
        model: the robot's pinocchio model (serial or tree of 1-DOF joints).
        geometries: ``(parent joint, placement in that joint's frame, coal
            geometry)`` per piece of geometry (joint 0: fixed, a row of zeros).
        extent: (n,) largest |q| of each prismatic joint [m] (ignored for
            revolute joints).

    Returns:
        R [m per rad] for revolute joints.
    """
    axes = joint_axes(model)
    R = np.zeros((len(geometries), model.nv))
    parents, idx = model.parents, model.idx_vs

    def step(child: int) -> tuple[Array, float]:
        t = np.array(model.jointPlacements[child].translation)
        return t, (0.0 if axes[child - 1][0] else float(extent[idx[child]]))

    for row, (j, placement, geom) in enumerate(geometries):
        if j == 0:
            continue
        pts, rho = support_points(geom)
        pts = (placement.rotation @ pts.T).T + placement.translation
        reach = float(np.linalg.norm(pts, axis=1).max()) + rho  # from o_j
        child, k = j, j
        chain = 0.0  # Σ (‖t‖ + e) of the joints strictly after k, up to j
        while k > 0:
            revolute, axis = axes[k - 1]
            if not revolute:
                R[row, idx[k]] = 1.0
            elif k == j:
                R[row, idx[k]] = float(_axis_distance(pts, axis).max()) + rho
            else:
                t, e = step(child)
                lever = float(_axis_distance(t[None], axis)[0]) + e + chain + reach
                R[row, idx[k]] = lever
            if k != j:
                t, e = step(child)
                chain += float(np.linalg.norm(t)) + e
            child, k = k, parents[k]
    return R


def pair_radii(
    model: pin.Model, joints: Sequence[int], R: Array, pairs: Sequence[tuple[int, int]]
) -> Array:
    """Return M (p, n): per pair, the bound on how fast the two bodies approach.

    Joints that carry both bodies (their common ancestors) move the pair rigidly,
    so only the others count: ``M[p, i] = (R[a, i] + R[b, i])`` for i not a common
    ancestor of the pair ``(a, b)``. The pair's distance shrinks by at most
    ``M[p] @ |Δq|`` along a joint step Δq.
    """
    supports = [set(model.supports[j]) - {0} for j in range(model.njoints)]
    idx = model.idx_vs
    M = np.zeros((len(pairs), model.nv))
    for p, (a, b) in enumerate(pairs):
        M[p] = R[a] + R[b]
        for c in supports[joints[a]] & supports[joints[b]]:
            M[p, idx[c]] = 0.0
    return M


def certify_segment(
    clearance: Callable[[float, Array], tuple[float, float]],
    q_a: Array,
    q_b: Array,
    *,
    floor: float = DISTANCE_FLOOR,
) -> tuple[bool, float | None, float, int]:
    """Certify the straight joint segment ``q_a → q_b`` (module docstring).

    Args:
        clearance: ``clearance(s, q) -> (t, d)``: every ``s'`` with
            ``|s' − s| < t`` is free around ``q = q(s)`` (t in units of the
            segment parameter), and
            d the smallest exact distance computed at q [m] (blocked when below
            ``floor``).
        q_a: (n,) start of the segment.
        q_b: (n,) end of the segment.
        floor: distance below which a sample is not certified [m].

    Returns:
        (free, s of the blocking sample or None, smallest distance computed,
        samples).
    """
    dq = q_b - q_a
    t_lo, d_lo = clearance(0.0, q_a)
    if d_lo < floor:
        return False, 0.0, d_lo, 1
    if t_lo > 1.0:
        return True, None, d_lo, 1
    t_hi, d_hi = clearance(1.0, q_b)
    if d_hi < floor:
        return False, 1.0, d_hi, 2
    # step forward from q_a; q_b's own clearance covers (1 - t_hi, 1]
    lo, checks, dmin, stop = 0.0, 2, min(d_lo, d_hi), 1.0 - t_hi
    while lo + t_lo <= stop:
        lo += t_lo
        t_lo, d_lo = clearance(lo, q_a + lo * dq)
        checks += 1
        dmin = min(dmin, d_lo)
        if d_lo < floor:
            return False, lo, d_lo, checks
    return True, None, dmin, checks


def certify_path(
    clearance_for: Callable[[Array], Callable[[float, Array], tuple[float, float]]],
    Q: Array,
    *,
    floor: float = DISTANCE_FLOOR,
) -> MotionReport:
    """Certify the piecewise-linear joint path through the rows of ``Q`` (m, n).

    Args:
        clearance_for: ``clearance_for(dq)`` returns the clearance function of a
            segment with joint step ``dq`` (see :func:`certify_segment`).
        Q: (m, n) path vertices.
        floor: distance below which a sample is not certified [m].
    """
    checks, dmin = 0, np.inf
    if len(Q) == 1:
        d = clearance_for(np.zeros(Q.shape[1]))(0.0, Q[0])[1]
        free = d >= floor
        return MotionReport(free, None if free else 0, None if free else 0.0, d, 1)
    for k in range(len(Q) - 1):
        clearance = clearance_for(Q[k + 1] - Q[k])
        free, s, d, c = certify_segment(clearance, Q[k], Q[k + 1], floor=floor)
        checks += c
        dmin = min(dmin, d)
        if not free:
            return MotionReport(False, k, s, d, checks)
    return MotionReport(True, None, None, float(dmin), checks)


__all__ = [
    "DISTANCE_FLOOR",
    "DISTANCE_MARGIN",
    "MotionReport",
    "certify_path",
    "certify_segment",
    "geometry_radii",
    "joint_axes",
    "pair_radii",
]
