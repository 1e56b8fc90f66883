"""Benchmark: simulate + ComputedTorque on ur5 against a raw pinocchio loop.

Both run in the same process on the same reference (1 kHz, 2 s): the raw loop is
RNEA computed torque + ABA + semi-implicit Euler written inline. Reports the
median µs per step over repetitions (the machine is shared) and the ratio.
Floor: ratio <= 2.0.

    .venv/bin/python benchmarks/bench_control.py [--reps 7] [--seconds 2]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import pinocchio as pin

from controllers import ComputedTorque, Quintic, simulate
from robots import models


def raw_loop(robot, ref, dt, kp, kd):
    m = int(np.floor(ref.duration / dt + 1e-9)) + 1
    t = np.arange(m) * dt
    QR, QDR, QDDR = ref.sample(t)
    model = robot.model
    d_ctrl, d_plant = model.createData(), model.createData()
    q, qd = QR[0].copy(), QDR[0].copy()
    Q = np.empty((m, robot.n))
    TAU = np.empty((m, robot.n))
    t0 = time.perf_counter()
    for k in range(m):
        tau = pin.rnea(
            model, d_ctrl, q, qd, QDDR[k] + kd * (QDR[k] - qd) + kp * (QR[k] - q)
        )
        Q[k] = q
        TAU[k] = tau
        qd += dt * pin.aba(model, d_plant, q, qd, tau)
        q += dt * qd
    el = time.perf_counter() - t0
    return el / m, np.sqrt(np.mean((QR - Q) ** 2))


def ours(robot, ref, dt, kp, kd):
    ctrl = ComputedTorque(robot, kp, kd)
    t0 = time.perf_counter()
    res = simulate(robot, ctrl, ref, dt=dt)
    el = time.perf_counter() - t0
    return el / len(res.t), res.rms_error


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--seconds", type=float, default=2.0)
    args = ap.parse_args()
    robot = models.ur5()
    q0 = robot.default_q
    ref = Quintic(q0, q0 + np.array([0.5, -0.4, 0.6, 0.5, -0.5, 0.8]), args.seconds)
    dt, kp, kd = 1e-3, np.full(6, 100.0), np.full(6, 20.0)
    raw_t, ours_t = [], []
    for _ in range(args.reps):  # interleaved so both see the same load
        r, rms_raw = raw_loop(robot, ref, dt, kp, kd)
        o, rms_ours = ours(robot, ref, dt, kp, kd)
        raw_t.append(r)
        ours_t.append(o)
    raw_us = statistics.median(raw_t) * 1e6
    ours_us = statistics.median(ours_t) * 1e6
    steps = int(np.floor(args.seconds / dt + 1e-9)) + 1
    print(
        f"ur5 computed torque, dt = {dt:g} s, {steps} steps, {args.reps} reps (median)"
    )
    w = 42
    print(f"{'loop':<{w}} {'us/step':>9} {'rms error [rad]':>16}")
    name_raw = "raw pinocchio (RNEA + ABA + Euler inline)"
    name_ours = "controllers.simulate + ComputedTorque"
    print(f"{name_raw:<{w}} {raw_us:>9.2f} {rms_raw:>16.3e}")
    print(f"{name_ours:<{w}} {ours_us:>9.2f} {rms_ours:>16.3e}")
    ratio = ours_us / raw_us
    verdict = "PASS" if ratio <= 2.0 else "FAIL"
    print(f"ratio simulate / raw = {ratio:.2f}  (floor <= 2.0: {verdict})")
    # includes setup (reference sampling, result metrics, tool error) in "ours"


if __name__ == "__main__":
    main()
