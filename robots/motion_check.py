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

Two moving bodies of one chain approach each other by at most the same bound
(seen from their deepest common ancestor's frame only the joints after it move
them, each through its own ``r_i``), so with ``d`` the smallest distance over all
checked pairs at ``q(s)`` every ``s'`` with ``|s' − s| · Σ r_i|Δq_i| < d − ε`` is
free (``ε``: :data:`DISTANCE_MARGIN`, the distance solver's accuracy).

**Stepping.** Starting from both ends, each sampled configuration clears the
interval its distance covers, and the next sample sits at the edge of that
interval, until the two cleared intervals overlap (free) or a sample's distance is
below :data:`DISTANCE_FLOOR` (not certified: in collision, or too close to tell —
the check always terminates, after at most about ``B / floor`` samples).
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
        col = J[:, model.idx_vs[j]]
        lin, ang = col[:3], col[3:]
        if np.linalg.norm(ang) > 0.5:
            out.append((True, ang / np.linalg.norm(ang)))
        else:
            out.append((False, lin / np.linalg.norm(lin)))
    return out


def _axis_distance(points: Array, axis: Array) -> Array:
    """Distance of each point (k, 3) from the line through 0 along ``axis``."""
    return np.linalg.norm(points - np.outer(points @ axis, axis), axis=1)


def joint_radii(
    model: pin.Model,
    geometries: Sequence[tuple[int, pin.SE3, object]],
    extent: Array,
) -> Array:
    """Return r (n,): the per-joint displacement bound (module docstring).

    Args:
        model: the robot's pinocchio model (serial or tree of 1-DOF joints).
        geometries: ``(parent joint, placement in that joint's frame, coal
            geometry)`` of every moving piece of geometry.
        extent: (n,) largest |q| of each prismatic joint [m] (ignored for
            revolute joints).

    Returns:
        r [m per rad] for revolute joints, 1 for prismatic joints.
    """
    n = model.nv
    axes = joint_axes(model)
    r = np.zeros(n)
    parents = model.parents
    for j, placement, geom in geometries:
        if j == 0:
            continue
        pts, rho = support_points(geom)
        pts = (placement.rotation @ pts.T).T + placement.translation
        reach = float(np.linalg.norm(pts, axis=1).max()) + rho  # from o_j
        child, k = j, j
        chain = 0.0  # Σ (‖t‖ + e) of the joints strictly after the current one
        while k > 0:
            iv = model.idx_vs[k]
            revolute, axis = axes[k - 1]
            if not revolute:
                r[iv] = 1.0
            elif k == j:
                r[iv] = max(r[iv], float(_axis_distance(pts, axis).max()) + rho)
            else:
                t = model.jointPlacements[child].translation
                e = extent[model.idx_vs[child]] if not axes[child - 1][0] else 0.0
                lever = float(_axis_distance(t[None], axis)[0]) + e + chain + reach
                r[iv] = max(r[iv], lever)
            if k != j:
                t = model.jointPlacements[child].translation
                e = extent[model.idx_vs[child]] if not axes[child - 1][0] else 0.0
                chain += float(np.linalg.norm(t)) + e
            child, k = k, parents[k]
    return r


def certify_segment(
    distance: Callable[[Array], float],
    q_a: Array,
    q_b: Array,
    radii: Array,
    *,
    floor: float = DISTANCE_FLOOR,
    margin: float = DISTANCE_MARGIN,
) -> tuple[bool, float | None, float, int]:
    """Certify the straight joint segment ``q_a → q_b`` (module docstring).

    Args:
        distance: smallest distance [m] over the checked pairs at a configuration.
        q_a: (n,) start of the segment.
        q_b: (n,) end of the segment.
        radii: (n,) per-joint displacement bound r_i.
        floor: distance below which a sample is not certified [m].
        margin: distance accuracy subtracted before clearing an interval [m].

    Returns:
        (free, s of the blocking sample or None, smallest distance seen, samples).
    """
    dq = q_b - q_a
    bound = float(np.abs(dq) @ radii)
    if not np.isfinite(bound):
        return False, 0.0, -np.inf, 0
    d_lo = distance(q_a)
    if d_lo < floor:
        return False, 0.0, d_lo, 1
    if bound == 0.0:
        return True, None, d_lo, 1
    d_hi = distance(q_b)
    if d_hi < floor:
        return False, 1.0, d_hi, 2
    lo, hi, checks, dmin = 0.0, 1.0, 2, min(d_lo, d_hi)
    while True:
        lo_reach = lo + (d_lo - margin) / bound
        hi_reach = hi - (d_hi - margin) / bound
        if lo_reach > hi_reach:
            return True, None, dmin, checks
        lo = lo_reach
        d_lo = distance(q_a + lo * dq)
        checks += 1
        dmin = min(dmin, d_lo)
        if d_lo < floor:
            return False, lo, d_lo, checks
        if lo + (d_lo - margin) / bound > hi_reach:
            return True, None, dmin, checks
        hi = hi_reach
        d_hi = distance(q_a + hi * dq)
        checks += 1
        dmin = min(dmin, d_hi)
        if d_hi < floor:
            return False, hi, d_hi, checks


def certify_path(
    distance: Callable[[Array], float],
    Q: Array,
    radii: Array,
    *,
    floor: float = DISTANCE_FLOOR,
) -> MotionReport:
    """Certify the piecewise-linear joint path through the rows of ``Q`` (m, n)."""
    checks, dmin = 0, np.inf
    if len(Q) == 1:
        d = distance(Q[0])
        free = d >= floor
        return MotionReport(free, None if free else 0, None if free else 0.0, d, 1)
    for k in range(len(Q) - 1):
        free, s, d, c = certify_segment(distance, Q[k], Q[k + 1], radii, floor=floor)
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
    "joint_axes",
    "joint_radii",
]
