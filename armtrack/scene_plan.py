"""``armtrack plan --scene``: plan around the obstacles of a scene file."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from robots import ArmtrackError


def goal_from_args(args: argparse.Namespace, n: int) -> np.ndarray:
    """The ``--goal`` values as an (n,) configuration or, with --pose, a 4x4 pose."""
    import pinocchio as pin

    v = np.array(args.goal, dtype=float)
    if not np.all(np.isfinite(v)):
        raise ArmtrackError("--goal values must be finite numbers", argument="goal")
    if not args.pose:
        if v.size != n:
            raise ArmtrackError(
                f"--goal must be {n} joint values (a configuration), got {v.size}; "
                "for a tool pose add --pose and give x y z [roll pitch yaw]",
                argument="goal",
            )
        return v
    if v.size not in (3, 6):
        raise ArmtrackError(
            f"--goal with --pose must be x y z or x y z roll pitch yaw, got {v.size} "
            "values",
            argument="goal",
        )
    rpy = v[3:] if v.size == 6 else np.zeros(3)
    if args.deg:
        rpy = np.deg2rad(rpy)
    T = np.eye(4)
    T[:3, :3] = pin.rpy.rpyToMatrix(*rpy)
    T[:3, 3] = v[:3]
    return T


def plan_in_scene(args: argparse.Namespace, robot: Any) -> tuple[Any, str]:
    """``plan --scene``: planner.plan around the scene's obstacles."""
    from planner import plan
    from robots import Scene

    if args.waypoints is not None:
        raise ArmtrackError(
            "plan: give either --waypoints FILE or --scene FILE --goal ..., not both",
            argument="waypoints",
        )
    if args.goal is None:
        raise ArmtrackError(
            "plan --scene needs --goal: n joint values, or --pose x y z [r p y]",
            argument="goal",
        )
    scene = Scene.from_file(args.scene, robot)
    q0 = robot.default_q if args.q0 is None else np.array(args.q0, dtype=float)
    traj = plan(
        robot,
        q0,
        goal_from_args(args, robot.n),
        scene,
        planner=args.planner,
        time_budget=args.time_budget,
        seed=args.seed,
    )
    info = traj.metadata["plan"]
    return traj, (
        f"planned around {len(scene.obstacles)} obstacles on {robot.name}: duration "
        f"{traj.duration:.4f} s, smallest clearance {info['min_distance']:.4f} m, "
        f"smallest sigma_min {info['min_sigma']:.4f}"
    )
