"""The main job on the built-in default robot: pick and place on the catalog UR5.

A 2 kg box goes from one bin to another over a table, around a wall standing
between the bins: the straight lines down into and up out of the bins are
certified collision-free, the transfer (which would hit the wall as a straight
joint move) is planned by :func:`planner.plan` (OMPL, certified check, σ_min
clearance), the box is held between the grasp and release events (it collides
with the world and its mass is payload of the timing, so torque limits see it).
Then computed-torque tracking in closed-loop simulation, a summary table with
the smallest clearance (scene distance) and σ_min along the motion, and two
files a person opens by double-click: ``pick_and_place.html`` (meshcat
animation with the table, bins, wall and the held box; tool path coloured by
σ_min) and ``tracking.png``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from controllers import ComputedTorque, plot, simulate
from planner import ik, pick_and_place
from robots import Box, Scene, models

#: Tool pointing straight down (tool z along -z0), x along +x0.
DOWN = np.diag([1.0, -1.0, -1.0])


def pose(xyz: tuple[float, float, float], R: np.ndarray = DOWN) -> np.ndarray:
    """Return a 4x4 pose from a position [m] and a rotation."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = xyz
    return T


#: The held box: 5 x 5 x 6 cm, 2 kg, hanging below the flange (tool z points down).
BOX = Box((0.05, 0.05, 0.06))
BOX_MASS = 2.0
BOX_IN_TOOL = pose((0.0, 0.0, 0.03), np.eye(3))
PICK_XY, PLACE_XY = (-0.45, 0.28), (-0.45, -0.30)
#: Flange height at the grasp: bin floor top 1 cm, a 3 mm gap, the box's 6 cm.
Z_GRASP = 0.01 + 0.003 + 0.06


def add_bin(scene: Scene, name: str, xy: tuple[float, float]) -> None:
    """Add an open bin (1 cm floor and walls, 22 cm inside, 8 cm high) at ``xy``."""
    inner, wall, height = 0.22, 0.01, 0.08
    outer, off = inner + 2 * wall, (inner + wall) / 2
    cx, cy = xy
    scene.add(
        Box((outer, outer, wall)),
        pose((cx, cy, wall / 2), np.eye(3)),
        name=f"{name}_floor",
    )
    sides = [(wall, outer, off, 0.0), (wall, outer, -off, 0.0)]
    sides += [(inner, wall, 0.0, off), (inner, wall, 0.0, -off)]
    for k, (sx, sy, dx, dy) in enumerate(sides):
        T = pose((cx + dx, cy + dy, height / 2), np.eye(3))
        scene.add(Box((sx, sy, height)), T, name=f"{name}_wall{k + 1}")


def demo_scene(robot: Any) -> Scene:
    """The table, the two bins and the wall between them."""
    scene = Scene(robot)
    scene.add(Box((1.6, 1.6, 0.04)), pose((0.0, 0.0, -0.02), np.eye(3)), name="table")
    add_bin(scene, "bin_a", PICK_XY)
    add_bin(scene, "bin_b", PLACE_XY)
    scene.add(Box((0.3, 0.06, 0.3)), pose((-0.45, 0.0, 0.15), np.eye(3)), name="wall")
    return scene


class _Progress:
    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.t0 = time.perf_counter()

    def __call__(self, msg: str) -> None:
        if not self.quiet:
            print(f"[{time.perf_counter() - self.t0:6.2f} s] {msg}", flush=True)


def _along(robot: Any, scene: Scene, held: Scene, traj: Any) -> dict[str, Any]:
    """Tool path, σ_min and the scene distance at 200 Hz along the motion.

    The distance is taken in ``held`` (the box attached) between the grasp and
    release events and in ``scene`` outside them.
    """
    ev = {e.name: e.time for e in traj.events}
    ts = np.linspace(0.0, traj.duration, int(traj.duration * 200) + 2)
    Q, _, _ = traj.sample(ts)
    carrying = (ts > ev["grasp"]) & (ts < ev["release"])
    world = {o.name for o in scene.obstacles}
    dist, clear, pair = [], [], []
    for q, c in zip(Q, carrying, strict=True):
        reports = (held if c else scene).distances(q)
        dist.append(min(r.distance for r in reports))
        near = min((r for r in reports if world & set(r.pair or ())), key=_by_distance)
        clear.append(near.distance)
        pair.append(near.pair)
    return {
        "t": ts,
        "tool": np.array([robot.fk(q)[:3, 3] for q in Q]),
        "sigma": np.array([robot.singularity(q).sigma_min for q in Q]),
        "distance": np.array(dist),
        "clearance": np.array(clear),
        "pair": pair,
    }


