"""``planner.plan``: collision-free, singularity-clear joint motion in a scene.

Phases (each timed in ``metadata["plan"]["time"]``):

1. **goal** — a pose goal becomes a configuration (:mod:`planner.plan.goal`:
   admissible IK solution, the start's aspect first, nearest to the start);
   both ends are checked (collision, clearance).
2. **aspects** — where start and goal differ in the sign of a singular factor
   (:mod:`planner.plan.aspects`), ``cross="refuse"`` raises; ``"allow"`` builds
   one short crossing segment that crosses each differing singularity exactly
   once, and the plan becomes two legs, each kept inside its aspect.
3. **search** — each leg: the straight segment if it is valid, else an OMPL
   search (:mod:`planner.plan.search`) with the lazy checks (sampled
   collisions, scaled σ bound); the greedy shortcut of its path under the same
   checks; then every kept segment is certified (collision and σ_min), where
   one fails the path's own segments are, and a refuted one is replaced by a
   certified sub-search.
4. **smoothing** — random shortcuts and a greedy pass accepted on the lazy
   checks; the segments they add stay pending, each remembering the piece of
   path it replaced (:mod:`planner.plan.deferred`).
5. **timing** — :func:`planner.through` (time-optimal along the spline through
   the waypoints; velocity, acceleration and torque limits, the torques of the
   scene's payload robot when something is attached).
6. **verification** — the spline the timed trajectory follows is certified
   (:mod:`planner.plan.verify`); where it fails, the pending segments there
   are certified (a refuted one replaced by the piece it had replaced) and the
   waypoints refined.
"""

from __future__ import annotations

import itertools
import time
import warnings
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.singularity import SINGULAR_THRESHOLD

from ..errors import (
    AspectCrossingRefused,
    NoPathFound,
    PlanningError,
    SingularityWarning,
)
from ..limits import Limits
from ..through import through
from ..trajectory import Trajectory
from .aspects import Aspects, sign_rows
from .deferred import PendingPath, deferred_smoothing
from .goal import choose_goal
from .inputs import PlanOptions, check_end, check_inputs, plan_options
from .search import search
from .smoothing import greedy_indices
from .validity import SEARCH_RATE_FACTOR, Validity
from .verify import Verdict, refine, verify

Array = NDArray[np.float64]

#: Refinement rounds of the verification before giving up.
MAX_REFINE = 8
#: Interior waypoints of a search clear ``STATE_MARGIN × clearance`` (the ends
#: only the clearance): room for the spline that rounds their corners.
STATE_MARGIN = 1.2
#: Time budget [s] of one leg's search when a crossing chain is tried (the next
#: candidate crossing gets its turn when it fails).
LEG_BUDGET = 1.0
#: Time budget [s] of the certified search that repairs one lazy segment.
REPAIR_BUDGET = 0.5
#: Crossing segments tried per factor when the factors are crossed one at a time.
STEP_CANDIDATES = 3
#: TOPP grid intervals of the timing (``planner.through``'s ``n_grid``).
N_GRID = 200


def _payload_robot(scene: Any, robot: Any) -> Any:
    """The robot whose dynamics the timing uses (with attached payloads).

    ``Scene.robot`` is the robot with the attached objects' masses appended
    (the input robot itself when nothing with mass is attached).
    """
    return scene.robot


