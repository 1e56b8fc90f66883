"""Catalog names and random states shared by the robot, planner and IK tests."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from robots import Box, Robot, Scene, models

#: the serial catalog robots (``models.CATALOG`` keys) built from DH tables
SERIAL_MODELS = [
    "planar_2r",
    "planar_3r",
    "cartesian_ppp",
    "elbow_6dof",
    "ur5",
    "puma560",
    "panda",
]


def random_states(
    robot: Robot, count: int, seed: int
) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Yield ``count`` pairs (q, q̇): ``robot.random_q`` and standard normal q̇ (n,)."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield robot.random_q(rng), rng.normal(size=robot.n)


def plate_scene() -> tuple[Robot, Scene]:
    """The catalog UR5 and a 0.3 × 0.05 × 0.4 m plate behind it (at x = −0.5 m)."""
    robot = models.ur5()
    scene = Scene(robot)
    T = np.eye(4)
    T[:3, 3] = [-0.5, 0.0, 0.35]
    scene.add(Box((0.3, 0.05, 0.4)), T, name="plate")
    return robot, scene


def ik_starts(robot: Robot, jn, rng: np.random.Generator, count: int):
    """Yield ``count`` pairs (T, q0) for IK attempts: a reachable target and a start.

    Every third start has one joint on a limit (the active set); each start is
    projected onto the joint data ``jn`` (``planner.ik.problem.joints_of``).
    """
    for i in range(count):
        T = robot.fk(robot.random_q(rng))
        q0 = robot.random_q(rng)
        if i % 3 == 0:
            j = i % robot.n
            q0[j] = jn.lo[j] if i % 2 else jn.hi[j]
        jn.project(q0)
        yield T, q0
