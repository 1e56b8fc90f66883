"""Numerical edge cases of the robots core (issue 8).

Singular mass matrices, exactly singular Jacobians, tiny and huge link lengths,
angle wrapping, huge finite inputs, non-float64 inputs, and NaN/inf in every
argument of every hot Robot method.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from robots import ArmtrackError, DHLink, from_dh
from robots.errors import InvalidArgument, SingularMassMatrix

from .strategies import (
    RobotCase,
    bounded,
    configurations,
    dh_links,
    finite,
    robot_cases,
    seeded_case,
    vectors,
)
from .test_random_robots import mag, oracle_frames

H = 1e-6
FK_RTOL = 1e-12  # FK vs elementary products, relative to the reach
ID_RTOL = 1e-10  # identities that hold to rounding, relative to the magnitudes
FD_RTOL = 1e-6  # central-difference oracles (see test_random_robots)


# ------------------------------------------------------- singular mass matrix
@bounded(40)
@given(robot_cases(motor=False), st.data())
def test_massless_distal_links_make_forward_dynamics_raise(case, data):
    # Links k..n without mass or inertia: rows/columns k.. of D are exactly zero
    # (every term of D_ij is a distal body's inertia), so q̈_k is undefined.
    k = data.draw(st.integers(0, case.n - 1))
    links = [
        L if i < k else replace(L, mass=0.0, com=(0, 0, 0), inertia=np.zeros((3, 3)))
        for i, L in enumerate(case.links)
    ]
    robot = case.build(links=links)
    q = data.draw(configurations(case))
    qd = data.draw(vectors(case.n, 2.0))
    D = robot.mass_matrix(q)  # still returns: D itself is well defined
    assert np.isfinite(D).all()
    np.testing.assert_array_equal(D[k:, :], 0.0)
    np.testing.assert_array_equal(D[:, k:], 0.0)
    with pytest.raises(SingularMassMatrix, match="mass matrix .* is singular"):
        robot.forward_dynamics(q, qd, np.zeros(case.n))
    with pytest.raises(SingularMassMatrix, match="singular"):
        robot.forward_dynamics(list(q), list(qd), [1.0] * case.n)


@bounded(30)
@given(robot_cases(motor=False), st.data())
def test_motor_inertia_regularises_massless_distal_links(case, data):
    # The documented remedy: a rotor inertia makes D ≻ 0 again (diag block J_m N²).
    k = data.draw(st.integers(0, case.n - 1))
    links = [
        L
        if i < k
        else replace(
            L,
            mass=0.0,
            com=(0, 0, 0),
            inertia=np.zeros((3, 3)),
            motor_inertia=1e-4,
            gear_ratio=10.0,
        )
        for i, L in enumerate(case.links)
    ]
    robot = case.build(links=links)
    q = data.draw(configurations(case))
    qd = data.draw(vectors(case.n, 2.0))
    tau = data.draw(vectors(case.n, 10.0))
    D = robot.mass_matrix(q)
    np.testing.assert_allclose(D[k:, k:], 1e-2 * np.eye(case.n - k), rtol=0, atol=0)
    qdd = robot.forward_dynamics(q, qd, tau)
    scale = mag(D) * mag(qdd) + mag(tau, robot.nonlinear_effects(q, qd))
    np.testing.assert_allclose(
        robot.inverse_dynamics(q, qd, qdd), tau, rtol=0, atol=1e-9 * scale
    )


# --------------------------------------------------------- singular Jacobians
@bounded(30)
@given(finite(0.05, 2.0), finite(0.05, 2.0), finite(-math.pi, math.pi))
def test_planar_2r_folded_and_stretched_is_singular(l1, l2, q1):
    # x-y task Jacobian [[-l1 s1 - l2 s12, -l2 s12], [l1 c1 + l2 c12, l2 c12]] has
    # det = l1 l2 sin q2: zero at q2 = 0 and pi (up to sin(pi) = 1.2e-16).
    arm = from_dh([DHLink(l1, 0, 0, 0), DHLink(l2, 0, 0, 0)], task_rows=(0, 1))
    for q2 in (0.0, math.pi, -math.pi):
        J = arm.jacobian([q1, q2])
        assert np.isfinite(J).all()
        rep = arm.singularity([q1, q2])
        assert rep.sigma_min <= 1e-12 * (l1 + l2)
        assert rep.is_singular
        assert rep.manipulability <= 1e-12 * (l1 + l2) ** 2
        assert math.isfinite(rep.sigma_min)
    rep = arm.singularity([q1, math.pi / 2])
    # σ_min ≥ |det| / σ_max ≥ l1 l2 / (l1 + 2 l2) > 1e-3 for these lengths
    assert rep.sigma_min >= 0.999 * l1 * l2 / (l1 + 2 * l2)
    assert not rep.is_singular


@st.composite
def parallel_prismatic_cases(draw):
    """A chain (n <= 6) with two consecutive prismatic joints on parallel axes."""
    conv = draw(st.sampled_from(["standard", "modified"]))
    prefix = [draw(dh_links()) for _ in range(draw(st.integers(0, 2)))]
    suffix = [draw(dh_links()) for _ in range(draw(st.integers(0, 2)))]
    p1 = draw(dh_links(joint="prismatic"))
    p2 = draw(dh_links(joint="prismatic"))
    # standard: joint k+1 moves along z_k = z_{k-1} Rot_z(θ_k) Rot_x(α_k) -> α_k = 0;
    # modified: row k+1 holds α_k, the twist between the two joint axes -> α = 0.
    if conv == "standard":
        p1 = replace(p1, alpha=0.0)
    else:
        p2 = replace(p2, alpha=0.0)
    links = prefix + [p1, p2] + suffix
    return RobotCase(links, conv, np.eye(4), np.eye(4), np.array([0, 0, -9.81])), len(
        prefix
    )


@bounded(40)
@given(parallel_prismatic_cases(), st.data())
def test_parallel_prismatic_joints_give_identical_columns_and_singularity(sample, data):
    case, k = sample
    q = data.draw(configurations(case))
    J = np.reshape(case.robot.jacobian(q), (6, case.n))
    assert np.isfinite(J).all()
    np.testing.assert_allclose(J[:, k], J[:, k + 1], rtol=0, atol=1e-14)
    np.testing.assert_allclose(J[3:, k], 0.0, atol=0)
    # rank <= n - 1 < min(6, n): the smallest singular value vanishes to rounding
    rep = case.robot.singularity(q)
    assert rep.sigma_min <= 1e-13 * mag(J) * case.n
    assert rep.is_singular
    assert math.isfinite(rep.condition) or rep.condition == math.inf


@bounded(30)
@given(st.lists(dh_links(), min_size=2, max_size=2), finite(-1, 1), st.data())
def test_tool_on_last_revolute_axis_gives_a_zero_position_column(links, d, data):
    # Standard DH, last row (a=0, α=0, d): the tool sits on z_{n-1}, the axis of
    # joint n, so its linear column z × (d z) is zero and the 3-row position
    # Jacobian loses rank.
    last = DHLink(0.0, 0.0, d, 0.3, "revolute", mass=1.0, inertia=np.eye(3) * 0.1)
    robot = from_dh([*links, last], task_rows=(0, 1, 2))
    case = RobotCase([*links, last], "standard", np.eye(4), np.eye(4), np.zeros(3))
    q = data.draw(configurations(case))
    J = robot.jacobian(q)
    assert np.isfinite(J).all()
    np.testing.assert_allclose(J[:3, 2], 0.0, rtol=0, atol=1e-14 * case.reach(q))
    rep = robot.singularity(q)
    assert rep.sigma_min <= 1e-13 * case.reach(q)
    assert rep.is_singular


# ------------------------------------------------------ tiny and huge lengths
SCALES = [1e-4, 1e-3, 1e-2, 1.0, 10.0, 1e2]


def scaled(case: RobotCase, s: float) -> RobotCase:
    """The geometrically similar robot: lengths × s, inertias × s², masses kept."""
    links = [
        replace(
            L,
            a=L.a * s,
            d=L.d * s,
            offset=L.offset * s if L.joint == "prismatic" else L.offset,
            com=tuple(c * s for c in L.com),
            inertia=np.asarray(L.inertia) * s**2,
        )
        for L in case.links
    ]
    base, tool = case.base.copy(), case.tool.copy()
    base[:3, 3] *= s
    tool[:3, 3] *= s
    return RobotCase(links, case.convention, base, tool, case.gravity, s)


def assert_pose_close(T, T_ref, reach):
    # rotation entries are O(1) whatever the size; translations scale with reach
    np.testing.assert_allclose(T[..., :3, :3], T_ref[..., :3, :3], rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        T[..., :3, 3], T_ref[..., :3, 3], rtol=0, atol=FK_RTOL * reach
    )


@bounded(60)
@given(robot_cases(motor=False), st.sampled_from(SCALES), st.data())
def test_fk_and_jacobian_keep_relative_accuracy_at_any_length_scale(case, s, data):
    big = scaled(case, s)
    q = data.draw(configurations(big))
    frames = oracle_frames(big, q)
    reach = big.reach(q)
    assert_pose_close(big.robot.fk_all(q), np.array(frames[1:]), reach)
    assert_pose_close(big.robot.fk(q), frames[-1] @ big.tool, reach)
    # Jacobian against the textbook columns built from the oracle frames: linear
    # rows scale with reach (revolute) or are unit vectors (prismatic).
    J = np.reshape(big.robot.jacobian(q), (6, big.n))
    p_tool = (frames[-1] @ big.tool)[:3, 3]
    for i, link in enumerate(big.links):
        axis = frames[i] if big.convention == "standard" else frames[i + 1]
        z, o = axis[:3, 2], axis[:3, 3]
        if link.joint == "revolute":
            lin, ang = np.cross(z, p_tool - o), z
        else:
            lin, ang = z, np.zeros(3)
        np.testing.assert_allclose(J[:3, i], lin, rtol=0, atol=10 * FK_RTOL * reach)
        np.testing.assert_allclose(J[3:, i], ang, rtol=0, atol=1e-12)


@bounded(40)
@given(robot_cases(motor=False), st.sampled_from(SCALES), st.data())
def test_dynamics_obey_the_similarity_law_at_any_length_scale(case, s, data):
    # Lengths × s, inertias × s², masses fixed: with S = diag(1 rev, s pris) and
    # q = S q̃, the kinetic energy scales by s² and the potential by s, so
    #   D_s(q) = s² S⁻¹ D_1(q̃) S⁻¹,  C_s = s² S⁻¹ C_1(q̃, q̃̇) S⁻¹,  g_s = s S⁻¹ g_1.
    # Compared in the scaled coordinates, where both sides are O(1).
    unit, big = case, scaled(case, s)
    S = np.where(case.is_prismatic, s, 1.0)
    q1 = data.draw(configurations(unit))
    qd1 = data.draw(vectors(case.n, 2.0))
    q, qd = S * q1, S * qd1
    D1, C1, g1 = (
        unit.robot.mass_matrix(q1),
        unit.robot.coriolis(q1, qd1),
        unit.robot.gravity(q1),
    )
    D = big.robot.mass_matrix(q)
    C = big.robot.coriolis(q, qd)
    g = big.robot.gravity(q)
    Sm = np.diag(S)
    np.testing.assert_allclose(Sm @ D @ Sm / s**2, D1, rtol=0, atol=ID_RTOL * mag(D1))
    np.testing.assert_allclose(
        Sm @ C @ Sm / s**2, C1, rtol=0, atol=ID_RTOL * mag(D1) * mag(qd1)
    )
    np.testing.assert_allclose(
        S * g / s, g1, rtol=0, atol=ID_RTOL * mag(g1) * (1 + case.n)
    )
    # and the identities at scale s, with tolerances relative to |D_s|:
    # Ḋ along q̇ = S q̃̇ by central differences (the step moves prismatic joints
    # by H·s·q̃̇, proportionate to the robot's size)
    D_dot = big.robot.mass_matrix(q + H * qd) - big.robot.mass_matrix(q - H * qd)
    N = D_dot / (2 * H) - 2 * C
    # Ḋ entries are ~ s²·|D1|·|q̇̃| / S_i S_j; check skewness in scaled coordinates
    Ns = Sm @ N @ Sm / s**2
    np.testing.assert_allclose(Ns + Ns.T, 0, rtol=0, atol=FD_RTOL * mag(D1) * mag(qd1))
    c = big.robot.christoffel(q)
    np.testing.assert_allclose(
        np.einsum("ijk,i->kj", c, qd), C, rtol=0, atol=ID_RTOL * mag(c) * mag(qd)
    )
    tau = big.robot.inverse_dynamics(q, qd, np.zeros(case.n))
    qdd = big.robot.forward_dynamics(q, qd, tau)
    # τ = C q̇ + g, so q̈ = 0; in scaled coordinates q̈̃ = S⁻¹ q̈ is O(1)
    np.testing.assert_allclose(qdd / S, 0, rtol=0, atol=1e-8 * (1 + mag(g1, C1)))


# ------------------------------------------------------------------ wrapping
@st.composite
def near_pi(draw):
    return draw(
        st.sampled_from(
            [math.pi, -math.pi, math.pi - 1e-12, -math.pi + 1e-12, 3.0, -3.0]
        )
    )


@bounded(50)
@given(robot_cases(), st.data())
def test_revolute_angles_wrap_consistently(case, data):
    # q and q + 2πk (revolute joints only) are the same configuration. The
    # argument of cos/sin carries a rounding error eps·|q + 2πk| ≈ 1e-14 rad,
    # moved by lever arms up to the reach.
    q = np.array(
        [
            data.draw(near_pi()) if L.joint == "revolute" else data.draw(finite(-1, 1))
            for L in case.links
        ]
    )
    k = np.array([data.draw(st.integers(-5, 5)) for _ in case.links])
    q2 = np.where(case.is_prismatic, q, q + 2 * math.pi * k)
    r = case.robot
    tol = 1e-12 * case.reach(q)
    np.testing.assert_allclose(r.fk(q2), r.fk(q), rtol=0, atol=tol)
    np.testing.assert_allclose(r.fk_all(q2), r.fk_all(q), rtol=0, atol=tol)
    np.testing.assert_allclose(r.jacobian(q2), r.jacobian(q), rtol=0, atol=tol)
    D = r.mass_matrix(q)
    np.testing.assert_allclose(
        r.mass_matrix(q2), D, rtol=0, atol=1e-12 * mag(D) * case.reach(q)
    )
    g = r.gravity(q)
    np.testing.assert_allclose(
        r.gravity(q2), g, rtol=0, atol=1e-12 * mag(g) * case.reach(q)
    )
    # ±π are one configuration
    flip = np.where(case.is_prismatic, q, -np.sign(q) * math.pi)
    same = np.where(case.is_prismatic, q, np.sign(q) * math.pi)
    np.testing.assert_allclose(r.fk(flip), r.fk(same), rtol=0, atol=tol)


# ---------------------------------------------------------------- bad input
ROBOT = seeded_case(4, seed=8)  # joints R P R R
MASSLESS = from_dh(
    [
        DHLink(0.3, 0.4, 0.1, 0.0),
        DHLink(0.0, -1.2, 0.2, 0.5, "prismatic"),
        DHLink(0.5, 0.0, 0.0, 0.0),
    ]
)

# method -> argument names; every hot public Robot method taking joint vectors
SIGNATURES = {
    "fk": ("q",),
    "fk_all": ("q",),
    "jacobian": ("q",),
    "fk_and_jacobian": ("q",),
    "mass_matrix": ("q",),
    "coriolis": ("q", "qd"),
    "christoffel": ("q",),
    "gravity": ("q",),
    "inverse_dynamics": ("q", "qd", "qdd"),
    "forward_dynamics": ("q", "qd", "tau"),
    "nonlinear_effects": ("q", "qd"),
    "singularity": ("q",),
    "kinetic_energy": ("q", "qd"),
    "potential_energy": ("q",),
}
CALLS = [(m, i, a) for m, args in SIGNATURES.items() for i, a in enumerate(args)]
NONFINITE = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}


def _args(robot, method, rng=None):
    rng = rng or np.random.default_rng(0)
    return [rng.uniform(-1, 1, robot.n) for _ in SIGNATURES[method]]


def _as_float_list(result):
    """Flatten any Robot result (array, tuple of arrays, report, float)."""
    if hasattr(result, "sigma_min"):
        return np.array(
            [result.sigma_min, result.manipulability, *result.singular_values]
        )
    if isinstance(result, tuple):
        return np.concatenate([np.ravel(x) for x in result])
    return np.ravel(np.asarray(result, dtype=float))


@pytest.mark.parametrize("robot", [ROBOT.robot, MASSLESS], ids=["mixed", "massless"])
@pytest.mark.parametrize("kind", ["ndarray", "list"])
@pytest.mark.parametrize("bad", NONFINITE, ids=list(NONFINITE))
@pytest.mark.parametrize("where", ["first", "middle", "last"])
@pytest.mark.parametrize(
    "method, pos, name", CALLS, ids=[f"{m}-{a}" for m, _, a in CALLS]
)
def test_nonfinite_input_raises_naming_the_argument(
    robot, kind, bad, where, method, pos, name
):
    args = _args(robot, method)
    index = {"first": 0, "middle": robot.n // 2, "last": robot.n - 1}[where]
    args[pos][index] = NONFINITE[bad]
    if kind == "list":
        args = [list(a) for a in args]
    with pytest.raises(InvalidArgument, match=rf"\b{name} must be finite") as info:
        getattr(robot, method)(*args)
    assert info.value.argument == name
    assert info.value.index == index
    assert isinstance(info.value, ArmtrackError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize("magnitude", [1e6, 1e100, 1e200, 1e300])
@pytest.mark.parametrize(
    "index", [0, 1, 3], ids=["revolute0", "prismatic1", "revolute3"]
)
@pytest.mark.parametrize(
    "method, pos, name", CALLS, ids=[f"{m}-{a}" for m, _, a in CALLS]
)
def test_huge_finite_input_works_or_raises_never_nan(
    magnitude, index, method, pos, name
):
    # Either a finite result or an ArmtrackError; never a silent NaN/inf. (The
    # project's pytest config turns RuntimeWarnings from robots.* into errors.)
    robot = ROBOT.robot
    args = _args(robot, method)
    args[pos][index] = magnitude * (-1) ** index
    try:
        result = getattr(robot, method)(*args)
    except ArmtrackError as err:
        # API.md: the error names the offending argument (here the only huge one)
        assert err.argument == name, f"{type(err).__name__} blames {err.argument!r}"
        return
    values = _as_float_list(result)
    assert np.isfinite(values).all(), f"{method} returned {values} for {name}"


INPUT_KINDS = {
    "list": list,
    "tuple": tuple,
    "int64": lambda v: np.asarray(v, dtype=np.int64),
    "int32": lambda v: np.asarray(v, dtype=np.int32),
    "float32": lambda v: np.asarray(v, dtype=np.float32),
    "strided view": lambda v: np.repeat(np.asarray(v, float), 2)[::2],
    "reversed view": lambda v: np.asarray(v, float)[::-1].copy()[::-1],
    "big-endian": lambda v: np.asarray(v, dtype=">f8"),
    "read-only": lambda v: _readonly(np.asarray(v, float)),
}


def _readonly(v):
    v.setflags(write=False)
    return v


@pytest.mark.parametrize("kind", INPUT_KINDS)
@pytest.mark.parametrize("method", SIGNATURES)
def test_array_likes_give_the_same_result_as_float64_arrays(kind, method):
    # integer-valued joint vectors so that every kind represents them exactly
    robot = ROBOT.robot
    rng = np.random.default_rng(5)
    ints = [rng.integers(-2, 3, robot.n) for _ in SIGNATURES[method]]
    ref = _as_float_list(getattr(robot, method)(*[i.astype(float) for i in ints]))
    out = _as_float_list(getattr(robot, method)(*[INPUT_KINDS[kind](i) for i in ints]))
    np.testing.assert_allclose(out, ref, rtol=1e-14, atol=1e-14 * mag(ref))
