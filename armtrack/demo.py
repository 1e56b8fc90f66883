"""The main job on the built-in default robot: pick and place on the catalog UR5.

IK for the pick and place poses, the time-optimal trajectory with its stages,
computed-torque tracking in closed-loop simulation, a summary table, and two files
a person opens by double-click: ``pick_and_place.html`` (meshcat animation, tool
path coloured by σ_min) and ``tracking.png``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from controllers import ComputedTorque, plot, simulate
from planner import ik, pick_and_place
from robots import models

#: Tool pointing straight down (tool z along -z0), x along +x0.
DOWN = np.diag([1.0, -1.0, -1.0])


def pose(xyz: tuple[float, float, float], R: np.ndarray = DOWN) -> np.ndarray:
    """Return a 4x4 pose from a position [m] and a rotation."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = xyz
    return T


class _Progress:
    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.t0 = time.perf_counter()

    def __call__(self, msg: str) -> None:
        if not self.quiet:
            print(f"[{time.perf_counter() - self.t0:6.2f} s] {msg}", flush=True)


def run_demo(out_dir: str | Path = "out", *, quiet: bool = False) -> int:
    """Run the demo, print the summary table and write the HTML scene and the plot.

    Returns:
        0 on success (the process exit code).
    """
    say = _Progress(quiet)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    robot = models.ur5()
    q_start = robot.default_q.copy()
    pick = pose((-0.50, 0.10, 0.15))
    place = pose((-0.25, -0.45, 0.15))
    say(f"robot {robot.name}: {robot.n} joints")

    for label, T in (("pick", pick), ("place", place)):
        res = ik(robot, T, q_start, seed=0)
        say(
            f"IK {label}: success={res.success} pos_err={res.pos_error:.1e} m "
            f"sigma_min={res.sigma_min:.3f} ({res.iterations} iterations)"
        )
        if not res.success:
            print(
                f"armtrack demo: IK for the {label} pose failed: {res.message}",
                file=sys.stderr,
            )
            return 1

    say("planning pick-and-place (time-optimal, Cartesian descents and lifts)")
    traj = pick_and_place(robot, pick, place, q_start=q_start, approach=0.10)
    say(f"trajectory: {traj.duration:.3f} s in {len(traj.segments)} stages")

    say("simulating computed-torque tracking at 1 kHz (RK4)")
    ctrl = ComputedTorque(robot, kp=400.0, kd=40.0)
    sim = simulate(
        robot, ctrl, traj, dt=1e-3, tau_limit=robot.tau_lim, integrator="rk4"
    )
    say(f"simulated {sim.t.size} steps")

    # tool path and sigma_min along the motion
    ts = np.linspace(0.0, traj.duration, 400)
    Q, _, _ = traj.sample(ts)
    tool = np.array([robot.fk(q)[:3, 3] for q in Q])
    sig = np.array([robot.singularity(q).sigma_min for q in Q])

    print()
    print(f"{'stage':<14} {'start s':>8} {'duration s':>11}")
    for seg in traj.segments:
        print(f"{seg.label:<14} {seg.start:8.3f} {seg.end - seg.start:11.3f}")
    for ev in traj.events:
        print(f"event {ev.name!r} at {ev.time:.3f} s")
    print(f"{'total':<14} {'':8} {traj.duration:11.3f}")
    print(
        f"smallest sigma_min along the motion: {sig.min():.4f} "
        f"(at t = {ts[int(np.argmin(sig))]:.3f} s)"
    )
    print(
        f"tracking: rms error {sim.rms_error:.3e} rad, "
        f"max error {sim.max_error:.3e} rad"
    )
    peak = np.abs(sim.tau).max(axis=0)
    print(f"{'joint':<6} {'peak |tau| N·m':>15} {'limit':>8} {'use':>6}")
    for j in range(robot.n):
        lim = robot.tau_lim[j]
        print(f"{j + 1:<6} {peak[j]:15.2f} {lim:8.1f} {peak[j] / lim:6.1%}")

    say("writing the meshcat scene and the tracking plot")
    from robots.viz import Viewer

    viewer = Viewer(robot)
    viewer.play(traj, fps=30)
    viewer.draw_path(tool, values=sig, threshold=0.01, upper=0.2)
    viewer.add_target(pick, "pick")
    viewer.add_target(place, "place")
    html = viewer.save_html(out / "pick_and_place.html")
    png = plot(sim, out / "tracking.png")
    print(f"wrote {html}")
    print(f"wrote {png}")
    return 0
