"""lin through (or within σ_min ≈ 1e-3 of) the wrist singularity of elbow_6dof.

Oracles are independent of the planner: the tool pose is ``robot.fk`` of densely
sampled joint positions, compared with the geometric segment (closed-form
projection) and the slerp at the projected fraction; limits are checked on the
dense samples; branch continuity is checked on the dense joint samples.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from planner import PlanningError, SingularPath, lin
from robots import from_dh, models

N_DENSE = 4000
ON_PATH = 2e-5  # m (and rad for the orientation): the existing path tolerance


@pytest.fixture(scope="module")
def robot():
    return models.elbow_6dof()


def _ends(robot, t4, t6, t5_end=-0.3):
    qa = np.array([0.0, 0.6, -1.2, t4, 0.3, t6])
    qb = qa.copy()
    qb[4] = t5_end
    return qa, robot.fk(qa), robot.fk(qb)


def _dense(traj, n=N_DENSE):
    t = np.linspace(0.0, traj.duration, n)
    return (t, *traj.sample(t))


def _deviation(robot, q, T0, T1):
    """Largest distance of fk(q) from the segment T0-T1 and from its slerp [m, rad]."""
    F = np.array([robot.fk(x) for x in q])
    d = T1[:3, 3] - T0[:3, 3]
    L = float(np.linalg.norm(d))
    rel = F[:, :3, 3] - T0[:3, 3]
    frac = np.clip(rel @ d / L**2, 0.0, 1.0)  # nearest point of the segment
    pos = np.linalg.norm(rel - np.outer(frac, d), axis=1)
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([T0[:3, :3], T1[:3, :3]])))
    Rd = slerp(frac).as_matrix()
    rot = np.linalg.norm(
        Rotation.from_matrix(np.einsum("mij,mkj->mik", F[:, :3, :3], Rd)).as_rotvec(),
        axis=1,
    )
    return float(pos.max()), float(rot.max()), frac


def _check_limits(robot, qd, qdd):
    assert (np.abs(qd) <= robot.vlim * (1 + 1e-6)).all()
    assert (np.abs(qdd) <= robot.alim * (1 + 1e-6)).all()


def test_slow_follows_the_line_past_the_wrist_singularity(robot) -> None:
    qa, T0, T1 = _ends(robot, 0.3, -1.5)
    traj = lin(robot, qa, T1, on_singularity="slow")
    t, q, qd, qdd = _dense(traj)
    pos, rot, frac = _deviation(robot, q, T0, T1)
    assert pos <= ON_PATH
    assert rot <= ON_PATH
    assert frac[0] == 0.0 and frac[-1] > 1 - 1e-9 and (np.diff(frac) >= -1e-9).all()
    _check_limits(robot, qd, qdd)
    # the branch continuous with the start: θ5 stays positive, θ4 and θ6 swing
    # by -π and +π (not the flipped branch θ5 = -0.3 that fk(qb) was made from)
    np.testing.assert_allclose(
        q[-1], [0.0, 0.6, -1.2, 0.3 - np.pi, 0.3, -1.5 + np.pi], atol=1e-6
    )
    assert q[:, 4].min() > 0.0
    step = np.abs(np.diff(q, axis=0)).max(axis=0)
    assert (step <= robot.vlim * np.diff(t).max() * (1 + 1e-6)).all()
    np.testing.assert_allclose(robot.fk(q[-1]), T1, atol=1e-9)
    # σ_min dips below the threshold, recorded in the profile and the metadata
    md = traj.metadata
    assert traj.sigma.sigma_min.min() < 0.01
    assert md["min_sigma"] < 2e-3
    ref = [robot.singularity(x).sigma_min for x in traj.sample(traj.sigma.t)[0]]
    np.testing.assert_allclose(traj.sigma.sigma_min, ref, rtol=1e-6, atol=1e-9)
    assert md["deviation"] == 0.0
    s0, s1 = md["singular_region"]
    assert 0.4 < s0 < 0.5 < s1 < 0.6
    h = md["singular_handling"]
    assert h["region"] == md["singular_region"] and h["refined_samples"] > 0
    assert h["min_sigma"] == md["min_sigma"]
    assert md["path_error"]["position"] >= pos - 1e-9  # its own measure bounds ours


def test_slow_through_the_exact_singularity(robot) -> None:
    # from θ4 = 0.6 the line passes the singular pose itself: θ5 changes sign while
    # θ4 and θ6 stay put (no swing)
    qa, T0, T1 = _ends(robot, 0.6, -1.5)
    traj = lin(robot, qa, T1, on_singularity="slow")
    _, q, qd, qdd = _dense(traj)
    pos, rot, _ = _deviation(robot, q, T0, T1)
    assert pos <= ON_PATH and rot <= ON_PATH
    _check_limits(robot, qd, qdd)
    assert traj.metadata["min_sigma"] < 0.01
    assert q[:, 4].min() < -0.29 and q[:, 4].max() > 0.29
    assert np.ptp(q[:, 3]) < 1e-2 and np.ptp(q[:, 5]) < 1e-2
    np.testing.assert_allclose(q[-1], [0.0, 0.6, -1.2, 0.6, -0.3, -1.5], atol=1e-6)


@pytest.mark.parametrize(
    ("t4", "t6", "joint"),
    [(0.2, 0.1, 5), (1.5, -1.5, 3)],
    ids=["theta4=0.2,theta6=0.1", "theta4=1.5,theta6=-1.5"],
)
def test_slow_raises_where_the_continuous_branch_leaves_qlim(robot, t4, t6, joint):
    qa, _, T1 = _ends(robot, t4, t6)
    with pytest.raises(
        PlanningError,
        match=rf"continuous IK branch leaves robot\.qlim \(joint {joint + 1} \(index {joint}\) would reach",
    ) as err:
        lin(robot, qa, T1, on_singularity="slow")
    assert isinstance(err.value, SingularPath) and abs(err.value.s - 0.5) < 0.06
    # the same arm with ±2π limits follows that branch (so the limits are the
    # reason): θ4 and θ6 end half a turn away from their start
    wide = from_dh(
        [dataclasses.replace(L, qlim=(-2 * np.pi, 2 * np.pi)) for L in robot.links],
        name="elbow_wide",
        structure=robot.structure,
    )
    traj = lin(wide, qa, T1, on_singularity="slow")
    _, q, qd, qdd = _dense(traj, 2000)
    pos, rot, _ = _deviation(wide, q, wide.fk(qa), T1)
    assert pos <= ON_PATH and rot <= ON_PATH
    _check_limits(wide, qd, qdd)
    assert abs(abs(q[-1, 3] - t4) - np.pi) < 1e-6
    assert abs(abs(q[-1, 5] - t6) - np.pi) < 1e-6
    assert np.abs(q).max() > np.pi + 1e-3  # outside elbow_6dof's ±π


def test_raise_still_raises_at_the_wrist(robot) -> None:
    qa, T0, T1 = _ends(robot, 0.3, -1.5)
    with pytest.raises(SingularPath, match=r"singularity at s = 0\.\d+") as err:
        lin(robot, qa, T1)
    assert abs(err.value.s - 0.5) < 0.05
    assert err.value.kind == "wrist" and err.value.sigma_min < 0.01


@pytest.mark.parametrize(("t4", "t6"), [(0.2, 0.1), (0.3, -1.5)])
def test_damp_reports_a_deviation_that_bounds_the_trajectory(robot, t4, t6) -> None:
    qa, T0, T1 = _ends(robot, t4, t6)
    traj = lin(robot, qa, T1, on_singularity="damp", max_deviation=5e-3)
    dev = traj.metadata["deviation"]
    assert 0.0 < dev <= 5e-3
    _, q, qd, qdd = _dense(traj, 20000)
    pos, rot, _ = _deviation(robot, q, T0, T1)
    assert pos <= dev and rot <= dev
    assert pos > 1e-4  # it really deviates (the measure is not vacuous)
    _check_limits(robot, qd, qdd)
    np.testing.assert_allclose(robot.fk(q[-1]), T1, atol=1e-6)


def test_damp_raises_when_the_deviation_exceeds_the_bound(robot) -> None:
    qa, _, T1 = _ends(robot, 0.2, 0.1)
    ok = lin(robot, qa, T1, on_singularity="damp", max_deviation=5e-3)
    dev = ok.metadata["deviation"]
    at_samples = max(ok.metadata["max_pos_error"], ok.metadata["max_rot_error"])
    # every damped sample is within this bound, the spline between them is not:
    # the measured deviation of the trajectory decides
    bound = 0.5 * (dev + at_samples)
    assert at_samples < bound < dev
    with pytest.raises(SingularPath, match="max_deviation") as err:
        lin(robot, qa, T1, on_singularity="damp", max_deviation=bound)
    assert abs(err.value.s - 0.5) < 0.06
    with pytest.raises(SingularPath, match=r"singularity at s = 0\.\d+"):
        lin(robot, qa, T1, on_singularity="damp", max_deviation=1e-3)
