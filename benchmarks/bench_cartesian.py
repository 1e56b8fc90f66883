"""Benchmark: lin / circ / pick_and_place against their IK lower bound.

Run: ``.venv/bin/python benchmarks/bench_cartesian.py [--repeat 7]``

Every Cartesian motion solves one warm-started IK per path sample; that is the
work no implementation can skip. The lower bound of each case is timed in the
same run: the same number of warm-started ``planner.ik`` calls (``restarts=0``,
no closed-form seed, as the path follower calls it) on the same number of
poses of the same path, each starting from the previous solution. The rest of
the time is the sampling, the spline, its deviation check and the time
parameterisation (joint velocity, acceleration and torque limits).

Cases (UR5 of the catalog):

* ``lin 10 cm``: a 10 cm straight line (≈ 0.27 s of motion);
* ``circ``: an arc through a via point 5 cm aside, to 10 cm away;
* ``lin damp wrist``: a 4.9 cm line whose middle crosses the wrist singularity
  (θ5 from +0.31 to −0.31 rad), ``on_singularity="damp"``,
  ``max_deviation=0.02``;
* ``pick_and_place``: the demo poses of ``armtrack demo`` (two joint moves, four
  lines; its bound adds the two IK solves of the joint stages).

Floors (issue 14): lin ≤ 25 ms, lin damp ≤ 100 ms, pick_and_place ≤ 100 ms
(wall-clock medians on this machine); the ratio to the IK bound is reported,
and the CPU time of both (``time.process_time``: what the call itself costs
when other processes share the cores).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from armtrack.demo import pose
from planner import Task, circ, ik, lin, pick_and_place
from planner.cartesian import ArcPath, LinePath
from planner.tasks import offset_along_tool_z
from robots import models

Q0 = np.array([0.1, -1.47, 1.67, -1.47, -1.47, 0.1])
FLOORS = {"lin 10 cm": 25.0, "lin damp wrist": 100.0, "pick_and_place": 100.0}


def _ik_chain(robot, q0, poses) -> Callable[[], object]:
    """Warm-started IK along poses (the lower bound of a Cartesian motion)."""

    def run() -> object:
        q = q0
        for T in poses:
            q = ik(robot, T, q, restarts=0, analytic_seed=False).q
        return q

    return run


def _line_bound(robot, q0, T1, n: int) -> Callable[[], object]:
    P = LinePath(robot.fk(q0), T1).poses(np.linspace(0.0, 1.0, n))
    return _ik_chain(robot, q0, P[1:])


def cases(robot) -> dict[str, tuple[Callable[[], object], Callable[[], object]]]:
    """Return ``{name: (ours, lower bound)}``."""
    out = {}
    T0 = robot.fk(Q0)
    T1 = T0.copy()
    T1[:3, 3] += [0.10, 0.0, 0.0]
    n = lin(robot, Q0, T1).metadata["n_samples"]
    out["lin 10 cm"] = (lambda: lin(robot, Q0, T1), _line_bound(robot, Q0, T1, n))

    Tv = T0.copy()
    Tv[:3, 3] += [0.05, 0.05, 0.0]
    n = circ(robot, Q0, Tv, T1).metadata["n_samples"]
    P = ArcPath(T0, Tv, T1).poses(np.linspace(0.0, 1.0, n))
    out["circ"] = (lambda: circ(robot, Q0, Tv, T1), _ik_chain(robot, Q0, P[1:]))

    qa = Q0.copy()
    qa[3], qa[4] = -1.47, 0.31
    qb = qa.copy()
    qb[4] = -0.31
    Tb = robot.fk(qb)
    kw = {"on_singularity": "damp", "max_deviation": 0.02}
    n = lin(robot, qa, Tb, **kw).metadata["n_samples"]
    out["lin damp wrist"] = (
        lambda: lin(robot, qa, Tb, **kw),
        _line_bound(robot, qa, Tb, n),
    )
    out["pick_and_place"] = _pick_and_place(robot)
    return out


def _pick_and_place(robot) -> tuple[Callable[[], object], Callable[[], object]]:
    pick = pose((-0.50, 0.10, 0.15))
    place = pose((-0.25, -0.45, 0.15))
    q_start = robot.default_q.copy()
    up_pick = offset_along_tool_z(pick, -0.1)
    up_place = offset_along_tool_z(place, -0.1)
    # the stages as pick_and_place runs them, to count the samples of each line
    task = Task(robot, q_start)
    task.move_to(up_pick, "approach").lin(pick, "descend").lin(up_pick, "lift")
    task.move_to(up_place, "transfer").lin(place, "lower").lin(up_place, "retreat")
    parts = {p.segments[0].label: p for p in task.parts}
    chains = [
        _ik_chain(robot, q_start, [up_pick]),
        _ik_chain(robot, q_start, [up_place]),
    ]
    for label, target in (
        ("descend", pick),
        ("lift", up_pick),
        ("lower", place),
        ("retreat", up_place),
    ):
        p = parts[label]
        q0 = p.start_state[0]
        chains.append(_line_bound(robot, q0, target, p.metadata["n_samples"]))

    def bound() -> object:
        for c in chains:
            c()
        return None

    def ours() -> object:
        return pick_and_place(robot, pick, place, q_start=q_start, approach=0.1)

    return ours, bound


def _time_ms(fn: Callable[[], object], number: int) -> tuple[float, float]:
    """Return the wall-clock and CPU time of one call [ms] (mean of ``number``)."""
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(number):
        fn()
    w, c = time.perf_counter() - w0, time.process_time() - c0
    return w / number * 1e3, c / number * 1e3


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=7, help="timed calls per case")
    args = ap.parse_args()
    robot = models.ur5()
    print(
        f"{'case':<18} {'ours ms':>9} {'IK bound ms':>12} {'ratio':>7} "
        f"{'ours cpu ms':>12} {'bound cpu ms':>13}  floor"
    )
    for name, (ours, bound) in cases(robot).items():
        ours()
        bound()  # warm up
        # interleaved batches: both see the same CPU load (others share it)
        t_ours, t_bound = [], []
        for _ in range(args.repeat):
            t_ours.append(_time_ms(ours, 1))
            t_bound.append(_time_ms(bound, 3))
        mo, co = np.median(t_ours, axis=0)
        mb, cb = np.median(t_bound, axis=0)
        floor = FLOORS.get(name)
        verdict = "report"
        if floor is not None:
            verdict = f"<= {floor:g} ms " + ("ok" if mo <= floor else "MISSED")
        print(
            f"{name:<18} {mo:9.2f} {mb:12.3f} {mo / mb:7.1f} {co:12.2f} {cb:13.3f}"
            f"  {verdict}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
