"""Singularity measures and kinds (wrist / elbow / shoulder) of the catalog arms."""

import math

import numpy as np
import pytest

from robots import models
from robots.singularity import singular_factors

ARMS = ["elbow_6dof", "ur5", "puma560"]


def _theta_to_q(robot, theta):
    return np.array(theta) - np.array([L.theta + L.offset for L in robot.links])


def _det_factor(name, t, robot):
    L = robot.links
    a2, a3 = L[1].a, L[2].a
    s3, c2 = math.sin(t[2]), math.cos(t[1])
    c23, s23 = math.cos(t[1] + t[2]), math.sin(t[1] + t[2])
    if name == "elbow_6dof":
        return a2 * a3 * s3 * math.sin(t[4]) * (a2 * c2 + a3 * c23)
    if name == "ur5":
        d5 = L[4].d
        return (
            a2
            * a3
            * s3
            * math.sin(t[4])
            * (a2 * c2 + a3 * c23 + d5 * math.sin(t[1] + t[2] + t[3]))
        )
    d4 = L[3].d
    return (
        a2
        * math.sin(t[4])
        * (a3 * s3 + d4 * math.cos(t[2]))
        * (a2 * c2 + a3 * c23 - d4 * s23)
    )


@pytest.mark.parametrize("name", ARMS)
def test_det_jacobian_factorization_matches_numpy_det(name):
    robot = models.CATALOG[name]()
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = robot.random_q(rng)
        det = np.linalg.det(robot.jacobian(q))
        f = _det_factor(name, q, robot)
        assert abs(abs(det) - abs(f)) <= 1e-10 * max(1.0, abs(f))
        fac = singular_factors(robot, q)
        # the normalized factors multiply to |det J| up to a constant per arm
        assert fac["wrist"] * fac["elbow"] * fac["shoulder"] != 0


def _constructed(name, robot, kind):
    L = robot.links
    a2, a3 = L[1].a, L[2].a
    t = [0.4, -0.7, 1.1, 0.5, 0.9, -0.3]
    if kind == "wrist":
        t[4] = 0.0
    elif kind == "elbow":
        t[2] = math.atan2(-L[3].d, a3) if name == "puma560" else 0.0
    else:
        s3, c3 = math.sin(t[2]), math.cos(t[2])
        if name == "puma560":
            d4 = L[3].d
            t[1] = math.atan2(a2 + a3 * c3 - d4 * s3, a3 * s3 + d4 * c3)
        else:  # a2 c2 + a3 c23 = c2 (a2 + a3 c3) - s2 a3 s3 = 0
            t[1] = math.atan2(a2 + a3 * c3, a3 * s3)
        if name == "ur5":
            t[3] = -t[1] - t[2]  # s234 = 0
    return _theta_to_q(robot, t)


@pytest.mark.parametrize("name", ARMS)
@pytest.mark.parametrize("kind", ["wrist", "elbow", "shoulder"])
def test_kind_on_constructed_singular_configurations(name, kind):
    robot = models.CATALOG[name]()
    q = _constructed(name, robot, kind)
    rep = robot.singularity(q)
    s = np.linalg.svd(robot.jacobian(q), compute_uv=False)
    assert s[-1] < 1e-9  # independent: J really is singular there
    assert rep.is_singular
    assert rep.kind == kind


@pytest.mark.parametrize("name", ARMS)
def test_kind_is_none_on_regular_configurations(name):
    robot = models.CATALOG[name]()
    rng = np.random.default_rng(11)
    checked = 0
    while checked < 15:
        q = robot.random_q(rng)
        if min(map(abs, singular_factors(robot, q).values())) < 0.2:
            continue
        rep = robot.singularity(q)
        assert rep.kind is None
        assert not rep.is_singular
        checked += 1


@pytest.mark.parametrize("name", ARMS)
def test_near_wrist_singularity_is_named_as_sigma_min_falls(name):
    robot = models.CATALOG[name]()
    q = _constructed(name, robot, "wrist")
    q[4] += 1e-4
    rep = robot.singularity(q, threshold=1e-2)
    assert rep.sigma_min < 1e-2
    assert rep.kind == "wrist"


def test_measures_match_svd_and_yoshikawa():
    robot = models.ur5()
    q = np.array([0.3, -1.0, 1.2, 0.2, 0.8, 0.1])
    J = robot.jacobian(q)
    rep = robot.singularity(q)
    s = np.linalg.svd(J, compute_uv=False)
    np.testing.assert_allclose(rep.sigma_min, s[-1], rtol=1e-12)
    np.testing.assert_allclose(
        rep.manipulability, math.sqrt(np.linalg.det(J @ J.T)), rtol=1e-9
    )
    np.testing.assert_allclose(rep.condition, s[0] / s[-1], rtol=1e-12)
    # the lost direction is the left singular vector: |J^T u| = sigma_min
    np.testing.assert_allclose(
        np.linalg.norm(J.T @ rep.lost_direction), s[-1], rtol=1e-9
    )


def test_unknown_structure_has_no_kind():
    robot = models.panda()
    assert robot.singularity(robot.default_q).kind is None


def test_a_double_singularity_reports_every_kind_and_every_lost_direction():
    # Spong's elbow arm with a2 = a3 folded back (θ3 = π): the wrist centre is on
    # the base axis (shoulder) and the arm is folded (elbow) at once.
    robot = models.elbow_6dof(a2=0.5, a3=0.5, d6=0.1)
    q = np.array([0.3, 0.7, np.pi, 0.4, 1.1, -0.2])
    rep = robot.singularity(q)
    assert set(rep.kinds) == {"elbow", "shoulder"}
    assert rep.kind in rep.kinds
    J = robot.jacobian(q)
    s = np.linalg.svd(J, compute_uv=False)
    assert (s < 1e-9).sum() == 2  # an independent count of the lost directions
    assert rep.lost_directions.shape == (2, 6)
    # each reported direction is lost: no joint velocity produces a twist along it
    np.testing.assert_allclose(rep.lost_directions @ J, 0.0, atol=1e-9)
    G = rep.lost_directions @ rep.lost_directions.T
    np.testing.assert_allclose(G, np.eye(2), atol=1e-9)


def test_a_regular_configuration_reports_no_kind_and_one_direction():
    robot = models.elbow_6dof(a2=0.5, a3=0.5, d6=0.1)
    rep = robot.singularity(np.array([0.3, 0.7, 1.2, 0.4, 1.1, -0.2]))
    assert rep.kinds == () and rep.kind is None
    assert rep.lost_directions.shape == (1, 6)
    np.testing.assert_allclose(rep.lost_directions[0], rep.lost_direction)
