"""Properties of random DH robots (issue 8): kinematics and dynamics identities.

The catalog robots are covered in tests/robots; here hypothesis draws random chains
(1-7 joints, mixed revolute/prismatic, both DH conventions, random geometry,
inertia, COM and optional motor inertia) and checks every result against an
independent oracle: elementary transforms written out below, finite differences,
or an identity of Lagrangian mechanics.

Tolerances. Finite differences use central steps h = 1e-6: truncation error is
O(h²·|third derivative|) ≈ 1e-12 and rounding error O(eps·|f|/h) ≈ 2e-10·|f|, so
FD oracles are compared at 1e-6 relative to the magnitude of the quantity
differentiated (D, P or the reach), leaving >1000x margin. Identities that hold
to rounding (C = Σ c_ijk q̇_i, symmetry, URDF round trip) use 1e-10 relative.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from robots import from_urdf

from .strategies import bounded, robot_cases, robots_with_states, seeded_case, states

H = 1e-6  # central-difference step [rad or m]
FD_RTOL = 1e-6  # FD oracle, relative to the differentiated quantity (see docstring)
ID_RTOL = 1e-10  # identities that hold to rounding, relative to the magnitudes
FK_RTOL = 1e-12  # FK vs elementary products, relative to the reach


# ----------------------------------------------------------------- the oracle
def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def trans_x(x: float) -> np.ndarray:
    T = np.eye(4)
    T[0, 3] = x
    return T


def trans_z(z: float) -> np.ndarray:
    T = np.eye(4)
    T[2, 3] = z
    return T


def link_transform(link, qi: float, convention: str) -> np.ndarray:
    """A_i from the DH row: θ = q + offset + theta (revolute), d = q + offset + d."""
    if link.joint == "revolute":
        theta, d = link.theta + link.offset + qi, link.d
    else:
        theta, d = link.theta, link.d + link.offset + qi
    if convention == "standard":
        return rot_z(theta) @ trans_z(d) @ trans_x(link.a) @ rot_x(link.alpha)
    return rot_x(link.alpha) @ trans_x(link.a) @ rot_z(theta) @ trans_z(d)


def oracle_frames(case, q) -> list[np.ndarray]:
    """[T_world_0, T_world_1, ..., T_world_n] by explicit products."""
    frames = [case.base.copy()]
    for link, qi in zip(case.links, q, strict=True):
        frames.append(frames[-1] @ link_transform(link, qi, case.convention))
    return frames


def skew_to_vec(S: np.ndarray) -> np.ndarray:
    return 0.5 * np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]])


def fd_jacobian(robot, q, h=H) -> np.ndarray:
    """[linear; angular] by central differences of fk; ω from (dR/dq) Rᵀ."""
    n = robot.n
    R = robot.fk(q)[:3, :3]
    J = np.empty((6, n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        Tp, Tm = robot.fk(q + e), robot.fk(q - e)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        J[3:, i] = skew_to_vec((Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ R.T)
    return J


def dD_dq(robot, q, h=H) -> np.ndarray:
    """(n, n, n) with [i] = ∂D/∂q_i by central differences."""
    n = robot.n
    out = np.empty((n, n, n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        out[i] = (robot.mass_matrix(q + e) - robot.mass_matrix(q - e)) / (2 * h)
    return out


def mag(*arrays) -> float:
    """Largest absolute entry among the arrays, at least 1 (for relative tols)."""
    return max([1.0] + [float(np.abs(a).max()) for a in arrays])


# ----------------------------------------------------------------- kinematics
@bounded(60)
@given(robots_with_states())
def test_fk_all_equals_product_of_elementary_transforms(sample):
    case, q, _, _ = sample
    oracle = oracle_frames(case, q)
    tol = FK_RTOL * case.reach(q)
    frames = case.robot.fk_all(q)
    assert frames.shape == (case.n, 4, 4)
    for i in range(case.n):
        np.testing.assert_allclose(frames[i], oracle[i + 1], rtol=0, atol=tol)
    tool = oracle[-1] @ case.tool
    np.testing.assert_allclose(case.robot.fk(q), tool, rtol=0, atol=tol)


@bounded(40)
@given(robots_with_states())
def test_jacobian_equals_finite_differences_of_fk(sample):
    case, q, _, _ = sample
    # (6, n) even for n = 1 is checked in test_result_shapes_for_every_n; here values
    J = np.reshape(case.robot.jacobian(q), (6, case.n))
    # FD error ≈ eps·reach/h (rounding of positions of size `reach`) + h²·reach
    np.testing.assert_allclose(
        J, fd_jacobian(case.robot, q), rtol=0, atol=FD_RTOL * case.reach(q)
    )


@bounded(40)
@given(robots_with_states())
def test_jacobian_columns_follow_joint_axes_of_the_oracle_frames(sample):
    # Spong: revolute column [z × (p_tool − o); z], prismatic [z; 0], where (o, z)
    # is the joint's axis: frame i-1 (standard) or frame i (modified).
    case, q, _, _ = sample
    frames = oracle_frames(case, q)
    p_tool = (frames[-1] @ case.tool)[:3, 3]
    J = np.reshape(case.robot.jacobian(q), (6, case.n))
    tol = FK_RTOL * 10 * case.reach(q)
    for i, link in enumerate(case.links):
        axis_frame = frames[i] if case.convention == "standard" else frames[i + 1]
        z, o = axis_frame[:3, 2], axis_frame[:3, 3]
        if link.joint == "revolute":
            expected = np.concatenate([np.cross(z, p_tool - o), z])
        else:
            expected = np.concatenate([z, np.zeros(3)])
        np.testing.assert_allclose(J[:, i], expected, rtol=0, atol=tol)


@bounded(30)
@given(robots_with_states())
def test_fk_and_jacobian_agrees_with_separate_calls(sample):
    case, q, _, _ = sample
    T, J = case.robot.fk_and_jacobian(q)
    np.testing.assert_array_equal(T, case.robot.fk(q))
    np.testing.assert_array_equal(J, case.robot.jacobian(q))


# ------------------------------------------------------------------- dynamics
@bounded(60)
@given(robots_with_states())
def test_mass_matrix_is_symmetric_positive_definite(sample):
    # Every link has mass > 0 and a positive-definite inertia, and joint k moves
    # link k, so the stacked link Jacobians have full column rank: D ≻ 0.
    case, q, _, _ = sample
    D = case.robot.mass_matrix(q)
    assert D.shape == (case.n, case.n)
    assert np.isfinite(D).all()
    np.testing.assert_allclose(D, D.T, rtol=0, atol=ID_RTOL * mag(D))
    assert np.linalg.eigvalsh(D).min() > 0
    np.linalg.cholesky(D)  # raises LinAlgError if D is not PD


@bounded(50)
@given(robots_with_states())
def test_ddot_minus_two_c_is_skew_symmetric(sample):
    case, q, qd, _ = sample
    robot = case.robot
    D_dot = (robot.mass_matrix(q + H * qd) - robot.mass_matrix(q - H * qd)) / (2 * H)
    N = D_dot - 2 * robot.coriolis(q, qd)
    # Ḋ = Σ ∂D/∂q_i q̇_i: FD error ∝ |D|·|q̇|
    tol = FD_RTOL * mag(robot.mass_matrix(q)) * mag(qd)
    np.testing.assert_allclose(N + N.T, 0, rtol=0, atol=tol)


@bounded(50)
@given(robots_with_states())
def test_christoffel_contracted_with_qd_is_coriolis(sample):
    case, q, qd, _ = sample
    c = case.robot.christoffel(q)
    C = case.robot.coriolis(q, qd)
    assert c.shape == (case.n,) * 3
    np.testing.assert_allclose(
        np.einsum("ijk,i->kj", c, qd), C, rtol=0, atol=ID_RTOL * mag(c) * mag(qd)
    )


@bounded(40)
@given(robots_with_states())
def test_christoffel_symbols_match_the_definition(sample):
    # c_ijk = ½(∂d_kj/∂q_i + ∂d_ki/∂q_j − ∂d_ij/∂q_k), dD/dq by central differences
    case, q, _, _ = sample
    dD = dD_dq(case.robot, q)  # dD[i, a, b] = ∂d_ab/∂q_i
    c_def = 0.5 * (
        np.einsum("ikj->ijk", dD)  # ∂d_kj/∂q_i
        + np.einsum("jki->ijk", dD)  # ∂d_ki/∂q_j
        - np.einsum("kij->ijk", dD)  # ∂d_ij/∂q_k
    )
    tol = FD_RTOL * mag(case.robot.mass_matrix(q))
    np.testing.assert_allclose(case.robot.christoffel(q), c_def, rtol=0, atol=tol)


@bounded(50)
@given(robots_with_states())
def test_inverse_dynamics_equals_d_qdd_plus_c_qd_plus_g(sample):
    case, q, qd, qdd = sample
    r = case.robot
    D, C, g = r.mass_matrix(q), r.coriolis(q, qd), r.gravity(q)
    tau = r.inverse_dynamics(q, qd, qdd)
    scale = mag(D) * mag(qdd) + mag(C) * mag(qd) + mag(g)
    np.testing.assert_allclose(tau, D @ qdd + C @ qd + g, rtol=0, atol=ID_RTOL * scale)
    np.testing.assert_allclose(
        r.nonlinear_effects(q, qd), C @ qd + g, rtol=0, atol=ID_RTOL * scale
    )


@bounded(50)
@given(robots_with_states(), st.data())
def test_inverse_of_forward_dynamics_is_the_identity(sample, data):
    # tau -> qdd = FD(tau) -> ID(qdd) == tau. ABA is backward stable, so the
    # residual is ~eps·(|D|·|qdd| + |C q̇| + |g| + |tau|), whatever cond(D) is.
    case, q, qd, _ = sample
    r = case.robot
    tau = data.draw(st.lists(st.floats(-50, 50), min_size=r.n, max_size=r.n))
    tau = np.array(tau)
    qdd = r.forward_dynamics(q, qd, tau)
    assert np.isfinite(qdd).all()
    scale = mag(r.mass_matrix(q)) * mag(qdd) + mag(r.nonlinear_effects(q, qd), tau)
    np.testing.assert_allclose(
        r.inverse_dynamics(q, qd, qdd), tau, rtol=0, atol=1e-9 * scale
    )
    # and the other way round, checked in torque space for the same reason
    qdd2 = r.forward_dynamics(q, qd, r.inverse_dynamics(q, qd, qdd))
    np.testing.assert_allclose(
        r.mass_matrix(q) @ (qdd2 - qdd), 0, rtol=0, atol=1e-9 * scale
    )


@bounded(40)
@given(robots_with_states())
def test_gravity_is_gradient_of_potential_energy(sample):
    case, q, _, _ = sample
    r = case.robot
    n = r.n
    g_fd = np.empty(n)
    for i in range(n):
        e = np.zeros(n)
        e[i] = H
        g_fd[i] = (r.potential_energy(q + e) - r.potential_energy(q - e)) / (2 * H)
    # |P| <= M·|g0|·(reach + COM offsets); FD error relative to that
    p_scale = case.total_mass() * 9.81 * (case.reach(q) + 2 * case.n)
    np.testing.assert_allclose(r.gravity(q), g_fd, rtol=0, atol=FD_RTOL * p_scale)


@bounded(30)
@given(robots_with_states())
def test_kinetic_energy_is_half_qd_d_qd_and_power_of_gravity(sample):
    # K = ½ q̇ᵀ D q̇ ≥ 0; and d/dt P along q̇ is gᵀ q̇ (chain rule on the FD of P)
    case, q, qd, _ = sample
    r = case.robot
    D = r.mass_matrix(q)
    K = r.kinetic_energy(q, qd)
    assert K >= 0
    np.testing.assert_allclose(K, 0.5 * qd @ D @ qd, rtol=ID_RTOL, atol=ID_RTOL)
    dP = (r.potential_energy(q + H * qd) - r.potential_energy(q - H * qd)) / (2 * H)
    p_scale = case.total_mass() * 9.81 * (case.reach(q) + 2 * case.n) * mag(qd)
    np.testing.assert_allclose(dP, r.gravity(q) @ qd, rtol=0, atol=FD_RTOL * p_scale)


@bounded(40)
@given(robots_with_states(motor=False))
def test_results_are_finite(sample):
    case, q, qd, qdd = sample
    r = case.robot
    outputs = [
        r.fk(q),
        r.fk_all(q),
        r.jacobian(q),
        r.mass_matrix(q),
        r.coriolis(q, qd),
        r.christoffel(q),
        r.gravity(q),
        r.inverse_dynamics(q, qd, qdd),
        r.forward_dynamics(q, qd, qdd),
        r.nonlinear_effects(q, qd),
    ]
    for out in outputs:
        assert np.isfinite(out).all()


@pytest.mark.parametrize("n", range(1, 8))
def test_result_shapes_for_every_n(n):
    # API.md: jacobian (6, n), fk_all (n, 4, 4), D and C (n, n), christoffel
    # (n, n, n); vectors (n,) -- including the 1-joint chain.
    case = seeded_case(n, seed=n)
    r, q = case.robot, np.full(n, 0.3)
    assert r.fk(q).shape == (4, 4)
    assert r.fk_all(q).shape == (n, 4, 4)
    assert r.mass_matrix(q).shape == (n, n)
    assert r.coriolis(q, q).shape == (n, n)
    assert r.christoffel(q).shape == (n, n, n)
    for vec in (r.gravity(q), r.inverse_dynamics(q, q, q), r.nonlinear_effects(q, q)):
        assert vec.shape == (n,)
    assert r.forward_dynamics(q, q, q).shape == (n,)
    assert r.jacobian(q).shape == (6, n)
    assert r.fk_and_jacobian(q)[1].shape == (6, n)
    rep = r.singularity(q)
    assert rep.singular_values.shape == (min(6, n),)


@bounded(40)
@given(robots_with_states())
def test_singularity_report_matches_the_svd_of_the_jacobian(sample):
    case, q, _, _ = sample
    r = case.robot
    s = np.linalg.svd(np.reshape(r.jacobian(q), (6, case.n)), compute_uv=False)
    rep = r.singularity(q)
    tol = ID_RTOL * mag(s)
    np.testing.assert_allclose(rep.singular_values, s, rtol=0, atol=tol)
    np.testing.assert_allclose(rep.sigma_min, s[-1], rtol=0, atol=tol)
    np.testing.assert_allclose(rep.manipulability, np.prod(s), rtol=1e-9, atol=0)
    assert math.isfinite(rep.sigma_min) and math.isfinite(rep.manipulability)
    assert rep.is_singular == (s[-1] < rep.threshold)


@bounded(30)
@given(robots_with_states())
def test_motor_inertia_adds_reflected_inertia_to_the_diagonal(sample):
    # D(with rotors) − D(without) = diag(J_m·N²) exactly; τ differs by J_m·N²·q̈
    case, q, qd, qdd = sample
    bare = case.build(links=[_no_motor(L) for L in case.links])
    reflected = np.array([L.motor_inertia * L.gear_ratio**2 for L in case.links])
    D, D0 = case.robot.mass_matrix(q), bare.mass_matrix(q)
    np.testing.assert_allclose(
        D - D0, np.diag(reflected), rtol=0, atol=ID_RTOL * mag(D)
    )
    np.testing.assert_allclose(
        case.robot.inverse_dynamics(q, qd, qdd) - bare.inverse_dynamics(q, qd, qdd),
        reflected * qdd,
        rtol=0,
        atol=ID_RTOL * mag(D) * mag(qdd, qd) ** 2,
    )


def _no_motor(link):
    from dataclasses import replace

    return replace(link, motor_inertia=0.0, gear_ratio=1.0)


# --------------------------------------------------------- URDF round trip
@bounded(30)
@given(robot_cases(motor=False), st.data())
def test_to_urdf_round_trip_agrees_with_dh(case, data):
    # URDF cannot hold motor inertia, hence motor=False.
    dh = case.robot
    urdf = from_urdf(dh.to_urdf(), gravity=case.gravity)
    assert urdf.n == dh.n
    assert urdf.joint_types == dh.joint_types
    for _ in range(3):
        q, qd, _ = data.draw(states(case))
        tol_k = 1e-10 * case.reach(q)
        np.testing.assert_allclose(urdf.fk(q), dh.fk(q), rtol=0, atol=tol_k)
        np.testing.assert_allclose(urdf.jacobian(q), dh.jacobian(q), rtol=0, atol=tol_k)
        D = dh.mass_matrix(q)
        np.testing.assert_allclose(
            urdf.mass_matrix(q), D, rtol=0, atol=ID_RTOL * mag(D)
        )
        C = dh.coriolis(q, qd)
        np.testing.assert_allclose(
            urdf.coriolis(q, qd), C, rtol=0, atol=ID_RTOL * mag(D) * mag(qd)
        )
        g = dh.gravity(q)
        np.testing.assert_allclose(urdf.gravity(q), g, rtol=0, atol=ID_RTOL * mag(g))