class _Plan:
    """The mutable state of one plan call (phase times, counters, legs)."""

    def __init__(self, robot: Any, scene: Any, opts: PlanOptions):
        self.robot = robot
        self.scene = scene
        self.opts = opts
        self.t0 = time.perf_counter()
        self.deadline = self.t0 + opts.time_budget
        self.phase: dict[str, float] = {}
        self.aspects = Aspects.of(robot)
        self.base = Validity(robot, scene, opts.clearance)
        self.checkers: list[Validity] = [self.base]
        self.tried: list[str] = []

    def timed(self, name: str, t: float) -> None:
        self.phase[name] = self.phase.get(name, 0.0) + time.perf_counter() - t

    def leg(
        self, qa: Array, qb: Array, seed: int | None, cap: float = np.inf
    ) -> PendingPath:
        """Search one leg (direct segment or OMPL), certify it, shorten it.

        Lazy first: the search and its greedy shortcut accept motions on the
        sampled pre-check (and the σ walk with the scaled bound); then the
        path is certified segment by segment (:meth:`_repair`; a path that
        cannot be repaired is replaced by a certified search from the start),
        and shortened by shortcuts left pending
        (:func:`planner.plan.deferred.deferred_smoothing`).
        """
        t = time.perf_counter()
        clear = self.base.clearance
        v = Validity(self.robot, self.scene, clear)  # certified (collision and σ)
        lazy = Validity(self.robot, self.scene, clear, SEARCH_RATE_FACTOR, lazy=True)
        for x in (v, lazy):
            x.state_clearance = STATE_MARGIN * clear
            x.ends = (qa, qb)
        self.checkers += [v, lazy]
        budget = min(cap, self.deadline - time.perf_counter())
        res = search(lazy, qa, qb, self.opts.planner, budget, seed)
        self.timed("search", t)
        t = time.perf_counter()
        if res.waypoints is not None:
            W = res.waypoints
            keep = [0, len(W) - 1] if res.direct else greedy_indices(W, lazy)
            repaired = self._repair(W, keep, v, seed)
            if repaired is None:  # a segment end too close to certify from
                self.tried.append(f"certified {self.opts.planner} from the start")
                budget = self.deadline - time.perf_counter()
                res = search(v, qa, qb, self.opts.planner, budget, seed)
            else:
                res.waypoints = repaired
        self.timed("search", t)
        self.tried.append(
            f"{'direct segment' if res.direct else self.opts.planner} "
            f"({res.status}, {res.time:.3f} s)"
        )
        if res.waypoints is None:
            raise NoPathFound(
                f"no path found within time_budget={self.opts.time_budget:g} s; "
                f"tried: {'; '.join(self.tried)}",
                tried=list(self.tried),
                time_budget=self.opts.time_budget,
            )
        t = time.perf_counter()
        W = res.waypoints
        path = PendingPath.of(W)
        if not res.direct and W.shape[0] > 2:
            rng = np.random.default_rng(seed)
            path = deferred_smoothing(W, lazy, v, rng, deadline=self.deadline)
        self.timed("smoothing", t)
        return path

    def _repair(
        self, W: Array, keep: list[int], v: Validity, seed: int | None
    ) -> Array | None:
        """Certify the lazy path W shortened to ``W[keep]``; repair what fails.

        Each kept segment ``W[i] → W[j]`` (a lazy greedy shortcut) is certified;
        where it fails, the lazy path's own segments ``W[i..j]`` are, and a
        segment the certified checks refute is replaced by a certified search
        between its ends. The lazy checks sampled every segment for collisions
        already, so only the certified parts run here.
        """
        out = [W[:1]]
        for i, j in zip(keep[:-1], keep[1:], strict=True):
            if j > i + 1 and v.motion(W[i], W[j], precheck=False):
                out.append(W[j][None])
                continue
            for k in range(i, j):
                piece = self._certify(W[k], W[k + 1], v, seed)
                if piece is None:
                    return None
                out.append(piece)
        return np.vstack(out)

    def _certify(self, a: Array, b: Array, v: Validity, seed: int | None) -> Any:
        """The segment a→b if certified, else a certified path (without a), or None."""
        if v.motion(a, b, precheck=False):
            return b[None]
        self.tried.append(f"repair of a lazy {self.opts.planner} segment")
        budget = min(REPAIR_BUDGET, self.deadline - time.perf_counter())
        sub = search(v, a, b, self.opts.planner, budget, seed)
        return None if sub.waypoints is None else sub.waypoints[1:]


