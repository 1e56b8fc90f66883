"""IK benchmark: armtrack.planner.ik vs Robotics Toolbox ik_LM and pinocchio's CLIK.

Run: .venv/bin/python benchmarks/bench_ik.py [--n 200] [--n-panda 1000] [--n-clik 40]
     .venv/bin/python benchmarks/bench_ik.py --robustness 10000 [--robot panda]
Times our code and the baselines in the same run on the same seeded targets
(``--n`` per set for the 6-DOF arms, ``--n-panda`` for the panda: with 1000
targets a success floor of 99.9 % means at most one failure, so it is
measurable; with 200 a single failure is 99.5 %);
prints success rate, median/p95 time per solve (restarts included), median
iterations, limit violations, false successes and the median ratio to RTB.
A success counts only if an FK check of the result is within 1e-5 m and 1e-4 rad.

``--robustness N`` measures success only, on FRESH targets (seeds other than the
benchmark's 2024): N random and N // 5 near-singular targets (restarts=10, the
restart seed differs from the benchmark's too), and prints the failure counts,
false successes and limit violations.
"""

import argparse
import math
import time

import numpy as np
import pinocchio as pin

from planner import ik
from robots import models

POS_OK, ROT_OK = 1e-5, 1e-4


def fk_ok(robot, q, T):
    F = robot.fk(q)
    dp = np.linalg.norm(F[:3, 3] - T[:3, 3])
    R = T[:3, :3] @ F[:3, :3].T
    ang = math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2)))
    return dp <= POS_OK and ang <= ROT_OK


def in_limits(robot, q):
    lim = robot.qlim
    return bool(np.all(q >= lim[:, 0] - 1e-12) and np.all(q <= lim[:, 1] + 1e-12))


def target_sets(robot, n, rng):
    sets = {}
    qs = [robot.random_q(rng) for _ in range(n)]
    sets["random"] = [(q, robot.random_q(rng)) for q in qs]
    near = []
    for i in range(n):
        q = robot.random_q(rng)
        if robot.n == 6:
            kind = i % 3
            if kind == 0:
                q[4] = rng.uniform(-0.02, 0.02)
            elif kind == 1:
                q[2] = rng.uniform(-0.02, 0.02)
            else:
                a2, a3 = robot.links[1].a, robot.links[2].a
                q[1] = math.atan2(a2 + a3 * math.cos(q[2]), a3 * math.sin(q[2]))
                q[1] += rng.uniform(-0.02, 0.02)
        else:  # panda: wrist-type (q6 near its alignment) and stretched elbow
            if i % 2:
                q[5] = rng.uniform(-0.0175, 0.02)
            else:
                q[3] = rng.uniform(-0.09, -0.0698)
        near.append(
            (np.clip(q, robot.qlim[:, 0], robot.qlim[:, 1]), robot.random_q(rng))
        )
    sets["near-singular"] = near
    local = []
    for _ in range(n):
        q = robot.random_q(rng)
        q0 = np.clip(
            q + rng.normal(0, 0.1, robot.n), robot.qlim[:, 0], robot.qlim[:, 1]
        )
        local.append((q, q0))
    sets["local"] = local
    return sets


def rtb_robot(robot):
    try:
        from roboticstoolbox import DHRobot, RevoluteDH, RevoluteMDH
        from spatialmath import SE3
    except ImportError:
        return None
    if robot.convention == "standard":
        links = [
            RevoluteDH(a=L.a, alpha=L.alpha, d=L.d, qlim=list(L.qlim))
            for L in robot.links
        ]
        R = DHRobot(links, name=robot.name)
    else:
        links = [
            RevoluteMDH(a=L.a, alpha=L.alpha, d=L.d, qlim=list(L.qlim))
            for L in robot.links
        ]
        R = DHRobot(links, name=robot.name, tool=SE3(robot.tool))
    ets = R.ets()
    q = robot.random_q(0)
    if np.abs(ets.fkine(q).A - robot.fk(q)).max() > 1e-9:
        print(f"  (RTB model of {robot.name} does not match our FK; skipped)")
        return None
    return ets


def clik(robot, T, q0, eps=1e-4, it_max=1000, dt=1e-1, damp=1e-12):
    """Pinocchio's documented CLIK example (inverse-kinematics.py), tool frame."""
    model, data, fid = robot.model, robot.data, robot.tool_frame_id
    oMdes = pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())
    q = q0.copy()
    for i in range(it_max):
        pin.forwardKinematics(model, data, q)
        iMd = pin.updateFramePlacement(model, data, fid).actInv(oMdes)
        err = pin.log(iMd).vector
        if np.linalg.norm(err) < eps:
            return q, i
        J = pin.computeFrameJacobian(model, data, q, fid)
        J = -np.dot(pin.Jlog6(iMd.inverse()), J)
        v = -J.T.dot(np.linalg.solve(J.dot(J.T) + damp * np.eye(6), err))
        q = pin.integrate(model, q, v * dt)
    return q, it_max


def run(solver, robot, pairs):
    times, its, ok, viol, false_succ = [], [], 0, 0, 0
    for i, (q_true, q0) in enumerate(pairs):
        T = robot.fk(q_true)
        t0 = time.perf_counter()
        q, claimed, it = solver(T, q0, i)
        times.append(time.perf_counter() - t0)
        good = fk_ok(robot, q, T)
        lim = in_limits(robot, q)
        viol += not lim
        false_succ += bool(claimed) and not good
        ok += bool(claimed) and good and lim
        its.append(it)
    t = np.array(times) * 1e6
    return dict(
        rate=100.0 * ok / len(pairs),
        med=np.median(t),
        p95=np.percentile(t, 95),
        it=np.median(its),
        viol=viol,
        false=false_succ,
    )


