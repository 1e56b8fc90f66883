"""Real URDFs (example-robot-data 6.0): armtrack's robot equals raw pinocchio's
reduced model of the same file, picks the tip a person would, and plans.

The oracle is pinocchio's own URDF parser on the unmodified file (continuous
joints as (cos, sin) joints), reduced with ``pin.buildReducedModel`` at the
same locked values; armtrack rewrites continuous joints and selects joints
itself, so any slip in that shows as a difference.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
from erd import robot_file, share_dir

from planner import ik, pick_and_place, ptp, through
from robots import from_urdf, models
from tests.support.arms import random_states

TOL = 1e-12
BAXTER_LEFT = ["left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1"]
BAXTER_LEFT.append("left_w2")

# key: (urdf, srdf, from_urdf keywords, tip frame, n, locked joints)
ROBOTS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None, {}, "tool0", 6, set()),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", None, {}, "tool0", 6, set()),
    "panda": (
        "panda_description/urdf/panda.urdf",
        "panda_description/srdf/panda.srdf",
        {"joints": "arm"},
        "panda_hand_tcp",
        7,
        {"panda_finger_joint1", "panda_finger_joint2"},
    ),
    "kinova": (
        "kinova_description/robots/kinova.urdf",
        "kinova_description/srdf/kinova.srdf",
        {},
        "j2s6s200_end_effector",
        6,
        set(),
    ),
    "xarm7": (
        "xarm_description/urdf/xarm7.urdf",
        "xarm_description/srdf/xarm7.srdf",
        {"joints": "xarm7"},
        "link_eef",
        7,
        set(),
    ),
    "z1": (
        "z1_description/urdf/z1.urdf",
        None,
        {},
        "gripperStator",
        6,
        {"jointGripper"},
    ),
    "baxter_left": (
        "baxter_description/urdf/baxter.urdf",
        None,
        {"joints": BAXTER_LEFT},
        "left_gripper",
        7,
        {"head_pan", "l_gripper_l_finger_joint", "l_gripper_r_finger_joint"}
        | {n.replace("left", "right") for n in BAXTER_LEFT}
        | {"r_gripper_l_finger_joint", "r_gripper_r_finger_joint"},
    ),
}


def load(key):
    """Return (robot, urdf path) for a ROBOTS key, checking the warning."""
    urdf, srdf, kwargs, *_ = ROBOTS[key]
    extra = {} if srdf is None else {"srdf": robot_file(srdf)}
    with pytest.warns(UserWarning, match="derived"):
        robot = from_urdf(
            robot_file(urdf), package_dirs=[share_dir()], **extra, **kwargs
        )
    return robot, robot_file(urdf)


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def loaded(request):
    robot, path = load(request.param)
    return request.param, robot, RawReduced(path, robot)


class RawReduced:
    """Pinocchio's reduced model of the raw file, locked like ``robot``."""

    def __init__(self, path, robot):
        full = pin.buildModelFromUrdf(path)
        q_ref = pin.neutral(full)
        ids = []
        for name, value in robot.locked_joints.items():
            j = full.getJointId(name)
            q_ref[full.idx_qs[j] : full.idx_qs[j] + full.nqs[j]] = self._coords(
                full.nqs[j], value
            )
            ids.append(j)
        self.model = pin.buildReducedModel(full, ids, q_ref) if ids else full
        self.data = self.model.createData()
        names = [self.model.names[j] for j in range(1, self.model.njoints)]
        assert names == [robot.model.names[j] for j in range(1, robot.model.njoints)]
        frame = robot.model.frames[robot.tool_frame_id]
        self.fid = self.model.getFrameId(frame.name, frame.type)

    @staticmethod
    def _coords(nq, value):
        return [np.cos(value), np.sin(value)] if nq == 2 else [value]

    def q(self, q):
        out = []
        for j in range(1, self.model.njoints):
            out.extend(self._coords(self.model.nqs[j], q[j - 1]))
        return np.array(out)


def test_tip_frame_locked_joints_and_default_q(loaded):
    key, robot, _raw = loaded
    *_, tip, n, locked = ROBOTS[key]
    assert robot.tip_frame == tip
    assert robot.n == n
    assert set(robot.locked_joints) == locked
    assert robot.within_limits(robot.default_q)
    full = pin.buildModelFromUrdf(robot.urdf_path)
    for name, value in robot.locked_joints.items():
        i = full.idx_qs[full.getJointId(name)]
        assert full.lowerPositionLimit[i] <= value <= full.upperPositionLimit[i]
    assert np.isfinite(robot.alim).all() and (robot.alim > 0).all()
    assert np.isfinite(robot.jlim).all() and (robot.jlim > 0).all()
    assert robot.limits_source["acceleration"].startswith("derived")
    assert robot.limits_source["jerk"].startswith("derived")


