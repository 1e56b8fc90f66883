"""planner.Limits: validated, copied and frozen at construction (issue 15)."""

from __future__ import annotations

import numpy as np
import pytest

from planner import Limits, ptp
from robots import models


def test_editing_the_source_array_changes_no_plan() -> None:
    # oracle: a plan with a fresh Limits built from the same values
    robot = models.ur5()
    q0, q1 = np.zeros(6), np.full(6, 1.0)
    v = np.full(6, 1.0)
    lim = Limits(velocity=v, acceleration=5.0, jerk=50.0)
    first = ptp(robot, q0, q1, lim)
    v[:] = 0.1  # the caller edits its own array afterwards
    again = ptp(robot, q0, q1, lim)
    fresh = ptp(robot, q0, q1, Limits(velocity=1.0, acceleration=5.0, jerk=50.0))
    assert again.duration == first.duration == fresh.duration
    np.testing.assert_array_equal(lim.velocity, np.full(6, 1.0))


def test_vectors_are_read_only_float_copies() -> None:
    src = [1, 2, 3]
    lim = Limits(torque=src)
    assert lim.torque.dtype == np.float64 and not lim.torque.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        lim.torque[0] = 5.0
    assert Limits(jerk=np.int64(7)).jerk == 7.0 and Limits(velocity=np.inf).velocity


def test_a_bad_limit_is_rejected_where_it_is_written() -> None:
    # at construction, before any planner runs, naming the field and the joint
    with pytest.raises(ValueError, match=r"limits\.torque .*joint 2 \(index 1\)") as e:
        Limits(torque=[1.0, 0.0])
    assert e.value.index == 1 and e.value.argument == "limits.torque"
