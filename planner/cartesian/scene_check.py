r"""The collision check of a Cartesian motion in a :class:`robots.Scene`.

A lin/circ trajectory is ``q(u(t))`` on the C² joint spline
(:class:`planner.spline.JointPath`) through the IK samples, so checking that
curve checks every configuration the timed trajectory passes. The curve is
sampled densely and the chords between the samples are certified by the scene
(:meth:`robots.Scene.certify_path`: distance stepping with the per-pair
displacement bound, not a sampled check).

**Sampling.** On a spline piece ``q″`` is linear in u, so ``M_i = max |q_i″|``
is the larger of its end values and the curve leaves the chord between two
samples ``h`` apart by at most ``δ_i = h² M_i / 8`` per joint; a robot point
then moves at most ``B = Σ r_i δ_i`` (``r_i`` the scene's ``joint_radii``).
``h`` is chosen per piece so that ``B ≤`` :data:`CHORD_BOUND` and no joint
moves more than :data:`JOINT_STEP` between samples. The chords are certified
with the clearance ``margin = B`` (every checked pair at least B apart all along
them), and every point of the curve is within B of its chord, so the curve
itself is certified free (``metadata["scene"]["chord_bound"]`` reports B). A
path that passes closer than B to an obstacle without touching it is refused
(named "closer than the check can certify").

**Failure.** The scene's check stops at the first chord point where the
distance falls below the margin B.
When that point is a chord's end (the check samples both ends of a chord
first), contact begins somewhere inside the chord: the chord is split into
:data:`SPLIT` and the path certified again, until the blocking point lies
inside a chord (the stepping approached the contact from the free side) or the
chord lasts less than :data:`T_RES`. The first configuration in collision is
then looked for just after that point (:func:`_first_contact`, to 2⁻³⁰ of the
first blocked chord). :func:`check_cartesian` raises
:class:`~planner.errors.PathInCollision` with that configuration ``q``, its
colliding pairs (``scene.collisions(q)``; the witness pair of the smallest
distance when the path only comes closer than the floor without touching), the
Cartesian path parameter ``s`` of the tool pose there (nearest path point,
:meth:`~planner.cartesian.geometry.LinePath.nearest`) and the time of the
trajectory.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument

from ..errors import PathInCollision
from ..spline import JointPath

Array = NDArray[np.float64]

#: Largest robot-point displacement [m] of the spline's deviation from a chord.
CHORD_BOUND = 5e-5
#: Largest joint change [rad or m] between consecutive check samples.
JOINT_STEP = 0.02
#: Where a chord's end is blocked, it is split in SPLIT and certified again, at
#: most REFINE_ROUNDS times or until the chord lasts less than T_RES [s].
SPLIT = 32
REFINE_ROUNDS = 6
T_RES = 1e-5


def check_scene_argument(robot: Any, scene: Any) -> Any:
    """Return ``scene`` if it is None or a ``robots.Scene`` built for ``robot``.

    Raises:
        InvalidArgument: anything else (names ``scene``).
    """
    if scene is None:
        return None
    if not callable(getattr(scene, "certify_path", None)) or not callable(
        getattr(scene, "collisions", None)
    ):
        raise InvalidArgument(
            f"scene must be a robots.Scene or None, got {type(scene).__name__}",
            argument="scene",
        )
    if scene.base_robot is not robot and scene.robot is not robot:
        raise InvalidArgument(
            "scene must be a robots.Scene built for this robot (Scene(robot))",
            argument="scene",
        )
    return scene


def dense_parameters(path: JointPath, radii: Array) -> Array:
    """Return the spline parameters of the check samples (see module docstring).

    Args:
        path: the joint spline.
        radii: (n,) the scene's joint radii ``r_i`` [m/rad].

    Returns:
        (k,) increasing parameters from 0 to ``path.length``, the knots included.
    """
    knots, c = path.knots, path.coeffs  # c: (pieces, 4, n), q = Σ c_j (u − u_k)^j
    ell = np.diff(knots)
    acc0 = 2 * c[:, 2]
    acc1 = acc0 + 6 * c[:, 3] * ell[:, None]
    M = np.maximum(np.abs(acc0), np.abs(acc1))  # (pieces, n)
    # |q′| on a piece is at most |q′(u_k)| + ell · max |q″|
    vmax = (np.abs(c[:, 1]) + ell[:, None] * M).max(axis=1)
    rate = M @ radii
    with np.errstate(divide="ignore"):
        h_bound = np.where(rate > 0, np.sqrt(8 * CHORD_BOUND / rate), np.inf)
        h_step = np.where(vmax > 0, JOINT_STEP / vmax, np.inf)
    h = np.minimum(np.minimum(h_bound, h_step), ell)
    m = np.maximum(1, np.ceil(ell / h).astype(int))
    piece = np.repeat(np.arange(ell.size), m)
    first = np.repeat(np.cumsum(m) - m, m)
    frac = (np.arange(piece.size) - first + 1) / m[piece]
    return np.concatenate([knots[:1], knots[piece] + ell[piece] * frac])


def check_cartesian(
    scene: Any,
    path: JointPath,
    geom: Any,
    knot_s: Array,
    grid: tuple[Array, Array],
    label: str,
) -> dict[str, Any]:
    """Certify the joint spline of a Cartesian motion in ``scene``.

    Args:
        scene: the :class:`robots.Scene` (with its attached objects).
        path: the joint spline the trajectory follows.
        geom: the tool path (LinePath or ArcPath) with ``nearest``.
        knot_s: (knots,) Cartesian path parameter of each spline knot.
        grid: the TOPP grid ``(u, t)``: spline parameters and their times [s].
        label: the motion's label (named in the error).

    Returns:
        ``{"min_distance", "samples", "checks", "chord_bound"}``: the smallest
        scene distance at the samples [m], their number, the scene's distance
        evaluations and ``B`` [m].

    Raises:
        PathInCollision: the curve is not certified free (see module docstring).
    """
    radii = np.asarray(scene.joint_radii, dtype=float)
    u = dense_parameters(path, radii)
    n_samples, checks = u.size, 0
    u_stop: float | None = None
    for _ in range(REFINE_ROUNDS):
        Q = path.evaluate(u)[0]
        rep = scene.certify_path(Q, margin=CHORD_BOUND)
        checks += rep.checks
        if rep.free:
            return {
                "min_distance": float(rep.distance),
                "samples": int(n_samples),
                "checks": int(checks),
                "chord_bound": CHORD_BOUND,
            }
        k, a = int(rep.segment or 0), float(rep.s or 0.0)
        k1 = min(k + 1, u.size - 1)
        if u_stop is None:
            u_stop = float(u[k1])  # the end of the first blocked chord
        blocked_inside = 0.0 < a < 1.0 or k1 == k
        if blocked_inside or np.interp(u[k1], *grid) - np.interp(u[k], *grid) < T_RES:
            break
        # the chord's end sample is blocked: contact begins somewhere in the
        # chord; split it finely and certify again (the chords before it are
        # certified, so the first blocking point is found again, closer)
        u = np.concatenate(
            [u[: k + 1], np.linspace(u[k], u[k1], SPLIT + 1)[1:], u[k1 + 1 :]]
        )
    u_hit = _first_contact(
        scene, path, float(u[k] + a * (u[k1] - u[k])), float(u_stop or u[k1])
    )
    q = path.evaluate(np.array([u_hit]))[0][0]
    raise _collision(scene, q, u_hit, path, geom, knot_s, grid, label)


def _first_contact(scene: Any, path: JointPath, u_block: float, u_end: float) -> float:
    """Return the first spline parameter at or after ``u_block`` found in collision.

    ``u_block`` is where the check stopped (distance below its floor, maybe not
    yet touching), ``u_end`` the end of the first chord the check found
    blocked; the points ``u_block + 2^-j (u_end - u_block)``, j = 30..0, are
    tried in that order. When none of them collides (the path only grazes
    an obstacle), ``u_block`` is returned.
    """
    span = u_end - u_block
    candidates = [u_block] + [u_block + span * 2.0**-j for j in range(30, -1, -1)]
    Q = path.evaluate(np.array(candidates))[0]
    for u_c, q in zip(candidates, Q, strict=True):
        if scene.in_collision(q):
            return float(u_c)
    return float(u_block)


def _collision(
    scene: Any,
    q: Array,
    u: float,
    path: JointPath,
    geom: Any,
    knot_s: Array,
    grid: tuple[Array, Array],
    label: str,
) -> PathInCollision:
    """Build the error at the blocking configuration ``q`` (spline parameter u)."""
    pairs = [tuple(p) for p in scene.collisions(q)]
    report = scene.distance_report(q)
    touching = bool(pairs)
    if not touching and report.pair is not None:
        pairs = [tuple(report.pair)]
    k = int(path.piece(np.array([u]))[0])
    T = scene.base_robot.fk(q)
    lo, hi = np.array([knot_s[k]]), np.array([knot_s[k + 1]])
    s = float(geom.nearest(T[None, :3, 3], T[None, :3, :3], lo, hi)[0])
    t = float(np.interp(u, grid[0], grid[1]))
    named = ", ".join(f"{a} - {b}" for a, b in pairs) or "unknown pair"
    what = "collides" if touching else "comes closer than the check can certify"
    return PathInCollision(
        f"{label}: the tool path {what} at s = {s:.4f} (t = {t:.4f} s): {named} "
        f"(distance {report.distance:.3g} m); q = {np.round(q, 4).tolist()}",
        argument="target",
        s=s,
        time=t,
        pairs=pairs,
        q=q,
        distance=float(report.distance),
        stage=label,
    )
