"""Controller tuning with python-control, checked in closed-loop simulation.

Shows: computed-torque gains from (wn, zeta) via control.place and control.lqr;
the predicted step response confirmed in `simulate` on a UR5; PD + gravity gains
from the worst-case joint inertia along a trajectory, with phase margins; the
effect of a +10 % mass error; drive arrangements (the belt-driven arm has no
Coriolis cross term, the decoupled five-bar suits per-joint PD); a small gain
sweep run serially and on a Dask LocalCluster (if `distributed` is installed).
Writes a PNG unless --no-viz.

    python examples/05_controller_tuning.py [--no-viz] [--seconds 1.5]
"""

from __future__ import annotations

import argparse
import functools
import os
import tempfile
import time

import numpy as np

from controllers import (
    ComputedTorque,
    PDGravity,
    Quintic,
    plot,
    simulate,
    sweep,
    tuning,
)
from robots import models, perturb


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-viz", action="store_true", help="do not write the PNG")
    ap.add_argument("--seconds", type=float, default=1.5, help="trajectory duration")
    args = ap.parse_args()
    headless = os.environ.get("ARMTRACK_HEADLESS") == "1"  # we never open windows

    robot = models.ur5()
    q0 = robot.default_q
    traj = Quintic(q0, q0 + np.array([0.5, -0.4, 0.6, 0.5, -0.5, 0.8]), args.seconds)

    # 1. computed torque: design, predict, simulate a set-point step
    place = tuning.design_computed_torque(12.0, 0.7, n=6, method="place")
    lqr = tuning.design_computed_torque(12.0, 0.8, n=6, method="lqr")
    print(
        f"place: kp={place.kp[0]:.1f} kd={place.kd[0]:.2f}  "
        f"lqr(zeta=0.8): kp={lqr.kp[0]:.1f} kd={lqr.kd[0]:.2f}"
    )
    step = Quintic(q0 + 0.2, q0 + 0.2, 1.0)  # hold q0 + 0.2, start at q0
    res = simulate(
        robot, ComputedTorque(robot, place.kp, place.kd), step, q0=q0, qd0=np.zeros(6)
    )
    cmp = tuning.compare_response(place, res)
    print(
        f"rise time predicted {place.step['RiseTime']:.4f} s, simulated "
        f"{cmp.simulated_info[0]['RiseTime']:.4f} s, overshoot predicted "
        f"{place.step['Overshoot']:.2f} %, simulated "
        f"{cmp.simulated_info[0]['Overshoot']:.2f} %"
    )

    # 2. PD + gravity from the worst-case inertia along the trajectory
    pd = tuning.design_pd(robot, traj, wn=12.0, zeta=1.0)
    pms = [m.phase_margin for m in pd.margins_at_min]
    kps = " ".join(f"{k:.3g}" for k in pd.kp)
    print(
        f"PD+g kp = [{kps}]; phase margin at the lightest "
        f"configuration {min(pms):.1f}..{max(pms):.1f} deg"
    )

    # 3. tracking: exact and +10 % mass model, computed torque vs PD + gravity
    ct = simulate(robot, ComputedTorque(robot, 100.0, 20.0), traj)
    ct10 = simulate(robot, ComputedTorque(perturb(robot, 1.10), 100.0, 20.0), traj)
    pdg = simulate(robot, PDGravity(robot, pd.kp, pd.kd), traj)
    print(
        f"RMS error [rad]: computed torque {ct.rms_error:.2e}, with +10 % mass "
        f"{ct10.rms_error:.2e}, PD+gravity {pdg.rms_error:.2e}"
    )

    # 4. a small sweep, serially and on Dask
    grid = {"kp": [25.0, 100.0, 400.0], "kd": [10.0, 20.0, 40.0]}
    make = functools.partial(ComputedTorque, perturb(robot, 1.10))
    t0 = time.perf_counter()
    serial = sweep(grid, make, robot, traj)
    print(
        f"sweep (serial, {time.perf_counter() - t0:.2f} s), best "
        f"{serial.best.params} rms {serial.best.rms_error:.2e}"
    )
    print(serial.table(limit=3))
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        print("distributed not installed: skipping the Dask sweep")
    else:
        with (
            LocalCluster(
                n_workers=1,
                threads_per_worker=1,
                processes=False,
                dashboard_address=None,
            ) as cluster,
            Client(cluster) as c,
        ):
            t0 = time.perf_counter()
            dask = sweep(grid, make, robot, traj, executor=c.get_executor())
        same = [e.params for e in dask.entries] == [e.params for e in serial.entries]
        print(f"sweep (Dask, {time.perf_counter() - t0:.2f} s), same ranking: {same}")

    # 5. drive arrangements: same independent-joint PD + gravity design on each arm
    q = np.array([0.3, 1.1])
    c_remote = models.remote_2link().christoffel(q)[0, 1, 0]
    c_direct = models.planar_2r().christoffel(q)[0, 1, 0]
    print(
        f"Coriolis cross term c121: remote (belt) {c_remote:.3g}, "
        f"direct drive {c_direct:.3g}"
    )
    ref2 = Quintic([0.0, 0.5], [1.2, 2.0], 1.0)
    for name in ("planar_2r", "remote_2link", "five_bar"):
        arm = (
            models.five_bar(decoupled=True)
            if name == "five_bar"
            else (getattr(models, name)())
        )
        d = tuning.design_pd(arm, ref2, wn=10.0, zeta=1.0)
        r = simulate(arm, PDGravity(arm, d.kp, d.kd), ref2)
        print(f"  PD+gravity RMS on {name:<13} {r.rms_error:.3e} rad")

    if not args.no_viz:
        path = os.path.join(tempfile.gettempdir(), "armtrack_05_tracking.png")
        print(f"wrote {plot(ct10, path)}" + (" (headless)" if headless else ""))


if __name__ == "__main__":
    main()