def _chains(P: _Plan, qs: Array, qg: Array, rng: np.random.Generator) -> Any:
    """Yield chains of crossing segments from the start's aspect to the goal's.

    First single segments crossing every differing singularity together (one
    per Newton seed that gives a free one); then one factor at a time (each
    order of the factors, up to ``STEP_CANDIDATES`` segments per factor), the
    segments joined by legs planned in the intermediate aspects.
    """
    assert P.aspects is not None
    base, A = P.base, P.aspects

    def accept(qa: Array, qb: Array) -> bool:
        if not all(P.robot.within_limits(q) for q in (qa, qb)):
            return False
        if base.scene.in_collision(qa) or base.scene.in_collision(qb):
            return False
        return bool(base.scene.check_motion(qa, qb))

    kinds = A.differing(qs, qg)
    for c in A.crossings(qs, qg, base.sigma, accept, base.clearance, rng):
        yield [c]
    P.tried.append(f"single segments crossing {', '.join(kinds)}")

    def one_at_a_time(q: Array, order: tuple[str, ...]) -> Any:
        if not order:
            yield []
            return
        found = A.crossings(
            q, qg, base.sigma, accept, base.clearance, rng, 40, [order[0]]
        )
        for c in itertools.islice(found, STEP_CANDIDATES):
            for rest in one_at_a_time(c.q_b, order[1:]):
                yield [c, *rest]

    for order in itertools.permutations(kinds) if len(kinds) > 1 else []:
        yield from one_at_a_time(qs, order)
        P.tried.append(f"crossings one at a time in the order {', '.join(order)}")


def _legs(
    P: _Plan, qs: Array, qg: Array, kinds: list[str], rng: np.random.Generator
) -> tuple[list[PendingPath], int]:
    """Plan the legs (and crossings); return their waypoints and the crossing count.

    With crossings, each candidate chain gets legs searched with at most
    ``LEG_BUDGET`` s each (an aspect cut in two by obstacles has no path to some
    crossings), the next candidate being tried when one fails.
    """
    seed = P.opts.seed
    if not kinds:
        return [P.leg(qs, qg, seed)], 0
    t = time.perf_counter()
    for chain in _chains(P, qs, qg, rng):
        P.timed("aspects", t)
        ends = [qs] + [x for c in chain for x in (c.q_a, c.q_b)] + [qg]
        try:
            parts = [
                P.leg(a, b, None if seed is None else seed + i, cap=LEG_BUDGET)
                for i, (a, b) in enumerate(zip(ends[::2], ends[1::2], strict=True))
            ]
        except NoPathFound:
            if time.perf_counter() >= P.deadline:
                raise
            t = time.perf_counter()
            continue
        return parts, len(chain)
    P.timed("aspects", t)
    raise NoPathFound(
        f"no collision-free way to cross the {', '.join(kinds)} singularity once "
        f"was found; tried: {'; '.join(P.tried)}",
        tried=list(P.tried),
        time_budget=P.opts.time_budget,
    )


def _resolve_near(path: PendingPath, relax: Array, k: int) -> Array | None:
    """Resolve the pending segments k − 1 .. k + 1 (the ones refine splits).

    Returns the new relax flags when a refuted one was replaced by its
    fallback (the path changed: verify again), else None (all certified).
    """
    for j in range(min(k + 1, len(path.pend) - 1), max(k - 1, 0) - 1, -1):
        m = len(path.pend)
        if not path.resolve(j):
            grown = len(path.pend) - m  # segment j became 1 + grown segments
            return np.concatenate([relax[:j], [relax[j]] * (1 + grown), relax[j + 1 :]])
    return None


