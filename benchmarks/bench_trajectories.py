"""Benchmark: planner.through vs toppra (TOPP-RA) and planner.ptp vs raw ruckig.

Run: ``.venv/bin/python benchmarks/bench_trajectories.py [--paths 20] [--seed 0]``

* 6-DOF ur5 paths of 10 random waypoints with per-joint velocity and
  acceleration limits. toppra (``toppra.SplineInterpolator`` on the same
  chord-length parameter, clamped ends = zero end velocity, like ours) and
  ``planner.through`` run on the same waypoints and limits in the same process.
  Compute time is the median of repeated calls (others share the CPU); the
  overshoot of every limit is measured on 10 kHz samples of each trajectory.
* ``through(..., jerk_limited=True)`` and "stop at every waypoint with ruckig"
  durations are reported against toppra's.
* Torque-limited: 8 ur5 waypoints, velocity, acceleration and torque limits.
  toppra gets a ``JointTorqueConstraint`` on pinocchio's RNEA of the same robot
  (its ``Interpolation`` discretisation, its default gridpoints) next to the same
  velocity and acceleration constraints; ``planner.through`` the same limits.
  Both are timed interleaved in the same run; the torque overshoot of both is
  measured with RNEA on the same 10 kHz sampling.
* ``ptp`` against raw ruckig per call: raw = building the InputParameter, a
  Trajectory and calculating (fresh objects, and with reused Ruckig/Input objects).

Floors: through duration <= 1.02x toppra's, overshoot <= 1e-3 relative (issue
4); through compute time <= 0.15x toppra's with velocity and acceleration
limits, <= 0.3x with torque limits, torque limits held (issue 14); ptp overhead
<= 2x raw ruckig.
"""

from __future__ import annotations

import argparse
import logging
import time

import numpy as np
import pinocchio as pin
import ruckig
import toppra
import toppra.algorithm as talgo
import toppra.constraint as tcons

from planner import Limits, ptp, through
from robots import models

logging.getLogger("toppra").setLevel(logging.ERROR)

V = np.array([3.0, 2.5, 3.0, 3.5, 3.5, 4.0])
A = np.array([15.0, 12.0, 15.0, 20.0, 20.0, 25.0])
J = np.array([150.0, 120.0, 150.0, 200.0, 200.0, 250.0])


def median_time(fn, reps: int) -> tuple[float, object]:
    ts, out = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)), out


def run_toppra(W: np.ndarray):
    ss = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])
    path = toppra.SplineInterpolator(ss, W, bc_type="clamped")
    pc_v = tcons.JointVelocityConstraint(np.column_stack([-V, V]))
    pc_a = tcons.JointAccelerationConstraint(np.column_stack([-A, A]))
    inst = talgo.TOPPRA([pc_v, pc_a], path, parametrizer="ParametrizeConstAccel")
    return inst.compute_trajectory(0, 0)


def interleaved(fn_a, fn_b, reps: int) -> tuple[float, float, object, object]:
    """Median times of ``fn_a`` and ``fn_b`` called alternately (and results)."""
    ta, tb = [], []
    out_a = out_b = None
    for _ in range(reps):
        t, out_a = median_time(fn_a, 1)
        ta.append(t)
        t, out_b = median_time(fn_b, 1)
        tb.append(t)
    return float(np.median(ta)), float(np.median(tb)), out_a, out_b


def row_head(jt, traj, t_top: float, t_our: float) -> tuple[float, ...]:
    """Durations, their ratio, times [ms] and their ratio."""
    return (
        jt.duration,
        traj.duration,
        traj.duration / jt.duration,
        t_top * 1e3,
        t_our * 1e3,
        t_our / t_top,
    )


def overshoot(qd: np.ndarray, qdd: np.ndarray) -> float:
    return float(max((np.abs(qd) / V).max(), (np.abs(qdd) / A).max()) - 1.0)