def test_kinematics_and_dynamics_equal_raw_pinocchio(loaded):
    _key, robot, raw = loaded
    m, d = raw.model, raw.data
    rng = np.random.default_rng(3)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for _ in range(10):
        q, v, a = (
            robot.random_q(rng),
            rng.normal(size=robot.n),
            rng.normal(size=robot.n),
        )
        qr = raw.q(q)
        pin.forwardKinematics(m, d, qr)
        T = pin.updateFramePlacement(m, d, raw.fid).homogeneous
        np.testing.assert_allclose(robot.fk(q), T, rtol=0, atol=TOL)
        J = pin.computeFrameJacobian(m, d, qr, raw.fid, lwa)
        np.testing.assert_allclose(robot.jacobian(q), J, rtol=0, atol=TOL)
        np.testing.assert_allclose(
            robot.mass_matrix(q), pin.crba(m, d, qr), rtol=TOL, atol=TOL
        )
        Cv = pin.computeCoriolisMatrix(m, d, qr, v) @ v
        np.testing.assert_allclose(robot.coriolis(q, v) @ v, Cv, rtol=TOL, atol=TOL)
        g = pin.computeGeneralizedGravity(m, d, qr)
        np.testing.assert_allclose(robot.gravity(q), g, rtol=TOL, atol=TOL)
        tau = pin.rnea(m, d, qr, v, a)
        np.testing.assert_allclose(
            robot.inverse_dynamics(q, v, a), tau, rtol=TOL, atol=TOL
        )


def test_friction_is_read_from_the_urdf(loaded):
    _key, robot, raw = loaded
    np.testing.assert_array_equal(robot.viscous, raw.model.damping)
    np.testing.assert_array_equal(robot.coulomb, raw.model.friction)


def _dense(traj, rate=1000.0):
    t = np.linspace(0.0, traj.duration, int(np.ceil(traj.duration * rate)) + 2)
    q, qd, qdd = traj.sample(t)
    return t, q, qd, qdd


def _assert_limited(robot, traj, *, jerk=True, tol=1e-6):
    t, q, qd, qdd = _dense(traj)
    assert np.isfinite(q).all() and np.isfinite(qd).all() and np.isfinite(qdd).all()
    lim = robot.qlim
    assert (q >= lim[:, 0] - 1e-9).all() and (q <= lim[:, 1] + 1e-9).all()
    assert (np.abs(qd) <= robot.vlim * (1 + tol)).all()
    assert (np.abs(qdd) <= robot.alim * (1 + tol)).all()
    # velocity is continuous: the finite-difference acceleration stays bounded
    acc_fd = np.diff(qd, axis=0) / np.diff(t)[:, None]
    assert (np.abs(acc_fd) <= robot.alim * (1 + 1e-3)).all()
    if jerk:
        jerk_fd = np.diff(qdd, axis=0) / np.diff(t)[:, None]
        assert (np.abs(jerk_fd) <= robot.jlim * (1 + 1e-3)).all()


