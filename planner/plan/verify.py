r"""Verification of the timed path, and refinement where it fails.

The search certifies straight joint segments between waypoints, but the timed
trajectory follows the C² clamped spline through them
(:class:`planner.spline.JointPath`, the very curve :func:`planner.through`
times: the trajectory is ``q(s(t))`` on it, so certifying the curve certifies
every configuration the timed trajectory passes), which bulges off those
segments near corners. :func:`verify` certifies the curve itself:

* It samples each spline piece at parameter spacing h. On a piece ``q″`` is
  linear in s, so ``M_i = max |q_i″|`` is the larger of its end values, and the
  curve deviates from the chord between two samples by at most
  ``δ_i = h² M_i / 8`` per joint. h is chosen so that the robot-point
  displacement bound of that deviation, ``B = Σ r_i δ_i`` (the scene's
  ``joint_radii``), is at most ``CHORD_BOUND``, and no joint moves more than
  ``STEP`` between samples.
* The chords are certified collision-free with the scene's distance-stepping
  check (``Scene.certify_path``). Where the scene accepts a ``margin`` (every
  chord point then has distance ≥ B, so the curve point within B of it is
  free) the curve is certified; otherwise the certificate is that of the
  chords, and the curve lies within ``B`` (robot-point displacement) of them —
  ``metadata["plan"]["chord_bound"]`` reports which (``margin_certified``);
  B = ``CHORD_BOUND`` = 0.1 mm.
* σ_min ≥ clearance on the chords is certified with the Lipschitz walk of
  :mod:`planner.plan.validity`, raised by ``Σ L_i δ_i`` for the same reason —
  except on the crossing segments (``relax``), where only collisions count.
* The signs of the singular factors are counted at the samples of the crossing
  segments (elsewhere σ_min > 0 is certified, so no factor changes sign): each
  must change exactly as often as the plan says (once per crossed kind, else
  never). Between two samples of a crossing segment a factor could in principle
  change sign twice unseen; the samples there are ≤ ``STEP`` apart on a segment
  that the crossing search checked at 60 points.

The spline must also stay within the joint limits (exact extrema of each cubic
piece, as :func:`planner.through` checks). Where something fails, :func:`refine`
inserts the midpoints of the waypoint
segment that contains it (and of its neighbours, whose curvature shapes the
spline there): the spline then hugs the certified segments more closely.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import InfeasibleTrajectory
from ..spline import JointPath
from ..through import check_path_within_qlim
from .aspects import Aspects, sign_rows
from .validity import Validity

Array = NDArray[np.float64]

#: Largest joint change [rad] between consecutive verification samples.
STEP = 0.1
#: Largest robot-point displacement [m] of the spline's deviation from a chord.
CHORD_BOUND = 1e-4


@dataclass
class Verdict:
    """Outcome of :func:`verify`.

    Attributes:
        ok: the whole path passed.
        segment: index of the waypoint segment where it failed (None if ok).
        reason: what failed ("limits", "collision", "clearance", "crossings")
            or "".
        min_distance: smallest scene distance at the samples [m].
        min_sigma: smallest σ_min at the samples.
        samples: number of samples.
        crossings: sign changes per kind along the samples.
        crossing_s: (path parameter, kind, σ_min there) of each sign change.
        chord_bound: the displacement bound B used [m].
        margin_certified: the chords were certified with distance ≥ B (so the
            curve itself is certified), not only free.
    """

    ok: bool
    segment: int | None
    reason: str
    min_distance: float
    min_sigma: float
    samples: int
    crossings: dict[str, int]
    crossing_s: list[tuple[float, str, float]]
    chord_bound: float
    margin_certified: bool


def _samples(path: JointPath, radii: Array, L: Array) -> tuple[Array, Array, float]:
    """Sample parameters, the piece of each chord, and Σ L_i δ_i (max)."""
    knots, c = path.knots, path.coeffs
    s_all, piece, sig_pad = [knots[:1]], [], 0.0
    for k in range(knots.size - 1):
        ell = knots[k + 1] - knots[k]
        acc0, acc1 = 2 * c[k, 2], 2 * c[k, 2] + 6 * c[k, 3] * ell
        M = np.maximum(np.abs(acc0), np.abs(acc1))
        vmax = np.max(np.abs(c[k, 1])) + ell * np.max(np.abs(acc0) + np.abs(acc1))
        rate = float(radii @ M)
        h = math.sqrt(8 * CHORD_BOUND / rate) if rate > 0 else ell
        h = min(h, STEP / max(vmax, 1e-12), ell)
        m = max(1, math.ceil(ell / h))
        s_all.append(knots[k] + ell * np.arange(1, m + 1) / m)
        piece += [k] * m
        sig_pad = max(sig_pad, float(L @ M) * (ell / m) ** 2 / 8)
    return np.concatenate(s_all), np.array(piece), sig_pad


def verify(
    W: Array,
    validity: Validity,
    aspects: Aspects | None,
    relax: Array,
    want: dict[str, int] | None,
) -> Verdict:
    """Certify the spline through ``W`` (collision, clearance, crossings).

    Args:
        W: (m, n) waypoints of the plan (the spline's knots).
        validity: checks of the plan (clearance, scene); its aspect unused.
        aspects: the arm's aspect map or None.
        relax: (m − 1,) bools, one per waypoint segment (k: waypoint k → k+1):
            True where the segment crosses a singularity (σ_min may fall below
            the clearance there).
        want: expected sign changes per kind (None: no aspects).
    """
    path = JointPath(W)
    scene = validity.scene
    try:  # the spline may overshoot a waypoint near a joint limit
        check_path_within_qlim(path, validity.robot)
    except InfeasibleTrajectory as err:
        k = int(path.waypoint_index[err.segment])
        return Verdict(
            False, k, "limits", np.nan, np.nan, 0, {}, [], CHORD_BOUND, False
        )
    radii = np.asarray(scene.joint_radii, dtype=float)
    s, piece, sig_pad = _samples(path, radii, validity.L)
    Q = path.evaluate(s)[0]
    B = CHORD_BOUND
    margin_ok = "margin" in inspect.signature(scene.certify_path).parameters
    rep = scene.certify_path(Q, margin=B) if margin_ok else scene.certify_path(Q)
    validity.states_checked += rep.checks
    bad: tuple[int, str] | None = None
    if not rep.free:
        bad = (int(piece[rep.segment or 0]), "collision")
    sig = validity.sigmas(Q)
    validity.states_checked += s.size
    clear = validity.clearance + sig_pad
    relaxed = relax[path.waypoint_index[piece]]  # per chord
    # a chord is clear at once when the margin at its start covers its σ change
    rate = np.abs(np.diff(Q, axis=0)) @ validity.L
    easy = sig[:-1] - clear >= rate + 1e-12
    for k in np.flatnonzero(~easy & ~relaxed):
        if bad is not None:
            break
        if not validity.sigma_clear(Q[k], Q[k + 1], clear):
            bad = (int(piece[k]), "clearance")
    crossings: dict[str, int] = {}
    where: list[tuple[float, str, float]] = []
    if aspects is not None:
        # σ_min > 0 is certified on the other chords: factors can change sign
        # only on the relaxed ones, so only their samples (and the ends) count
        on = np.flatnonzero(relaxed)
        idx = np.unique(np.concatenate([[0, s.size - 1], on, on + 1]))
        F = sign_rows(np.array([aspects.factors(Q[i]) for i in idx]))
        change = F[1:] != F[:-1]
        crossings = {
            kind: int(c) for kind, c in zip(aspects.kinds, change.sum(0), strict=True)
        }
        for i, j in zip(*np.nonzero(change), strict=True):
            a, b = idx[i], idx[i + 1]
            where.append((float(s[b]), aspects.kinds[j], float(min(sig[a], sig[b]))))
        if bad is None and want is not None and crossings != want:
            first = int(idx[np.nonzero(change.any(1))[0][0]]) if change.any() else 0
            bad = (int(piece[min(first, piece.size - 1)]), "crossings")
    segment = None if bad is None else int(path.waypoint_index[bad[0]])
    return Verdict(
        ok=bad is None,
        segment=segment,
        reason="" if bad is None else bad[1],
        min_distance=float(rep.distance),
        min_sigma=float(sig.min()),
        samples=int(s.size),
        crossings=crossings,
        crossing_s=where,
        chord_bound=B,
        margin_certified=margin_ok,
    )


def refine(W: Array, relax: Array, segment: int) -> tuple[Array, Array]:
    """Insert the midpoints of waypoint segments ``segment − 1 .. segment + 1``.

    Returns the new waypoints and their per-segment ``relax`` flags (both
    halves of a split segment keep its flag).
    """
    out, flags = [W[0]], []
    for k in range(W.shape[0] - 1):
        if abs(k - segment) <= 1:
            out.append(0.5 * (W[k] + W[k + 1]))
            flags.append(relax[k])
        out.append(W[k + 1])
        flags.append(relax[k])
    return np.array(out), np.array(flags, dtype=bool)
