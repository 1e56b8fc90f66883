"""Pick and place on the UR5, scripted in under 30 lines (the demo is the long form)."""

import argparse

import numpy as np

from controllers import ComputedTorque, simulate
from planner import pick_and_place
from robots import models


def pose(x: float, y: float, z: float) -> np.ndarray:
    T = np.diag([1.0, -1.0, -1.0, 1.0])  # tool pointing down
    T[:3, 3] = (x, y, z)
    return T


def main() -> int:
    argparse.ArgumentParser(description=__doc__).parse_args()
    robot = models.ur5()
    traj = pick_and_place(robot, pose(-0.5, 0.1, 0.15), pose(-0.25, -0.45, 0.15))
    for seg in traj.segments:
        print(f"{seg.label:9s} {seg.start:6.3f} -> {seg.end:6.3f} s")
    print("events:", [(e.name, round(e.time, 3)) for e in traj.events])
    res = simulate(robot, ComputedTorque(robot, kp=400, kd=40), traj, dt=1e-3)
    print(f"duration {traj.duration:.3f} s, rms tracking error {res.rms_error:.2e} rad")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