def _configs(robot, seed, k):
    """``k`` seeded configurations in the middle 60 % of the range, away from
    singularities (σ_min ≥ 0.05) and with gravity torques below half the limits
    (some files' effort limits cannot hold the arm everywhere: Baxter's s1)."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.sampling_bounds()
    mid, half = 0.5 * (lo + hi), 0.3 * (hi - lo)
    out = []
    for _ in range(1000):
        q = mid + rng.uniform(-half, half)
        if (
            robot.singularity(q).sigma_min >= 0.05
            and (np.abs(robot.gravity(q)) <= 0.5 * robot.tau_lim).all()
        ):
            out.append(q)
        if len(out) == k:
            return out
    raise AssertionError(f"{robot.name}: no {k} well-conditioned configurations")


def test_ptp_and_through_are_limited_at_1khz(loaded):
    _key, robot, _raw = loaded
    wps = _configs(robot, 11, 4)
    _assert_limited(robot, ptp(robot, robot.default_q, wps[1]))
    _assert_limited(robot, through(robot, wps, jerk_limited=True))
    _assert_limited(robot, through(robot, wps), jerk=False)


def test_pick_and_place_is_limited_at_1khz(loaded):
    _key, robot, _raw = loaded
    q_start, q_pick, q_place = _configs(robot, 7, 3)
    traj = pick_and_place(
        robot, robot.fk(q_pick), robot.fk(q_place), q_start=q_start, approach=0.03
    )
    _assert_limited(robot, traj, jerk=False)
    np.testing.assert_allclose(traj.sample(0.0)[0], q_start, atol=1e-9)
    np.testing.assert_allclose(
        robot.fk(traj.sample(traj.duration)[0])[:3, 3],
        robot.fk(q_place)[:3, 3] - 0.03 * robot.fk(q_place)[:3, 2],
        atol=1e-6,
    )


def test_panda_ik_from_its_urdf_succeeds_on_random_targets():
    robot, _ = load("panda")
    rng = np.random.default_rng(2024)
    failures = []
    for k in range(300):
        T = robot.fk(robot.random_q(rng))
        res = ik(robot, T, seed=k)
        if not res.success:
            failures.append(k)
        else:
            err = np.linalg.norm(robot.fk(res.q)[:3, 3] - T[:3, 3])
            assert err <= 1e-6 and robot.within_limits(res.q)
    assert failures == []  # >= 99.9 % over 300 targets means no failure


def test_collision_model_is_reduced_with_the_arm(loaded):
    _key, robot, _raw = loaded
    geom = robot.collision_model
    assert isinstance(geom, pin.GeometryModel) and geom.ngeoms > 0
    frames = robot.model.frames
    for obj in geom.geometryObjects:
        assert obj.parentJoint < robot.model.njoints
        assert frames[obj.parentFrame].parentJoint == obj.parentJoint
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        q = robot.random_q(0)
    gdata = geom.createData()
    pin.forwardKinematics(robot.model, robot.data, q)
    pin.updateGeometryPlacements(robot.model, robot.data, geom, gdata)
    assert all(np.isfinite(M.homogeneous).all() for M in gdata.oMg)


def test_panda_collision_geometry_equals_pinocchios_own_reduction():
    robot, path = load("panda")
    full = pin.buildModelFromUrdf(path)
    geom = pin.buildGeomFromUrdf(
        full, path, pin.GeometryType.COLLISION, package_dirs=[share_dir()]
    )
    q_ref = pin.neutral(full)
    ids = [full.getJointId(n) for n in robot.locked_joints]
    for n, v in robot.locked_joints.items():
        q_ref[full.idx_qs[full.getJointId(n)]] = v
    model, ref = pin.buildReducedModel(full, geom, ids, q_ref)
    ours = robot.collision_model
    assert [o.name for o in ours.geometryObjects] == [
        o.name for o in ref.geometryObjects
    ]
    q = robot.random_q(7)
    placed = []
    for m, g in ((robot.model, ours), (model, ref)):
        d, gd = m.createData(), g.createData()
        pin.updateGeometryPlacements(m, d, g, gd, q)
        placed.append([M.homogeneous.copy() for M in gd.oMg])
    for a, b in zip(*placed, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)
    assert robot.disabled_collision_pairs[0] == ("panda_hand", "panda_leftfinger")
    assert len(robot.disabled_collision_pairs) == 35


def test_package_meshes_resolve_from_the_urdfs_own_folders():
    # example-robot-data's meshes are package://example-robot-data/...: the
    # URDF lives inside that package, so its ancestors resolve them
    robot, path = load("panda")
    with pytest.warns(UserWarning, match="derived"):
        alone = from_urdf(path)
    assert alone.collision_model.ngeoms == robot.collision_model.ngeoms
    assert alone.package_dirs is None  # the viewer's confinement stays the user's
    assert robot.package_dirs == [share_dir()]


def test_to_urdf_round_trip_of_a_loaded_robot(loaded):
    # axes other than z (UR: RY joints) and friction survive the round trip
    _key, robot, _raw = loaded
    with pytest.warns(UserWarning, match="derived"):
        back = from_urdf(robot.to_urdf(), collision=False)
    assert back.n == robot.n
    np.testing.assert_array_equal(back.viscous, robot.viscous)
    np.testing.assert_array_equal(back.coulomb, robot.coulomb)
    for q, v in random_states(robot, count=3, seed=4):
        np.testing.assert_allclose(back.fk(q), robot.fk(q), atol=1e-12)
        np.testing.assert_allclose(
            back.mass_matrix(q), robot.mass_matrix(q), atol=1e-12
        )
        np.testing.assert_allclose(
            back.coriolis(q, v) @ v, robot.coriolis(q, v) @ v, atol=1e-12
        )


def test_copy_does_not_share_friction_arrays_or_limit_records():
    robot = models.ur5()
    robot.viscous = np.full(robot.n, 0.5)
    robot.limits_source = {"acceleration": "derived"}
    twin = robot.copy()
    twin.viscous[0] = 9.0
    twin.limits_source["acceleration"] = "changed"
    assert robot.viscous[0] == 0.5
    assert robot.limits_source == {"acceleration": "derived"}
