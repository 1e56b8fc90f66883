"""Reach into a shelf on the UR5: plan around the boards, then certified lines.

A three-board shelf stands in front of the robot. `planner.plan` (OMPL search,
the scene's certified collision check, σ_min kept above the clearance, then
time-optimal timing) brings the tool from the robot's default pose to the
opening of the middle compartment; `lin(..., scene=)` moves it straight in and
back out, certified collision-free. The same line aimed at the middle board
raises `PathInCollision`, naming the pair and the path parameter. Prints the
smallest clearance (scene distance) and σ_min along the motion; writes an HTML
scene unless --no-viz (or ARMTRACK_HEADLESS=1, which only means: open nothing).

    python examples/07_obstacles.py [--no-viz]
"""

from __future__ import annotations

import argparse
import os
import tempfile

import numpy as np

from planner import PathInCollision, lin, plan
from robots import Box, Scene, models

#: Tool z along -x0 (pointing into the shelf), tool y along +y0.
INTO_SHELF = np.column_stack([(0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0)])


def pose(xyz, R=None) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.eye(3) if R is None else R
    T[:3, 3] = xyz
    return T


def shelf(robot) -> Scene:
    """Boards at z = 0.02, 0.32, 0.62 m (2 cm thick), sides and back, 30 cm deep."""
    scene = Scene(robot)
    scene.add(Box((2.0, 2.0, 0.04)), pose((0.0, 0.0, -0.02)), name="floor")
    x0, depth, width = -0.85, 0.30, 0.70  # back at x0, front at x0 + depth
    cx = x0 + depth / 2
    for k, z in enumerate((0.02, 0.32, 0.62)):
        scene.add(Box((depth, width, 0.02)), pose((cx, 0.0, z)), name=f"board{k + 1}")
    for side, y in (("left", width / 2 + 0.01), ("right", -width / 2 - 0.01)):
        scene.add(Box((depth, 0.02, 0.64)), pose((cx, y, 0.32)), name=side)
    scene.add(Box((0.02, width, 0.64)), pose((x0 - 0.01, 0.0, 0.32)), name="back")
    return scene


def along(robot, scene, traj, rate=500.0):
    """Distances and σ_min at `rate` Hz samples of `traj`.

    Returns the closest robot-shelf pair's report, the smallest scene distance
    (self-collision pairs too), the smallest σ_min and the samples.
    """
    t = np.linspace(0.0, traj.duration, int(traj.duration * rate) + 2)
    Q = traj.sample(t)[0]
    shelf_parts = {o.name for o in scene.obstacles} - {"floor"}
    near, smallest = None, np.inf
    for q in Q:
        reports = scene.distances(q)
        smallest = min(smallest, min(r.distance for r in reports))
        for r in reports:
            if shelf_parts & set(r.pair) and (
                near is None or r.distance < near.distance
            ):
                near = r
    sigma = min(robot.singularity(q).sigma_min for q in Q)
    return near, smallest, sigma, Q


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-viz", action="store_true", help="write no HTML scene")
    args = ap.parse_args()
    robot = models.ur5()
    scene = shelf(robot)
    q0 = robot.default_q
    opening = pose((-0.45, 0.10, 0.52), INTO_SHELF)  # in front of the middle shelf
    inside = pose((-0.66, 0.10, 0.52), INTO_SHELF)  # 16 cm into it

    to_shelf = plan(robot, q0, opening, scene, seed=0)
    info = to_shelf.metadata["plan"]
    print(
        f"plan to the opening: {to_shelf.duration:.3f} s, path "
        f"{info['path_length']:.3f} rad, {info['time']['total'] * 1000:.0f} ms, "
        f"smallest distance {info['min_distance'] * 1000:.2f} mm, smallest sigma_min "
        f"{info['min_sigma']:.4f}"
    )
    q_open = to_shelf.sample(to_shelf.duration)[0]
    reach = lin(robot, q_open, inside, scene=scene)
    back = lin(robot, reach.sample(reach.duration)[0], opening, scene=scene)
    print(
        f"lin into the shelf: {reach.duration:.3f} s, certified, smallest distance "
        f"{reach.metadata['scene']['min_distance'] * 1000:.2f} mm"
    )
    try:
        lin(robot, q_open, pose((-0.66, 0.10, 0.32), INTO_SHELF), scene=scene)
    except PathInCollision as err:
        pair = " - ".join(err.pairs[0])
        print(
            f"lin into board2: PathInCollision at s = {err.s:.3f}, "
            f"t = {err.time:.3f} s, {pair}"
        )
    motion = to_shelf + reach + back
    near, smallest, sigma, Q = along(robot, scene, motion)
    print(
        f"whole motion {motion.duration:.3f} s (500 Hz samples): smallest clearance to "
        f"the shelf {near.distance * 1000:.2f} mm ({' - '.join(near.pair)}), smallest "
        f"scene distance {smallest * 1000:.2f} mm, smallest sigma_min {sigma:.4f}"
    )
    if not args.no_viz:
        from robots.viz import Viewer

        viewer = Viewer(robot, scene=scene, collision=False)
        viewer.play(motion, fps=30)
        viewer.draw_path(np.array([robot.fk(q)[:3, 3] for q in Q]))
        path = viewer.save_html(
            os.path.join(tempfile.gettempdir(), "armtrack_07_shelf.html")
        )
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
