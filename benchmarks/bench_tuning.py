"""Benchmark: controllers.tuning.design_pd against its 50 ms floor (issue 14).

In the same run: ``design_pd`` on the UR5 along a ptp reference (closed-form step
metrics, python-control margins), and the former path it replaced, python-control's
``step_response``/``step_info`` on 40 001 points per joint (6 joints), with the
same inertias. Reports the median ms per call over repetitions (the machine is
shared), the ratio, and the largest difference between the two paths' rise
times (the old path is quantised by its time grid).

    .venv/bin/python benchmarks/bench_tuning.py [--reps 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import control
import numpy as np

from controllers import tuning
from planner import ptp
from robots import models

FLOOR_MS = 50.0


def old_step_metrics(kp, kd, J):
    """The replaced path: python-control step_info on a 40 001-point response."""
    out = []
    for a, b, j in zip(kp, kd, J, strict=True):
        sys = control.tf([a], [j, b, a])
        T = np.linspace(0.0, 40.0 / np.sqrt(a / j), 40001)
        out.append(dict(control.step_info(sys, T=T)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--reps", type=int, default=5)
    args = ap.parse_args()
    robot = models.ur5()
    q0 = robot.default_q
    ref = ptp(robot, q0, q0 + np.array([0.5, -0.4, 0.6, 0.5, -0.5, 0.8]))
    design = tuning.design_pd(robot, ref, wn=20.0, zeta=0.8)
    ours, old = [], []
    for _ in range(args.reps):  # interleaved so both see the same load
        t0 = time.perf_counter()
        design = tuning.design_pd(robot, ref, wn=20.0, zeta=0.8)
        ours.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        legacy = old_step_metrics(design.kp, design.kd, design.inertia_max)
        old.append(time.perf_counter() - t0)
    ours_ms = statistics.median(ours) * 1e3
    old_ms = statistics.median(old) * 1e3
    drift = max(
        abs(a["RiseTime"] - b["RiseTime"]) / b["RiseTime"]
        for a, b in zip(design.step, legacy, strict=True)
    )
    print(f"ur5 design_pd (6 joints, wn = 20 rad/s, zeta = 0.8), {args.reps} reps")
    print(f"{'path':<52} {'ms/call':>9}")
    print(f"{'tuning.design_pd (closed-form steps + margins)':<52} {ours_ms:>9.2f}")
    print(f"{'python-control step_info, 40 001 points x 6 (old)':<52} {old_ms:>9.2f}")
    print(f"old / design_pd = {old_ms / ours_ms:.1f}x")
    print(f"rise time, closed form vs old path: max rel. difference {drift:.2e}")
    verdict = "PASS" if ours_ms <= FLOOR_MS else "FAIL"
    print(f"design_pd = {ours_ms:.2f} ms  (floor <= {FLOOR_MS:g} ms: {verdict})")


if __name__ == "__main__":
    main()
