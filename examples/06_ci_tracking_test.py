"""Tracking-error tests for your CI: copy this file next to your own tests.

Each test simulates a controller on a plant along a reference and asserts the
tracking error with `controllers.testing.assert_tracking`, whose failure message
tables the worst joints and the times of their largest errors. Replace the
`Quintic` reference by your planner trajectory (anything with `duration` and
`sample(t)`, e.g. `planner.ptp(...)`) and the bounds by your budget.

    pytest examples/06_ci_tracking_test.py        # as part of a test suite
    python examples/06_ci_tracking_test.py        # runs pytest on itself
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np
import pytest

from controllers import ComputedTorque, PDGravity, Quintic, simulate, testing
from robots import models, perturb

SECONDS = float(os.environ.get("ARMTRACK_CI_SECONDS", "1.5"))


@pytest.fixture(scope="module")
def robot():
    return models.ur5()


@pytest.fixture(scope="module")
def reference(robot):
    q0 = robot.default_q
    return Quintic(q0, q0 + np.array([0.5, -0.4, 0.6, 0.5, -0.5, 0.8]), SECONDS)


def test_computed_torque_meets_the_tracking_budget(robot, reference):
    res = simulate(robot, ComputedTorque(robot, 100.0, 20.0), reference)
    testing.assert_tracking(res, rms=1e-3, max=5e-3, tool_rms=1e-3)


def test_computed_torque_tolerates_a_ten_percent_mass_error(robot, reference):
    ctrl = ComputedTorque(perturb(robot, mass=1.10), 100.0, 20.0)
    res = simulate(robot, ctrl, reference)
    testing.assert_tracking(res, rms=0.05, max=0.1)


def test_the_motion_needs_no_more_torque_than_the_drives_have(robot, reference):
    res = simulate(
        robot, ComputedTorque(robot, 100.0, 20.0), reference, tau_limit="plant"
    )
    assert np.all(res.saturated_fraction == 0.0), res.saturated_fraction


def test_pd_gravity_settles_on_the_goal(robot, reference):
    goal = reference.sample(reference.duration)[0]
    hold = Quintic(goal, goal, 3.0)
    J = np.diag(robot.mass_matrix(goal))
    res = simulate(
        robot,
        PDGravity(robot, 64.0 * J, 16.0 * J),
        hold,
        q0=robot.default_q,
        qd0=np.zeros(robot.n),
    )
    testing.assert_tracking(res, max=1e-3, after=2.5)  # after the transient


def main() -> int:
    ap = argparse.ArgumentParser(description="run these tracking tests with pytest")
    ap.add_argument("--no-viz", action="store_true", help="accepted; nothing to show")
    ap.add_argument(
        "--seconds", type=float, default=SECONDS, help="reference duration [s]"
    )
    args = ap.parse_args()
    os.environ["ARMTRACK_CI_SECONDS"] = str(args.seconds)
    return pytest.main([__file__, "-q", "-p", "no:cacheprovider"])


if __name__ == "__main__":
    sys.exit(main())