def _verify_and_time(
    P: _Plan, path: PendingPath, relax: Array, want: dict[str, int] | None
) -> tuple[Trajectory, Verdict, int, Array, Array]:
    """Certify the spline through the path (refining it where needed), time it.

    The verification certifies the curve itself, so the path's pending
    segments (:mod:`planner.plan.deferred`) are resolved only next to where it
    fails, before that piece is refined.
    """
    rounds = 0
    for rounds in range(MAX_REFINE + 1):  # noqa: B007 - reported after the loop
        while True:
            t = time.perf_counter()
            verdict = verify(path.V, P.base, P.aspects, relax, want)
            P.timed("verification", t)
            k = verdict.segment or 0
            spliced = None if verdict.ok else _resolve_near(path, relax, k)
            if spliced is None:
                break
            relax = spliced
        if verdict.ok:
            break
        W, relax = refine(path.V, relax, k)
        pend: list[PendingPath | None] = []
        for j, p in enumerate(path.pend):  # split segments were resolved: certified
            pend += [None, None] if abs(j - k) <= 1 else [p]
        path = PendingPath(W, pend)
    else:
        raise PlanningError(
            f"the spline through the waypoints failed verification ({verdict.reason} "
            f"near waypoint segment {verdict.segment}) after {MAX_REFINE} "
            "refinements",
            reason=verdict.reason,
        )
    W = path.V
    t = time.perf_counter()
    traj = through(
        _payload_robot(P.scene, P.robot),
        W,
        P.opts.limits,
        n_grid=N_GRID,
        label="plan",
    )
    P.timed("timing", t)
    return traj, verdict, rounds, W, relax


def _crossing_report(P: _Plan, traj: Trajectory, relax: Array) -> list[dict[str, Any]]:
    """Where (time, configuration, σ_min) the timed trajectory crosses singularities.

    Only the crossing segments are scanned (elsewhere σ_min ≥ clearance is
    certified, so no factor changes sign), each at 100 times.
    """
    if P.aspects is None or not relax.any():
        return []
    wt = np.asarray(traj.waypoint_times)
    out = []
    for k in np.flatnonzero(relax):
        t = np.linspace(wt[k], wt[k + 1], 100)
        Q = traj.sample(t)[0]
        F = sign_rows(np.array([P.aspects.factors(q) for q in Q]))
        for i, j in zip(*np.nonzero(F[1:] != F[:-1]), strict=True):
            out.append(
                {
                    "kind": P.aspects.kinds[j],
                    "time": float(t[i + 1]),
                    "q": Q[i + 1].tolist(),
                    "sigma_min": min(P.base.sigma(Q[i]), P.base.sigma(Q[i + 1])),
                }
            )
    return out


def _path_length(W: Array) -> float:
    return float(np.sum(np.linalg.norm(np.diff(W, axis=0), axis=1)))


