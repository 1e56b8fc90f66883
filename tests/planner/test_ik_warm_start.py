"""A warm-started ``ik`` stays on its side of every joint's range.

Regression of the Baxter left arm's ``pick_and_place`` failing in stage
"lower" with "joint jump 6.1 rad where 0.000432 was predicted": inside the
Cartesian line the previous sample had joint 2 pinned at its lower bound and
joint 3 at its upper bound; the next (unreachable on that side) sample stalled
the attempt, whose gap jump then moved joint 3 across its whole range
(±3.054 rad, < 2π: not a wrap). The oracle is the seed itself: a solution of a
target a few mrad away must lie a few mrad away, or the solve must fail.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner import PlanningError, ik, pick_and_place
from tests.robots.erd import baxter_left_arm

# the sample before the failing one (rounded; joint 2 is set at its bound below)
Q_PINNED = np.array([-1.5611, -2.147, 3.0463, 0.7463, -1.711, -0.7451, 2.4983])


@pytest.fixture(scope="module")
def baxter():
    return baxter_left_arm()


def test_warm_start_pinned_at_two_bounds_never_jumps_across_a_range(baxter):
    lo, hi = baxter.qlim[:, 0], baxter.qlim[:, 1]
    assert (hi - lo < 2 * math.pi).all()  # no joint may wrap
    q_prev = Q_PINNED.copy()
    q_prev[1] = lo[1]
    rng = np.random.default_rng(0)
    for _ in range(50):
        # a target whose exact solution has joints 2 and 3 a few mrad outside
        q_t = q_prev + rng.normal(0.0, 0.003, 7)
        q_t[1] = lo[1] - abs(q_t[1] - lo[1])
        q_t[2] = hi[2] + 0.005 + 0.01 * rng.random()
        res = ik(baxter, baxter.fk(q_t), q_prev, restarts=0, analytic_seed=False)
        assert np.abs(res.q - q_prev).max() <= 0.1, (res.q, res.message)


def test_baxter_pick_and_place_is_not_failed_by_a_jump(baxter):
    # the configurations of the report (tests/robots/test_urdf_real.py _configs)
    q_start = [-0.9286, -1.4148, 1.8295, 1.5279, -0.9746, 0.1186, 1.7406]
    q_pick = [-0.1938, -1.3674, 1.3122, 1.8103, -1.3223, 0.3212, -0.8878]
    q_place = [0.6616, -1.0662, 1.3598, 1.2922, 0.8272, 0.3385, -0.675]
    T_pick, T_place = baxter.fk(q_pick), baxter.fk(q_place)
    try:
        traj = pick_and_place(baxter, T_pick, T_place, q_start=q_start, approach=0.03)
    except PlanningError as err:
        # the transfer stage's IK ends with joint 2 on its bound, from where the
        # lower line leaves the limits: that must be what is reported
        assert "joint jump" not in str(err), err
        assert "lower" in str(err) and "joint limits" in str(err), err
    else:
        end = baxter.fk(traj.sample(traj.duration)[0])
        np.testing.assert_allclose(end[:3, 3], T_place[:3, 3] - 0.03 * T_place[:3, 2])


def _stall_until_it_acts(stall, q):
    """Feed a constant error until the rule acts; return its answer."""
    for _ in range(10):
        go = stall.check(1.0, q)
        if go is not q:
            return go
    raise AssertionError("the stall rule never acted")


def test_stall_jumps_then_bounces_once_and_never_from_a_local_start():
    from planner.ik.attempt import BOUNCE, LOCAL_E, Stall
    from planner.ik.problem import joints_of
    from robots import models

    panda = models.panda()
    jn, _ = joints_of(panda)
    lo, hi = panda.qlim[:, 0], panda.qlim[:, 1]
    assert jn.jump_j == (0, 2, 4, 6)  # ranges 5.79 rad: within 1 rad of 2π
    q = 0.5 * (lo + hi)
    q[[2, 3]] = lo[2], hi[3]  # joint 3 (a jump joint) and joint 4 pinned
    stall = Stall(jn, 1.0)
    jumped = _stall_until_it_acts(stall, q)
    # the gap jump: joint 3 to its other bound, nothing else moves
    np.testing.assert_array_equal(jumped, np.r_[q[:2], hi[2], q[3:]])
    bounced = _stall_until_it_acts(stall, jumped)
    # the bounce: every pinned joint BOUNCE of its range into the interior
    expect = jumped.copy()
    expect[2] = hi[2] - BOUNCE * (hi[2] - lo[2])
    expect[3] = hi[3] - BOUNCE * (hi[3] - lo[3])
    np.testing.assert_allclose(bounced, expect, rtol=0, atol=1e-15)
    assert (bounced >= lo).all() and (bounced <= hi).all()
    assert _stall_until_it_acts(stall, bounced) is None  # then it stops
    # a local start stops at its first stall
    assert _stall_until_it_acts(Stall(jn, LOCAL_E), q) is None