def stop_and_go(robot, W: np.ndarray, lim: Limits) -> float:
    return sum(
        ptp(robot, a, b, lim).duration for a, b in zip(W[:-1], W[1:], strict=False)
    )


def bench_through(n_paths: int, seed: int, reps: int) -> dict[str, np.ndarray]:
    robot = models.ur5()
    rng = np.random.default_rng(seed)
    lim = Limits(velocity=V, acceleration=A, jerk=J, torque=np.inf)
    rows = []
    print(
        f"{'path':>4} {'toppra s':>9} {'ours s':>9} {'dur ratio':>9} "
        f"{'toppra ms':>9} {'ours ms':>8} {'time ratio':>10} {'toppra over':>11} "
        f"{'ours over':>10} {'jerk/toppra':>11} {'stop/toppra':>11}"
    )
    run_toppra(rng.uniform(-2, 2, (10, 6)))  # warm-up (imports, JIT caches)
    through(robot, rng.uniform(-2, 2, (10, 6)), lim)
    for k in range(n_paths):
        W = rng.uniform(-2.0, 2.0, (10, 6))
        # interleave the two so that load changes hit both alike
        t_top, t_our, jt, traj = interleaved(
            lambda W=W: run_toppra(W), lambda W=W: through(robot, W, lim), reps
        )
        ts = np.linspace(0.0, jt.duration, int(jt.duration * 10000) + 1)
        over_t = overshoot(jt(ts, 1), jt(ts, 2))
        ts = np.linspace(0.0, traj.duration, int(traj.duration * 10000) + 1)
        _, qd, qdd = traj.sample(ts)
        over_o = overshoot(qd, qdd)
        jerk = through(robot, W, lim, jerk_limited=True)
        stop = stop_and_go(robot, W, lim)
        row = (
            *row_head(jt, traj, t_top, t_our),
            over_t,
            over_o,
            jerk.duration / jt.duration,
            stop / jt.duration,
        )
        rows.append(row)
        print(
            f"{k:>4} {row[0]:>9.4f} {row[1]:>9.4f} {row[2]:>9.4f} {row[3]:>9.2f} "
            f"{row[4]:>8.2f} {row[5]:>10.3f} {row[6]:>11.2e} {row[7]:>10.2e} "
            f"{row[8]:>11.4f} {row[9]:>11.4f}"
        )
    R = np.array(rows)
    print()
    print("summary over", n_paths, "paths (median / worst):")
    print(
        f"  through duration / toppra : {np.median(R[:, 2]):.4f} / "
        f"{R[:, 2].max():.4f}   (floor <= 1.02)"
    )
    print(
        f"  through time / toppra     : {np.median(R[:, 5]):.3f} / "
        f"{R[:, 5].max():.3f}   (floor <= 0.15)  "
        f"[{np.median(R[:, 4]):.2f} ms vs {np.median(R[:, 3]):.2f} ms]"
    )
    print(
        f"  overshoot ours (10 kHz)   : {np.median(R[:, 7]):.2e} / "
        f"{R[:, 7].max():.2e}   (floor <= 1e-3)"
    )
    print(
        f"  overshoot toppra (10 kHz) : {np.median(R[:, 6]):.2e} / {R[:, 6].max():.2e}"
    )
    print(
        f"  jerk-limited / toppra     : {np.median(R[:, 8]):.4f} / {R[:, 8].max():.4f}"
    )
    print(
        f"  stop at waypoints / toppra: {np.median(R[:, 9]):.4f} / {R[:, 9].max():.4f}"
    )
    return {"rows": R}


TAU = np.array([60.0, 60.0, 30.0, 6.0, 6.0, 6.0])  # binds on these paths
V_TAU, A_TAU = 3.0, 30.0


def torque_waypoints(rng: np.random.Generator) -> np.ndarray:
    """8 ur5 waypoints with the shoulder where gravity stays below TAU."""
    W = rng.uniform(-2.0, 2.0, (8, 6))
    W[:, 1] = rng.uniform(-2.5, -0.6, 8)
    return W