def plan(
    robot: Any,
    q_start: Any,
    goal: Any,
    scene: Any,
    *,
    planner: str = "RRTConnect",
    time_budget: float = 5.0,
    clearance: float = SINGULAR_THRESHOLD,
    cross: str = "allow",
    seed: int | None = None,
    limits: Limits | None = None,
) -> Trajectory:
    """Plan a collision-free, singularity-clear, time-optimal motion in a scene.

    Args:
        robot: the :class:`robots.Robot` (the one the scene was built for).
        q_start: (n,) start configuration [rad or m], at rest.
        goal: (n,) goal configuration, or a 4x4 tool pose ``T_world_tool``
            (then IK picks the configuration, see :mod:`planner.plan.goal`).
        scene: a :class:`robots.Scene` of ``robot``.
        planner: OMPL geometric planner name (``"RRTConnect"``, ``"RRTstar"``,
            ``"PRM"``, ... see ``planner.plan.search.PLANNERS``).
        time_budget: wall-time budget of the search [s] (> 0).
        clearance: σ_min of the tool Jacobian every configuration must keep
            (≥ 0; default ``robots.singularity.SINGULAR_THRESHOLD``).
        cross: where start and goal lie in different aspects: ``"allow"`` crosses
            each separating singularity exactly once (σ_min may fall below the
            clearance only on that short segment; a :class:`SingularityWarning`
            and ``metadata["plan"]["crossings"]`` report it); ``"refuse"``
            raises :class:`AspectCrossingRefused`.
        seed: seed of OMPL and of the IK restarts (same seed, same result).
        limits: velocity/acceleration/torque limits (None: the robot's).

    Returns:
        The timed :class:`Trajectory`; ``metadata["plan"]`` holds ``planner``,
        ``time`` (seconds per phase and ``total``), ``states_checked``,
        ``motions_checked``, ``path_length`` [rad], ``waypoints``,
        ``min_distance`` [m], ``min_sigma``, ``crossings`` (list of dicts:
        ``kind``, ``time`` [s], ``q``, ``sigma_min``), ``goal`` (IK report for a
        pose goal) and ``refinements``.

    Raises:
        InvalidArgument: bad input (names the argument).
        EndpointInCollision: start or goal in collision (names the pairs).
        EndpointNearSingularity: start or goal with σ_min below the clearance
            (names σ_min and the kind).
        GoalUnreachable: a pose goal without an admissible IK solution.
        AspectCrossingRefused: ``cross="refuse"`` and the aspects differ
            (names the kinds).
        NoPathFound: nothing found within the budget (says what was tried).
    """
    qs, g, is_pose = check_inputs(robot, q_start, goal, scene)
    opts = plan_options(planner, time_budget, clearance, cross, seed, limits)
    P = _Plan(robot, scene, opts)
    rng = np.random.default_rng(seed)
    t = time.perf_counter()
    check_end(robot, qs, "start", P.base)
    goal_report = None
    if is_pose:
        qg, goal_report = choose_goal(robot, g, qs, P.base, P.aspects, rng)
    else:
        qg = g
    check_end(robot, qg, "goal", P.base)
    P.timed("goal", t)
    kinds = [] if P.aspects is None else P.aspects.differing(qs, qg)
    if kinds and cross == "refuse":
        raise AspectCrossingRefused(
            "start and goal lie in different aspects: the sign of the "
            f"{', '.join(kinds)} factor of det J differs, so every path between "
            "them crosses that singularity (cross='refuse')",
            kinds=kinds,
        )
    parts, _ = _legs(P, qs, qg, kinds, rng)
    path = PendingPath.join(parts)
    relax = np.zeros(path.V.shape[0] - 1, dtype=bool)
    for i in np.cumsum([p.V.shape[0] for p in parts[:-1]]):
        relax[i - 1] = True  # the segment from one leg's end to the next's start
    want = None if P.aspects is None else {k: int(k in kinds) for k in P.aspects.kinds}
    traj, verdict, rounds, W, relax = _verify_and_time(P, path, relax, want)
    crossings = _crossing_report(P, traj, relax)
    P.phase["total"] = time.perf_counter() - P.t0
    meta = {
        "planner": planner,
        "time": dict(P.phase),
        "states_checked": sum(v.states_checked for v in P.checkers),
        "motions_checked": sum(v.motions_checked for v in P.checkers),
        "path_length": _path_length(W),
        "waypoints": int(W.shape[0]),
        "min_distance": verdict.min_distance,
        "min_sigma": verdict.min_sigma,
        "clearance": float(clearance),
        "crossings": crossings,
        "sign_changes": verdict.crossings,
        "goal": goal_report,
        "refinements": rounds,
        "verified_samples": verdict.samples,
        "chord_bound": verdict.chord_bound,
        "margin_certified": verdict.margin_certified,
    }
    if crossings:
        where = ", ".join(f"{c['kind']} at t={c['time']:.3f} s" for c in crossings)
        warnings.warn(
            f"plan crosses a singularity once per differing aspect factor ({where}; "
            f"smallest sigma_min {verdict.min_sigma:.3g})",
            SingularityWarning,
            stacklevel=2,
        )
    md = dict(traj.metadata)
    md["plan"] = meta
    return traj.with_labels(metadata=md)