def robustness(robot_name, n, seed=90210):
    """Failure counts of ik (restarts=10) on fresh random/near-singular targets."""
    robot = models.CATALOG[robot_name]()
    fresh = {
        "random": target_sets(robot, n, np.random.default_rng(seed))["random"],
        "near-singular": target_sets(
            robot, max(1, n // 5), np.random.default_rng(seed + 1)
        )["near-singular"],
    }
    print(f"robustness of armtrack ik on fresh {robot_name} targets (restarts=10)")
    for set_name, pairs in fresh.items():
        fail = false_succ = viol = 0
        t0 = time.perf_counter()
        for i, (q_true, q0) in enumerate(pairs):
            T = robot.fk(q_true)
            r = ik(robot, T, q0, seed=seed + 7 * i, restarts=10)
            good = fk_ok(robot, r.q, T)
            lim = in_limits(robot, r.q)
            viol += not lim
            false_succ += bool(r.success) and not good
            fail += not (r.success and good and lim)
            if not r.success and not r.message:
                raise AssertionError("failure without a message")
        dt = time.perf_counter() - t0
        print(
            f"  {set_name:<14} targets {len(pairs):6d}  failures {fail:4d}  "
            f"success {100.0 * (1 - fail / len(pairs)):7.3f} %  false {false_succ}  "
            f"viol {viol}  ({dt:.1f} s)"
        )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--n-panda", type=int, default=1000)
    ap.add_argument("--n-clik", type=int, default=40, help="0 skips pinocchio CLIK")
    ap.add_argument(
        "--robustness",
        type=int,
        default=0,
        metavar="N",
        help="only measure failures on N fresh random + N//5 near-singular targets",
    )
    ap.add_argument("--robot", default="panda", help="robot of --robustness")
    ap.add_argument(
        "--robust-seed", type=int, default=90210, help="seed of --robustness targets"
    )
    args = ap.parse_args()
    if args.robustness:
        robustness(args.robot, args.robustness, args.robust_seed)
        return
    rows = []
    for name in ("ur5", "elbow_6dof", "panda"):
        robot = models.CATALOG[name]()
        ets = rtb_robot(robot)
        n_targets = args.n_panda if robot.n > 6 else args.n
        sets = target_sets(robot, n_targets, np.random.default_rng(2024))
        for set_name, pairs in sets.items():

            def ours(T, q0, i, robot=robot, **kw):
                r = ik(robot, T, q0, seed=i, restarts=10, **kw)
                return r.q, r.success, r.iterations

            solvers = {
                "armtrack ik": ours,
                "armtrack ik (numeric)": lambda T, q0, i: ours(
                    T, q0, i, analytic_seed=False
                ),
            }
            if ets is not None:

                def rtb(T, q0, i, ets=ets):
                    s = ets.ik_LM(T, q0=q0, ilimit=30, slimit=11, tol=1e-12)
                    return np.asarray(s.q, dtype=float), s.success, s.iterations

                solvers["RTB ik_LM"] = rtb
            res = {k: run(f, robot, pairs) for k, f in solvers.items()}

            def pin_clik(T, q0, i, robot=robot):
                q, it = clik(robot, T, q0)
                return q, it < 1000, it

            if args.n_clik > 0:
                res["pinocchio CLIK"] = run(pin_clik, robot, pairs[: args.n_clik])
            rtb_med = res["RTB ik_LM"]["med"] if "RTB ik_LM" in res else float("nan")
            for k, r in res.items():
                rows.append((name, set_name, k, r, r["med"] / rtb_med))
    print(
        f"targets per set: {args.n} (ur5, elbow_6dof), {args.n_panda} (panda); "
        f"pinocchio CLIK on the first {args.n_clik}"
    )
    hdr = (
        f"{'robot':<11}{'set':<14}{'solver':<23}{'success%':>9}{'med us':>9}"
        f"{'p95 us':>9}{'med it':>7}{'viol':>5}{'false':>6}{'x RTB':>7}"
    )
    print(hdr)
    print("-" * len(hdr))
    for name, set_name, k, r, ratio in rows:
        print(
            f"{name:<11}{set_name:<14}{k:<23}{r['rate']:>9.2f}{r['med']:>9.1f}"
            f"{r['p95']:>9.1f}{r['it']:>7.0f}{r['viol']:>5d}{r['false']:>6d}"
            f"{ratio:>7.2f}"
        )

    # damping policies side by side (numeric only, ur5, random + near-singular)
    print("\nDamping policies (ur5, numeric only, restarts=10):")
    robot = models.ur5()
    sets = target_sets(robot, max(50, args.n // 4), np.random.default_rng(7))
    for pol in ("error", "adaptive", "fixed", "selective"):
        for set_name in ("random", "near-singular"):
            r = run(
                lambda T, q0, i, p=pol: (lambda s: (s.q, s.success, s.iterations))(
                    ik(robot, T, q0, seed=i, damping=p, analytic_seed=False)
                ),
                robot,
                sets[set_name],
            )
            print(
                f"  {pol:<10}{set_name:<14} success {r['rate']:6.2f} %  median "
                f"{r['med']:8.1f} us  p95 {r['p95']:8.1f} us  it {r['it']:4.0f}  "
                f"viol {r['viol']}  false {r['false']}"
            )


if __name__ == "__main__":
    main()
