"""IK on the Panda loaded from its URDF: armtrack ``ik`` vs Robotics Toolbox ``ik_LM``.

Run: .venv/bin/python benchmarks/bench_urdf_ik.py [--n 1000] [--seed 2024]

The robot is example-robot-data's ``panda.urdf`` with its SRDF group "arm" (the
fingers locked), tip frame ``panda_hand_tcp``. RTB reads the same file (its
``package://`` paths made absolute in a temporary copy) with the end link
``panda_hand_tcp``; both models are checked to agree on FK first. Targets are
``fk(q)`` of seeded uniform random configurations, each solver starting from the
same random ``q0``. A success counts only if FK of the result is within 1e-5 m and
1e-4 rad of the target and inside the joint limits. Prints the success rate,
median/p95 time per solve and the ratio of the medians.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
import warnings
from importlib.metadata import distribution

import numpy as np

from planner import ik
from robots import from_urdf

POS_OK, ROT_OK = 1e-5, 1e-4


def share_dir():
    return str(distribution("example-robot-data").locate_file("cmeel.prefix/share"))


def robot_file(relative):
    return os.path.join(share_dir(), "example-robot-data", "robots", relative)


def ok(robot, q, T):
    F = robot.fk(q)
    R = T[:3, :3] @ F[:3, :3].T
    ang = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    return (
        np.linalg.norm(F[:3, 3] - T[:3, 3]) <= POS_OK
        and ang <= ROT_OK
        and robot.within_limits(q, 1e-12)
    )


def rtb_ets(path):
    try:
        import roboticstoolbox as rtb
    except ImportError:
        return None
    text = open(path, encoding="utf-8").read().replace("package://", share_dir() + "/")
    tmp = os.path.join(tempfile.mkdtemp(), "panda.urdf")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return rtb.Robot.URDF(tmp).ets(end="panda_hand_tcp")


def bench(name, solve, robot, pairs):
    times, good = [], 0
    for i, (T, q0) in enumerate(pairs):
        t0 = time.perf_counter()
        q, claimed = solve(T, q0, i)
        times.append(time.perf_counter() - t0)
        good += bool(claimed) and ok(robot, q, T)
    t = np.array(times) * 1e6
    rate = 100.0 * good / len(pairs)
    print(
        f"{name:<14}{rate:>9.2f}{len(pairs) - good:>9d}{np.median(t):>10.1f}"
        f"{np.percentile(t, 95):>10.1f}"
    )
    return np.median(t)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument(
        "--q0",
        choices=("random", "default"),
        default="random",
        help="armtrack's start: the random q0 (as RTB) or its default (q0=None)",
    )
    args = ap.parse_args()
    path = robot_file("panda_description/urdf/panda.urdf")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = from_urdf(
            path,
            joints="arm",
            srdf=robot_file("panda_description/srdf/panda.srdf"),
            package_dirs=[share_dir()],
        )
    rng = np.random.default_rng(args.seed)
    pairs = [
        (robot.fk(robot.random_q(rng)), robot.random_q(rng)) for _ in range(args.n)
    ]
    print(
        f"panda from URDF (tip {robot.tip_frame}), {args.n} random targets, "
        f"seed {args.seed}, armtrack q0: {args.q0}"
    )
    print(f"{'solver':<14}{'success%':>9}{'failed':>9}{'med us':>10}{'p95 us':>10}")

    def ours(T, q0, i):
        r = ik(robot, T, q0 if args.q0 == "random" else None, seed=i, restarts=10)
        return r.q, r.success

    med = bench("armtrack ik", ours, robot, pairs)
    ets = rtb_ets(path)
    if ets is None:
        print("RTB not installed: no baseline")
        return
    q = robot.random_q(0)
    assert np.abs(ets.fkine(q).A - robot.fk(q)).max() < 1e-9, "RTB FK differs"

    def rtb(T, q0, i):
        s = ets.ik_LM(T, q0=q0, ilimit=30, slimit=11, tol=1e-12)
        return np.asarray(s.q, dtype=float), s.success

    med_rtb = bench("RTB ik_LM", rtb, robot, pairs)
    print(f"median time ratio armtrack / RTB: {med / med_rtb:.2f}")


if __name__ == "__main__":
    main()
