"""FK and Jacobians against independent oracles (elementary transforms, FD)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robots import DHLink, from_dh, models

FK_TOL = 1e-12
FD_TOL = 1e-6
RNG_SEED = 20261212


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    T = np.eye(4)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    T = np.eye(4)
    T[0:2, 0:2] = [[c, -s], [s, c]]
    return T


def trans(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def a_standard(link: DHLink, q: float) -> np.ndarray:
    """Spong: A_i = Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)."""
    if link.joint == "revolute":
        theta, d = link.theta + link.offset + q, link.d
    else:
        theta, d = link.theta, link.d + link.offset + q
    return rot_z(theta) @ trans(z=d) @ trans(x=link.a) @ rot_x(link.alpha)


def a_modified(link: DHLink, q: float) -> np.ndarray:
    """Craig: A_i = Rot_x(alpha_{i-1}) Trans_x(a_{i-1}) Rot_z(theta_i) Trans_z(d_i)."""
    if link.joint == "revolute":
        theta, d = link.theta + link.offset + q, link.d
    else:
        theta, d = link.theta, link.d + link.offset + q
    return rot_x(link.alpha) @ trans(x=link.a) @ rot_z(theta) @ trans(z=d)


SPATIAL = ["elbow_6dof", "ur5", "puma560", "panda", "cartesian_ppp", "planar_3r"]


@pytest.mark.parametrize("name", SPATIAL + ["planar_2r"])
def test_fk_all_equals_product_of_link_transforms(name):
    robot = models.CATALOG[name]()
    a_fn = a_modified if robot.convention == "modified" else a_standard
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(20):
        q = robot.random_q(rng)
        frames = robot.fk_all(q)
        T = np.eye(4)
        for i, (link, qi) in enumerate(zip(robot.links, q, strict=True)):
            T = T @ a_fn(link, qi)
            np.testing.assert_allclose(frames[i], T, atol=FK_TOL)
        np.testing.assert_allclose(robot.fk(q), T @ robot.tool, atol=FK_TOL)


def test_ppp_closed_form_pose():
    # Derived by hand from the DH rows (0,-90°,d1,0), (0,90°,d2,90°), (0,0,d3,-90°):
    # R = [[0,0,1],[-1,0,0],[0,-1,0]], p = (d3, d2, d1).
    robot = models.cartesian_ppp()
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(10):
        d1, d2, d3 = rng.uniform(0, 1, 3)
        expected = np.array(
            [[0, 0, 1, d3], [-1, 0, 0, d2], [0, -1, 0, d1], [0, 0, 0, 1]], dtype=float
        )
        np.testing.assert_allclose(robot.fk([d1, d2, d3]), expected, atol=FK_TOL)


def test_ur5_zero_configuration_closed_form():
    # With all theta = 0 the UR DH table gives x = a2 + a3, y = -(d4 + d6),
    # z = d1 - d5, tool z axis along -y0.
    robot = models.ur5()
    T = robot.fk(np.zeros(6))
    np.testing.assert_allclose(
        T[:3, 3],
        [-0.425 - 0.39225, -(0.10915 + 0.0823), 0.089159 - 0.09465],
        atol=1e-12,
    )
    np.testing.assert_allclose(T[:3, 2], [0, -1, 0], atol=1e-12)


def test_panda_zero_configuration_flange():
    # Franka modified DH at q = 0: flange at x = a4 + a5 + a7 = 0.088,
    # z = d1 + d3 + d5 - d_flange = 0.333 + 0.316 + 0.384 - 0.107, z axis down.
    robot = models.panda()
    T = robot.fk(np.zeros(7))
    np.testing.assert_allclose(
        T[:3, 3], [0.088, 0, 0.333 + 0.316 + 0.384 - 0.107], atol=1e-12
    )
    np.testing.assert_allclose(T[:3, :3], np.diag([1.0, -1.0, -1.0]), atol=1e-12)


def test_planar_2r_closed_form_fk():
    robot = models.planar_2r(l1=0.7, l2=0.4)
    for q1, q2 in [(0.3, -1.1), (2.0, 0.5), (-2.5, 3.0)]:
        p = robot.fk([q1, q2])[:3, 3]
        expected = [
            0.7 * math.cos(q1) + 0.4 * math.cos(q1 + q2),
            0.7 * math.sin(q1) + 0.4 * math.sin(q1 + q2),
            0.0,
        ]
        np.testing.assert_allclose(p, expected, atol=FK_TOL)


def test_modified_and_standard_tables_of_the_same_arm_agree():
    # planar 2R: standard rows (l1,0,0,q1),(l2,0,0,q2); modified rows
    # (0,0,0,q1),(l1,0,0,q2) with the tool Trans_x(l2).
    l1, l2 = 0.6, 0.45
    std = from_dh([DHLink(l1, 0, 0, 0), DHLink(l2, 0, 0, 0)])
    mod = from_dh(
        [DHLink(0, 0, 0, 0), DHLink(l1, 0, 0, 0)],
        convention="modified",
        tool=trans(x=l2),
    )
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(10):
        q = rng.uniform(-3, 3, 2)
        np.testing.assert_allclose(std.fk(q), mod.fk(q), atol=FK_TOL)
        np.testing.assert_allclose(std.jacobian(q), mod.jacobian(q), atol=FK_TOL)


def test_offsets_base_and_tool():
    base = rot_z(0.3) @ trans(0.1, -0.2, 0.5)
    tool = trans(z=0.12) @ rot_x(0.4)
    links = [
        DHLink(0.3, math.pi / 2, 0.2, 0.1, offset=0.25),
        DHLink(0.0, 0.0, 0.05, 0.2, "prismatic", offset=0.15),
    ]
    robot = from_dh(links, base=base, tool=tool)
    q = np.array([0.7, 0.3])
    expected = (
        base
        @ rot_z(0.1 + 0.25 + 0.7)
        @ trans(z=0.2)
        @ trans(x=0.3)
        @ rot_x(math.pi / 2)
        @ rot_z(0.2)
        @ trans(z=0.05 + 0.15 + 0.3)
        @ tool
    )
    np.testing.assert_allclose(robot.fk(q), expected, atol=FK_TOL)


def _skew_to_vec(S: np.ndarray) -> np.ndarray:
    return np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]]) / 2


@pytest.mark.parametrize("name", SPATIAL + ["planar_2r"])
def test_jacobian_matches_finite_differences(name):
    robot = models.CATALOG[name]()
    rng = np.random.default_rng(RNG_SEED)
    h = 1e-6
    for _ in range(10):
        q = robot.random_q(rng)
        J = robot.jacobian(q)
        assert J.shape == (6, robot.n)
        R = robot.fk(q)[:3, :3]
        J_fd = np.empty((6, robot.n))
        for i in range(robot.n):
            dq = np.zeros(robot.n)
            dq[i] = h
            Tp, Tm = robot.fk(q + dq), robot.fk(q - dq)
            J_fd[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            J_fd[3:, i] = _skew_to_vec((Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ R.T)
        np.testing.assert_allclose(J, J_fd, atol=FD_TOL)


def test_jacobian_columns_follow_the_textbook_construction():
    # Spong (4.x): revolute column [z_{i-1} x (o_n - o_{i-1}); z_{i-1}],
    # prismatic column [z_{i-1}; 0], in the base frame.
    robot = models.elbow_6dof()
    q = np.array([0.3, -0.5, 1.1, 0.4, -0.8, 0.2])
    frames = np.concatenate([np.eye(4)[None], robot.fk_all(q)])
    o_n = robot.fk(q)[:3, 3]
    J = robot.jacobian(q)
    for i in range(6):
        z, o = frames[i][:3, 2], frames[i][:3, 3]
        np.testing.assert_allclose(J[:3, i], np.cross(z, o_n - o), atol=1e-12)
        np.testing.assert_allclose(J[3:, i], z, atol=1e-12)
    ppp = models.cartesian_ppp()
    qp = np.array([0.2, 0.4, 0.6])
    fr = np.concatenate([np.eye(4)[None], ppp.fk_all(qp)])
    Jp = ppp.jacobian(qp)
    for i in range(3):
        np.testing.assert_allclose(Jp[:3, i], fr[i][:3, 2], atol=1e-12)
        np.testing.assert_allclose(Jp[3:, i], 0, atol=1e-12)


def test_fk_and_jacobian_agrees_with_separate_calls():
    robot = models.panda()
    q = robot.random_q(3)
    T, J = robot.fk_and_jacobian(q)
    np.testing.assert_allclose(T, robot.fk(q), atol=FK_TOL)
    np.testing.assert_allclose(J, robot.jacobian(q), atol=FK_TOL)


def test_results_do_not_alias_internal_buffers():
    robot = models.ur5()
    q1, q2 = robot.random_q(1), robot.random_q(2)
    T1 = robot.fk(q1)
    J1 = robot.jacobian(q1)
    D1 = robot.mass_matrix(q1)
    T1c, J1c, D1c = T1.copy(), J1.copy(), D1.copy()
    robot.fk(q2)
    robot.jacobian(q2)
    robot.mass_matrix(q2)
    np.testing.assert_array_equal(T1, T1c)
    np.testing.assert_array_equal(J1, J1c)
    np.testing.assert_array_equal(D1, D1c)