def run_toppra_torque(W: np.ndarray, model, data):
    ss = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])
    path = toppra.SplineInterpolator(ss, W, bc_type="clamped")
    n = W.shape[1]
    v, a = np.full(n, V_TAU), np.full(n, A_TAU)
    pc_v = tcons.JointVelocityConstraint(np.column_stack([-v, v]))
    pc_a = tcons.JointAccelerationConstraint(np.column_stack([-a, a]))
    pc_t = tcons.JointTorqueConstraint(
        lambda q, qd, qdd: pin.rnea(model, data, q, qd, qdd),
        np.column_stack([-TAU, TAU]),
        np.zeros(n),
        discretization_scheme=tcons.DiscretizationType.Interpolation,
    )
    inst = talgo.TOPPRA([pc_v, pc_a, pc_t], path, parametrizer="ParametrizeConstAccel")
    return inst.compute_trajectory(0, 0)


def torque_overshoot(pool, q, qd, qdd) -> float:
    tau = np.empty((q.shape[1], q.shape[0]), order="F")
    pin.rneaInParallel(
        1,
        pool,
        np.asfortranarray(q.T),
        np.asfortranarray(qd.T),
        np.asfortranarray(qdd.T),
        tau,
    )
    return float((np.abs(tau.T) / TAU).max() - 1.0)


def bench_torque(n_paths: int, seed: int, reps: int) -> None:
    robot = models.ur5()
    model, data = robot.model, robot.model.createData()
    pool = pin.ModelPool(model, 1)
    lim = Limits(velocity=V_TAU, acceleration=A_TAU, torque=TAU)
    rng = np.random.default_rng(seed + 2)
    W0 = torque_waypoints(rng)
    run_toppra_torque(W0, model, data)  # warm-up
    through(robot, W0, lim)
    print()
    print(
        "torque-limited through vs TOPP-RA + JointTorqueConstraint (pinocchio "
        "RNEA), 8 ur5 waypoints"
    )
    print(
        f"{'path':>4} {'toppra s':>9} {'ours s':>9} {'dur ratio':>9} "
        f"{'toppra ms':>9} {'ours ms':>8} {'time ratio':>10} {'toppra tau over':>15} "
        f"{'ours tau over':>13}"
    )
    rows = []
    k = 0
    while len(rows) < n_paths and k < 5 * n_paths:
        k += 1
        W = torque_waypoints(rng)
        try:
            through(robot, W, lim)
        except ValueError:
            continue  # gravity above a torque limit somewhere: draw again
        t_top, t_our, jt, traj = interleaved(
            lambda W=W: run_toppra_torque(W, model, data),
            lambda W=W: through(robot, W, lim),
            reps,
        )
        ts = np.linspace(0.0, jt.duration, int(jt.duration * 10000) + 1)
        over_t = torque_overshoot(pool, jt(ts), jt(ts, 1), jt(ts, 2))
        ts = np.linspace(0.0, traj.duration, int(traj.duration * 10000) + 1)
        over_o = torque_overshoot(pool, *traj.sample(ts))
        row = (*row_head(jt, traj, t_top, t_our), over_t, over_o)
        rows.append(row)
        print(
            f"{len(rows) - 1:>4} {row[0]:>9.4f} {row[1]:>9.4f} {row[2]:>9.4f} "
            f"{row[3]:>9.2f} {row[4]:>8.2f} {row[5]:>10.3f} {row[6]:>15.2e} "
            f"{row[7]:>13.2e}"
        )
    R = np.array(rows)
    print()
    print(f"torque summary over {len(rows)} paths (median / worst):")
    print(
        f"  torque through duration / toppra : {np.median(R[:, 2]):.4f} / "
        f"{R[:, 2].max():.4f}   (report)"
    )
    print(
        f"  torque through time / toppra     : {np.median(R[:, 5]):.3f} / "
        f"{R[:, 5].max():.3f}   (floor <= 0.3)  "
        f"[{np.median(R[:, 4]):.2f} ms vs {np.median(R[:, 3]):.2f} ms]"
    )
    print(
        f"  torque overshoot ours (10 kHz)   : {np.median(R[:, 7]):.2e} / "
        f"{R[:, 7].max():.2e}   (floor <= 1e-6)"
    )
    print(
        f"  torque overshoot toppra (10 kHz) : {np.median(R[:, 6]):.2e} / "
        f"{R[:, 6].max():.2e}"
    )


