"""The certified pieces of planner.plan against dense sampling."""

import numpy as np
import pytest

from planner.plan.smoothing import greedy_indices
from planner.plan.validity import Validity, _bisection_order, jacobian_lipschitz
from robots import Scene, models
from tests.support.arms import plate_scene


def _sigma(robot, q):
    return np.linalg.svd(robot.jacobian(q), compute_uv=False)[-1]


@pytest.mark.parametrize("name", ["ur5", "puma560", "elbow_6dof", "panda"])
def test_jacobian_lipschitz_bound_holds_on_random_steps(name):
    robot = models.CATALOG[name]()
    L = jacobian_lipschitz(robot)
    rng = np.random.default_rng(1)
    for _ in range(300):
        q = robot.random_q(rng)
        dq = rng.normal(size=robot.n) * rng.uniform(0.01, 0.5)
        # the joint-1 part of the step turns J rigidly (σ unchanged): the norm
        # of the change from the other joints is bounded by their L_i
        dq1 = np.zeros(robot.n)
        dq1[0] = dq[0]
        lhs = np.linalg.norm(robot.jacobian(q + dq) - robot.jacobian(q + dq1), 2)
        assert lhs <= L @ np.abs(dq) + 1e-12
        assert abs(_sigma(robot, q + dq) - _sigma(robot, q)) <= L @ np.abs(dq) + 1e-12


def test_first_joint_leaves_sigma_unchanged():
    robot = models.ur5()
    assert jacobian_lipschitz(robot)[0] == 0.0
    q = np.array([0.3, -1.1, 1.2, 0.4, 0.9, -0.2])
    for d in (0.5, 2.0, -3.0):
        dq = np.zeros(6)
        dq[0] = d
        np.testing.assert_allclose(
            np.linalg.svd(robot.jacobian(q + dq), compute_uv=False),
            np.linalg.svd(robot.jacobian(q), compute_uv=False),
            rtol=1e-12,
        )


@pytest.mark.parametrize("name", ["ur5", "puma560"])
def test_sigma_walk_never_clears_what_dense_sampling_refutes(name):
    robot = models.CATALOG[name]()
    v = Validity(robot, Scene(robot), 0.01)
    rng = np.random.default_rng(2)
    cleared = refuted = 0
    for _ in range(150):
        qa = robot.random_q(rng)
        qb = qa.copy()
        qb[4] = qa[4] * rng.uniform(-0.5, 1.5)  # sometimes through θ5 = 0
        qb[2] += rng.normal() * 0.5
        if v.sigma(qa) < 0.01 or v.sigma(qb) < 0.01:
            continue
        t = np.linspace(0, 1, 2001)
        dense_min = min(_sigma(robot, qa + s * (qb - qa)) for s in t)
        ok = v.sigma_clear(qa, qb)
        if ok:
            cleared += 1
            assert dense_min >= 0.01
        if dense_min < 0.01:
            refuted += 1
            assert not ok
        if dense_min > 0.01 + 2e-3:  # clear with room: certified, not refused
            assert ok
    assert cleared > 10 and refuted > 10


def test_bisection_order_visits_every_interior_sample_once():
    for m in range(0, 40):
        u = _bisection_order(m)
        assert sorted(u) == [k / m for k in range(1, m)]
    assert _bisection_order(8)[0] == 0.5


def test_the_greedy_shortcut_keeps_every_segment_certified():
    # (the random shortcuts: tests/planner/test_plan_deferred.py)
    robot, scene = plate_scene()
    v = Validity(robot, scene, 0.01)
    rng = np.random.default_rng(3)
    # a zig-zag of valid short segments found by rejection
    W = [np.array([0.6, -1.0, 1.6, -2.0, -1.5, 0.3])]
    while len(W) < 12:
        q = W[-1] + rng.normal(size=6) * 0.2
        if v.state(q) and v.motion(W[-1], q):
            W.append(q)
    W = np.array(W)
    out = W[greedy_indices(W, v)]
    np.testing.assert_array_equal(out[0], W[0])
    np.testing.assert_array_equal(out[-1], W[-1])
    assert all(scene.check_motion(a, b) for a, b in zip(out[:-1], out[1:], strict=True))
    length = lambda P: np.linalg.norm(np.diff(P, axis=0), axis=1).sum()  # noqa: E731
    assert length(out) <= length(W) + 1e-12
    assert len(out) < len(W)  # (the zig-zag has shortcuts to take)
