"""The second-order σ walk of planner.plan.validity against finite differences."""

import numpy as np
import pinocchio as pin
import pytest

from planner.plan.validity import Validity, jacobian_curvature
from robots import Scene, models

ALL_REVOLUTE = ["ur5", "puma560", "elbow_6dof", "panda"]


def _sigma(robot, q):
    return np.linalg.svd(robot.jacobian(q), compute_uv=False)[-1]


@pytest.mark.parametrize("name", ALL_REVOLUTE)
def test_curvature_bounds_every_mixed_second_derivative_of_j(name):
    robot = models.CATALOG[name]()
    K = jacobian_curvature(robot)
    assert K is not None
    np.testing.assert_array_equal(K, K.T)
    rng = np.random.default_rng(3)
    n, h = robot.n, 1e-4
    E = np.eye(n) * h
    J = robot.jacobian
    worst = 0.0
    for _ in range(40):
        q = robot.random_q(rng)
        for a in range(n):
            for b in range(a, n):
                # central mixed difference: error O(h²) ~ 1e-8 here
                d2 = (
                    J(q + E[a] + E[b])
                    - J(q + E[a] - E[b])
                    - J(q - E[a] + E[b])
                    + J(q - E[a] - E[b])
                ) / (4 * h * h)
                norm = np.linalg.norm(d2, 2)
                assert norm <= K[a, b] + 1e-6, (a, b, norm, K[a, b])
                if K[a, b] > 0:
                    worst = max(worst, norm / K[a, b])
    assert worst > 0.3  # the bound is not vacuous


def test_curvature_is_none_for_an_arm_with_a_prismatic_joint():
    robot = models.cartesian_ppp()
    assert "prismatic" in robot.joint_types
    assert jacobian_curvature(robot) is None


def test_frame_jacobian_time_variation_is_the_directional_derivative():
    robot = models.ur5()
    model, data = robot.model, robot.model.createData()
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    rng = np.random.default_rng(4)
    for _ in range(20):
        q, u = robot.random_q(rng), rng.normal(size=6)
        pin.computeJointJacobiansTimeVariation(model, data, q, u)
        Jd = pin.getFrameJacobianTimeVariation(model, data, robot.tool_frame_id, lwa)
        h = 1e-6
        fd = (robot.jacobian(q + h * u) - robot.jacobian(q - h * u)) / (2 * h)
        np.testing.assert_allclose(Jd, fd, atol=1e-7)


def test_second_order_walk_takes_fewer_samples_than_the_first_order_one():
    robot = models.ur5()
    v = Validity(robot, Scene(robot), 0.01)
    first = Validity(robot, Scene(robot), 0.01)
    first.K = None  # the first-order walk of the same checks
    rng = np.random.default_rng(6)
    for _ in range(40):
        qa, qb = robot.random_q(rng), robot.random_q(rng)
        assert v.sigma_clear(qa, qb) == first.sigma_clear(qa, qb) or (
            min(_sigma(robot, qa + s * (qb - qa)) for s in np.linspace(0, 1, 501))
            < 0.01 + 2e-3
        )
    assert v.states_checked * 2 < first.states_checked


@pytest.mark.parametrize("name", ["ur5", "panda", "planar_2r", "puma560"])
def test_batched_sigmas_match_the_svd_of_each_jacobian(name):
    robot = models.CATALOG[name]()
    v = Validity(robot, Scene(robot), 0.01)
    rng = np.random.default_rng(9)
    Q = np.array([robot.random_q(rng) for _ in range(200)])
    rows = slice(None) if robot.task_rows is None else list(robot.task_rows)
    ref = [np.linalg.svd(robot.jacobian(q)[rows], compute_uv=False)[-1] for q in Q]
    np.testing.assert_allclose(v.sigmas(Q), ref, atol=1e-9)
    np.testing.assert_allclose([v.sigma(q) for q in Q[:20]], ref[:20], atol=1e-9)