def bench_ptp(n_pairs: int, seed: int, reps: int) -> None:
    robot = models.ur5()
    n = robot.n
    rng = np.random.default_rng(seed + 1)
    Q0 = rng.uniform(-2.0, 2.0, (n_pairs, n))
    Q1 = rng.uniform(-2.0, 2.0, (n_pairs, n))
    vl, al, jl = robot.vlim, robot.alim, robot.jlim
    zeros = [0.0] * n

    def fill(inp, a, b):  # the same settings for both raw variants
        inp.current_position, inp.target_position = a, b
        inp.current_velocity = inp.current_acceleration = zeros
        inp.target_velocity = inp.target_acceleration = zeros
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = vl, al, jl

    def raw_fresh():
        for a, b in zip(Q0, Q1, strict=False):
            inp = ruckig.InputParameter(n)
            fill(inp, a, b)
            tr = ruckig.Trajectory(n)
            ruckig.Ruckig(n).calculate(inp, tr)

    otg, inp0 = ruckig.Ruckig(n), ruckig.InputParameter(n)

    def raw_reused():
        for a, b in zip(Q0, Q1, strict=False):
            fill(inp0, a, b)
            tr = ruckig.Trajectory(n)
            otg.calculate(inp0, tr)

    def ours():
        for a, b in zip(Q0, Q1, strict=False):
            ptp(robot, a, b)

    # duration equality on the same pairs
    same = all(
        ptp(robot, a, b).duration == _raw_duration(a, b, vl, al, jl)
        for a, b in zip(Q0[:50], Q1[:50], strict=False)
    )
    t_f = median_time(raw_fresh, reps)[0] / n_pairs
    t_r = median_time(raw_reused, reps)[0] / n_pairs
    t_o = median_time(ours, reps)[0] / n_pairs
    t_s = (
        median_time(
            lambda: [
                ptp(robot, a, b).sample(0.5) for a, b in zip(Q0, Q1, strict=False)
            ],
            reps,
        )[0]
        / n_pairs
    )
    print()
    print(f"ptp vs raw ruckig ({n_pairs} ur5 pairs, median of {reps} runs, per call):")
    print(f"  raw ruckig (fresh objects)  : {t_f * 1e6:7.2f} us")
    print(f"  raw ruckig (reused objects) : {t_r * 1e6:7.2f} us")
    print(
        f"  planner.ptp                 : {t_o * 1e6:7.2f} us   overhead "
        f"{t_o / t_f:.2f}x fresh, {t_o / t_r:.2f}x reused   (floor <= 2x)"
    )
    print(f"  planner.ptp + first sample  : {t_s * 1e6:7.2f} us")
    print(f"  durations identical to raw ruckig: {same}")


def _raw_duration(a, b, vl, al, jl) -> float:
    n = a.size
    inp = ruckig.InputParameter(n)
    inp.current_position = a
    inp.target_position = b
    inp.max_velocity = vl
    inp.max_acceleration = al
    inp.max_jerk = jl
    tr = ruckig.Trajectory(n)
    ruckig.Ruckig(n).calculate(inp, tr)
    return tr.duration


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paths", type=int, default=20)
    ap.add_argument("--torque-paths", type=int, default=8)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    t0 = time.perf_counter()
    bench_through(args.paths, args.seed, args.reps)
    bench_torque(args.torque_paths, args.seed, args.reps)
    bench_ptp(500, args.seed, args.reps)
    print(f"\ntotal benchmark time {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