def _by_distance(report: Any) -> float:
    return report.distance


def _report(traj: Any, along: dict[str, Any], sim: Any, payload_robot: Any) -> None:
    """Print the stage table, clearance, σ_min, tracking and torque use."""
    print()
    planned = {s["stage"]: s for s in traj.metadata["scene"]["stages"]}
    print(f"{'stage':<14} {'start s':>8} {'duration s':>11}  {'how':<24} distance")
    for seg in traj.segments:
        st = planned.get(seg.label, {})
        how = "planned (OMPL)" if st.get("planned") else "certified straight"
        if st.get("held"):
            how += " +box"
        print(
            f"{seg.label:<14} {seg.start:8.3f} {seg.end - seg.start:11.3f}  "
            f"{how:<24} {st.get('min_distance', float('nan')):.4f} m"
        )
    for ev in traj.events:
        print(f"event {ev.name!r} at {ev.time:.3f} s")
    print(f"{'total':<14} {'':8} {traj.duration:11.3f}")
    ts, d, sig = along["t"], along["distance"], along["sigma"]
    k = int(np.argmin(along["clearance"]))
    print(
        f"smallest clearance to the obstacles: {along['clearance'][k] * 1000:.2f} mm "
        f"({' - '.join(along['pair'][k])} at t = {ts[k]:.3f} s; 200 Hz samples, "
        "box held between grasp and release)"
    )
    print(
        f"smallest scene distance (self-collision pairs too): {d.min() * 1000:.2f} mm"
    )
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
    for j in range(payload_robot.n):
        lim = payload_robot.tau_lim[j]
        print(f"{j + 1:<6} {peak[j]:15.2f} {lim:8.1f} {peak[j] / lim:6.1%}")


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
    scene = demo_scene(robot)
    pick, place = pose((*PICK_XY, Z_GRASP)), pose((*PLACE_XY, Z_GRASP))
    say(f"robot {robot.name}: {robot.n} joints; scene: {len(scene.obstacles)} boxes")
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

    say("planning pick-and-place around the wall, 2 kg box held (certified)")
    traj = pick_and_place(
        robot,
        pick,
        place,
        q_start=q_start,
        approach=0.10,
        scene=scene,
        obj=BOX,
        obj_pose_in_tool=BOX_IN_TOOL,
        obj_mass=BOX_MASS,
        seed=0,
    )
    say(f"trajectory: {traj.duration:.3f} s in {len(traj.segments)} stages")
    held = Scene(robot)
    for o in scene.obstacles:
        held.add(o.shape, o.pose, name=o.name)
    held.attach(BOX, BOX_IN_TOOL, name="box", mass=BOX_MASS)
    payload_robot = held.robot

    say("simulating computed-torque tracking at 1 kHz (RK4; box on throughout)")
    ctrl = ComputedTorque(payload_robot, kp=400.0, kd=40.0)
    sim = simulate(
        payload_robot, ctrl, traj, dt=1e-3, tau_limit=robot.tau_lim, integrator="rk4"
    )
    say(f"simulated {sim.t.size} steps")
    along = _along(robot, scene, held, traj)
    _report(traj, along, sim, payload_robot)

    say("writing the meshcat scene and the tracking plot")
    from robots.viz import Viewer

    viewer = Viewer(robot, scene=held, collision=False)
    viewer.play(traj, fps=30)
    viewer.draw_path(along["tool"], values=along["sigma"], threshold=0.01, upper=0.2)
    viewer.add_target(pick, "pick")
    viewer.add_target(place, "place")
    html = viewer.save_html(out / "pick_and_place.html")
    png = plot(sim, out / "tracking.png")
    print(f"wrote {html}")
    print(f"wrote {png}")
    return 0
