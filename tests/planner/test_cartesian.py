"""lin / circ: tool on the line or arc, limits on dense samples, singularities."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from planner import (
    Limits,
    PlanningError,
    SingularPath,
    WorkLimitExceeded,
    circ,
    lin,
)
from planner.cartesian import MAX_GRID, MAX_SAMPLES
from robots import ArmtrackError, models
from robots.errors import InvalidArgument

DT = 1e-3
ON_PATH = 2e-5  # m: spline through 5 mm IK samples vs the exact line/arc


def _q_ur5():
    return np.array([0.1, -1.47, 1.67, -1.47, -1.47, 0.1])


def _dense_q(traj):
    t = np.append(np.arange(0.0, traj.duration, DT), traj.duration)
    return t, *traj.sample(t)


def test_lin_keeps_the_tool_on_the_line_with_slerped_orientation(ur5) -> None:
    q0 = _q_ur5()
    T0 = ur5.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += [0.15, -0.1, -0.1]
    T1[:3, :3] = Rotation.from_rotvec([0.0, 0.3, 0.2]).as_matrix() @ T0[:3, :3]
    traj = lin(ur5, q0, T1)
    _, q, qd, qdd = _dense_q(traj)
    P = np.array([ur5.fk(x) for x in q])
    d = T1[:3, 3] - T0[:3, 3]
    L = np.linalg.norm(d)
    rel = P[:, :3, 3] - T0[:3, 3]
    along = rel @ d / L
    off = rel - np.outer(along, d / L)
    assert np.linalg.norm(off, axis=1).max() <= ON_PATH
    assert along.min() >= -ON_PATH and along.max() <= L + ON_PATH
    # orientation on the geodesic, at the same fraction as the position
    total = Rotation.from_matrix(T1[:3, :3] @ T0[:3, :3].T).as_rotvec()
    rv = Rotation.from_matrix(P[:, :3, :3] @ T0[:3, :3].T).as_rotvec()
    frac = along / L
    np.testing.assert_allclose(rv, np.outer(frac, total), atol=1e-4)
    # ends exact, limits on dense samples (torque from the robot's dynamics)
    np.testing.assert_array_equal(traj.sample(0.0)[0], q0)
    np.testing.assert_allclose(ur5.fk(traj.sample(traj.duration)[0]), T1, atol=1e-6)
    assert (np.abs(qd) <= ur5.vlim * (1 + 1e-6)).all()
    assert (np.abs(qdd) <= ur5.alim * (1 + 1e-6)).all()
    tau = np.array([ur5.inverse_dynamics(*x) for x in zip(q, qd, qdd, strict=True)])
    assert (np.abs(tau) <= ur5.tau_lim * (1 + 1e-5)).all()


def test_sigma_profile_matches_the_robot(ur5) -> None:
    q0 = _q_ur5()
    T1 = ur5.fk(q0)
    T1[:3, 3] += [0.0, 0.2, 0.0]
    traj = lin(ur5, q0, T1)
    sig = traj.sigma
    assert sig is not None and sig.t.shape == sig.s.shape == sig.sigma_min.shape
    assert sig.s[0] == 0.0 and sig.s[-1] == 1.0
    q, _, _ = traj.sample(sig.t)
    ref = [ur5.singularity(x).sigma_min for x in q]
    np.testing.assert_allclose(sig.sigma_min, ref, rtol=1e-6, atol=1e-9)


def test_lin_raises_at_the_wrist_singularity_of_elbow_6dof() -> None:
    robot = models.elbow_6dof()
    qa = np.array([0.0, 0.6, -1.2, 0.2, 0.3, 0.1])
    qb = qa.copy()
    qb[4] = -0.3  # theta5 passes 0: wrist singularity halfway
    with pytest.raises(SingularPath, match=r"singularity at s = 0\.\d+") as err:
        lin(robot, qa, robot.fk(qb))
    e = err.value
    assert abs(e.s - 0.5) < 0.1
    assert e.sigma_min < e.threshold == 0.01
    assert e.pose.shape == (4, 4)
    assert e.kind == "wrist"
    # the reported pose is on the requested line
    T0, T1 = robot.fk(qa), robot.fk(qb)
    np.testing.assert_allclose(
        e.pose[:3, 3], T0[:3, 3] + e.s * (T1[:3, 3] - T0[:3, 3]), atol=1e-9
    )


def test_slow_and_damp_follow_the_line_into_the_wrist_singularity() -> None:
    robot = models.elbow_6dof()
    qa = np.array([0.0, 0.6, -1.2, 0.2, 0.3, 0.1])
    qb = qa.copy()
    qb[4] = 0.004  # ends right at the wrist singularity (sigma_min ~ 2.5e-3)
    T0, T1 = robot.fk(qa), robot.fk(qb)
    lim = Limits(torque=np.inf)
    with pytest.raises(SingularPath, match="singularity at s = "):
        lin(robot, qa, T1, lim)
    d = (T1[:3, 3] - T0[:3, 3]) / np.linalg.norm(T1[:3, 3] - T0[:3, 3])

    def off_line(traj):
        _, q, qd, qdd = _dense_q(traj)
        rel = np.array([robot.fk(x)[:3, 3] for x in q]) - T0[:3, 3]
        return np.linalg.norm(rel - np.outer(rel @ d, d), axis=1).max(), qd, qdd

    slow = lin(robot, qa, T1, lim, on_singularity="slow")
    assert slow.metadata["min_sigma"] < 0.01
    assert slow.metadata["deviation"] == 0.0
    off, qd, qdd = off_line(slow)
    assert off <= ON_PATH
    assert (np.abs(qd) <= robot.vlim * (1 + 1e-6)).all()
    assert (np.abs(qdd) <= robot.alim * (1 + 1e-6)).all()
    # damping instead: a bounded tool deviation, reported in the metadata
    damp = lin(robot, qa, T1, lim, on_singularity="damp", max_deviation=5e-3)
    dev = damp.metadata["deviation"]
    assert 0.0 < dev <= 5e-3
    off, qd, _ = off_line(damp)
    assert off <= dev  # the report bounds the trajectory's true deviation
    assert (np.abs(qd) <= robot.vlim * (1 + 1e-6)).all()


def test_no_wrap_or_branch_jump_reaches_the_output(ur5) -> None:
    # the last joint crosses +pi while the tool turns about its z axis: IK that
    # wraps angles to (-pi, pi] would jump by 2 pi; the output must not
    q0 = np.array([0.1, -1.47, 1.67, -1.47, -1.47, 2.9])
    T0 = ur5.fk(q0)
    T1 = T0.copy()
    T1[:3, :3] = T0[:3, :3] @ Rotation.from_rotvec([0, 0, 0.6]).as_matrix()
    T1[:3, 3] += [0.0, 0.0, 0.05]
    traj = lin(ur5, q0, T1)
    _, q, qd, _ = _dense_q(traj)
    step = np.abs(np.diff(q, axis=0)).max(axis=0)
    assert (step <= ur5.vlim * DT * (1 + 1e-6)).all()
    assert q[-1, 5] > np.pi  # stayed on the continuous branch


def test_circ_keeps_the_tool_on_the_circle_through_the_via(ur5) -> None:
    q0 = _q_ur5()
    T0 = ur5.fk(q0)
    c = T0[:3, 3] + np.array([0.0, 0.1, 0.0])
    Tv, T1 = T0.copy(), T0.copy()
    Tv[:3, 3] = c + np.array([0.1, 0.0, 0.0])
    T1[:3, 3] = c + np.array([0.0, 0.1, 0.0])
    traj = circ(ur5, q0, Tv, T1)
    _, q, _, _ = _dense_q(traj)
    P = np.array([ur5.fk(x)[:3, 3] for x in q])
    np.testing.assert_allclose(np.linalg.norm(P - c, axis=1), 0.1, atol=ON_PATH)
    np.testing.assert_allclose(P[:, 2], c[2], atol=ON_PATH)
    assert np.linalg.norm(P - Tv[:3, 3], axis=1).min() <= 1e-3
    np.testing.assert_allclose(ur5.fk(q[-1]), T1, atol=1e-6)


def test_unreachable_line_names_where_it_fails(ur5) -> None:
    q0 = _q_ur5()
    T1 = ur5.fk(q0)
    T1[:3, 3] += [2.0, 0.0, 0.0]
    with pytest.raises(PlanningError, match=r"at s = 0\.\d+"):
        lin(ur5, q0, T1, step=0.02)


def test_bad_cartesian_input(ur5) -> None:
    q0 = _q_ur5()
    T = ur5.fk(q0)
    bad = T.copy()
    bad[:3, :3] *= 2
    with pytest.raises(ArmtrackError, match="target must be a rigid transform"):
        lin(ur5, q0, bad)
    with pytest.raises(ArmtrackError, match="on_singularity must be one of"):
        T2 = T.copy()
        T2[0, 3] += 0.1
        lin(ur5, q0, T2, on_singularity="ignore")
    with pytest.raises(ArmtrackError, match="target must differ"):
        lin(ur5, q0, T)
    with pytest.raises(ArmtrackError, match="q_start must be a vector of length 6"):
        lin(ur5, q0[:5], T)
    Tv, T1 = T.copy(), T.copy()
    Tv[0, 3] += 0.1
    T1[0, 3] += 0.2
    with pytest.raises(ArmtrackError, match="collinear"):
        circ(ur5, q0, Tv, T1)
    with pytest.raises(ArmtrackError, match="step must be > 0"):
        lin(ur5, q0, Tv, step=0.0)


def _no_ik(monkeypatch):
    """Make any IK call fail the test: the bound must be checked before work."""
    import planner.cartesian.continuous as continuous
    import planner.cartesian.follow as follow

    def boom(*args, **kwargs):
        raise AssertionError("IK was called before the work bound was checked")

    monkeypatch.setattr(follow, "ik", boom)
    monkeypatch.setattr(continuous, "ik", boom)


def _arc_targets(ur5, q0):
    T0 = ur5.fk(q0)
    Tv, T1 = T0.copy(), T0.copy()
    Tv[:3, 3] += [0.05, 0.05, 0.0]
    T1[:3, 3] += [0.10, 0.0, 0.0]
    return Tv, T1


@pytest.mark.parametrize("motion", ["lin", "circ"])
@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"step": 1e-9}, "step"),
        ({"step": 1e-7, "on_singularity": "slow"}, "step"),
        ({"n_grid": 10**7}, "n_grid"),
        ({"n_grid": MAX_GRID + 1}, "n_grid"),
        ({"n_grid": 10**400}, "n_grid"),
    ],
)
def test_work_above_the_documented_bound_is_refused_before_it_starts(
    ur5, monkeypatch, motion, kwargs, argument
) -> None:
    q0 = _q_ur5()
    Tv, T1 = _arc_targets(ur5, q0)
    _no_ik(monkeypatch)
    with pytest.raises(WorkLimitExceeded, match=rf"^{argument} ") as err:
        if motion == "lin":
            lin(ur5, q0, T1, **kwargs)
        else:
            circ(ur5, q0, Tv, T1, **kwargs)
    assert err.value.argument == argument
    assert isinstance(err.value, ArmtrackError)
    assert len(str(err.value)) < 300  # a huge value is not echoed digit by digit
    if argument == "step":
        # the estimate (length / step samples) against MAX_SAMPLES
        assert str(MAX_SAMPLES) in str(err.value)
        if motion == "lin":  # a 10 cm line without rotation
            assert f"{0.1 / kwargs['step']:.3g} IK samples" in str(err.value)


@pytest.mark.parametrize("motion", ["lin", "circ"])
@pytest.mark.parametrize("n_grid", ["x", 2.5, 400.0, True, [400], 0, -3])
def test_bad_n_grid_is_a_named_error(ur5, monkeypatch, motion, n_grid) -> None:
    q0 = _q_ur5()
    Tv, T1 = _arc_targets(ur5, q0)
    _no_ik(monkeypatch)
    with pytest.raises(InvalidArgument, match=r"^n_grid must be") as err:
        if motion == "lin":
            lin(ur5, q0, T1, n_grid=n_grid)
        else:
            circ(ur5, q0, Tv, T1, n_grid=n_grid)
    assert err.value.argument == "n_grid"
    assert not isinstance(err.value, WorkLimitExceeded)


def test_n_grid_accepts_numpy_integers(ur5) -> None:
    q0 = _q_ur5()
    T1 = ur5.fk(q0)
    T1[:3, 3] += [0.03, 0.0, 0.0]
    a = lin(ur5, q0, T1, n_grid=np.int64(50))
    b = lin(ur5, q0, T1, n_grid=50)
    assert a.duration == b.duration


@pytest.mark.parametrize("t5", [0.0, 0.004, 0.3])
def test_damped_step_is_the_adaptive_dls_step(t5) -> None:
    """One damped step = Jᵀ (J Jᵀ + λ² I)⁻¹ e, λ² = ε² (1 − (σ/ε)²)₊ + 1e-9."""
    from planner.cartesian.follow import damped_step
    from planner.cartesian.samples import pose_error

    robot = models.elbow_6dof()
    q = np.array([0.0, 0.6, -1.2, 0.2, t5, 0.1])
    T = robot.fk(q + np.array([0.01, -0.02, 0.01, 0.05, 0.02, -0.03]))
    eps = 0.01
    T0, J = robot.fk_and_jacobian(q)
    e = np.concatenate(
        [
            T[:3, 3] - T0[:3, 3],
            Rotation.from_matrix(T[:3, :3] @ T0[:3, :3].T).as_rotvec(),
        ]
    )
    np.testing.assert_allclose(pose_error(T0, T), e, atol=1e-12)
    sigma = np.linalg.svd(J, compute_uv=False)[-1]
    lam2 = eps**2 * max(0.0, 1.0 - (sigma / eps) ** 2) + 1e-9
    dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), e)
    expect = np.clip(q + dq, robot.qlim[:, 0], robot.qlim[:, 1])
    got = damped_step(robot, q, T, list(range(6)), eps, iters=1)
    np.testing.assert_allclose(got, expect, atol=1e-9)
