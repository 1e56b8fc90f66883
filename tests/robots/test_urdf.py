"""The same arm as a DH table and as a URDF gives the same kinematics and dynamics."""

from __future__ import annotations

import numpy as np
import pytest

from robots import ArmtrackError, from_urdf, models

TOL = 1e-10

HAND_2R = """<?xml version="1.0"?>
<robot name="hand_2r">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0.4 0 0"/><mass value="2.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.12" iyz="0" izz="0.12"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.3 0 0"/><mass value="1.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.07" iyz="0" izz="0.07"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3.14159" upper="3.14159" effort="50" velocity="3"/>
  </joint>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.9 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="jt" type="fixed"><parent link="l2"/><child link="tip"/>
    <origin xyz="0.7 0 0"/></joint>
</robot>
"""


@pytest.mark.parametrize(
    "name", ["ur5", "panda", "puma560", "cartesian_ppp", "planar_3r"]
)
def test_to_urdf_round_trip_preserves_kinematics_and_dynamics(name, tmp_path):
    robot = models.CATALOG[name]()
    path = tmp_path / f"{name}.urdf"
    robot.to_urdf(str(path))
    other = from_urdf(str(path), gravity=robot.gravity_vector)
    assert other.n == robot.n
    assert other.joint_types == robot.joint_types
    lim_a, lim_b = robot.qlim, other.qlim
    finite = np.isfinite(lim_a)
    np.testing.assert_allclose(lim_b[finite], lim_a[finite])
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, qd = robot.random_q(rng), rng.normal(size=robot.n)
        np.testing.assert_allclose(other.fk(q), robot.fk(q), atol=TOL)
        np.testing.assert_allclose(other.jacobian(q), robot.jacobian(q), atol=TOL)
        if not np.any(robot.model.armature):
            np.testing.assert_allclose(
                other.mass_matrix(q), robot.mass_matrix(q), atol=TOL
            )
            np.testing.assert_allclose(
                other.coriolis(q, qd), robot.coriolis(q, qd), atol=TOL
            )
        np.testing.assert_allclose(other.gravity(q), robot.gravity(q), atol=TOL)


def test_hand_written_urdf_equals_the_dh_model(tmp_path):
    dh = models.planar_2r(
        l1=0.9, l2=0.7, lc1=0.4, lc2=0.3, m1=2.0, m2=1.5, I1=0.12, I2=0.07
    )
    path = tmp_path / "hand.urdf"
    path.write_text(HAND_2R)
    urdf = from_urdf(str(path), tip_frame="tip", gravity=(0, -9.81, 0))
    assert urdf.n == 2
    assert np.isinf(urdf.qlim[1]).all()  # continuous joint: no position limit
    assert urdf.tau_lim[0] == 50.0 and urdf.vlim[0] == 3.0
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, qd = rng.uniform(-3, 3, 2), rng.normal(size=2)
        np.testing.assert_allclose(urdf.fk(q), dh.fk(q), atol=TOL)
        np.testing.assert_allclose(urdf.jacobian(q), dh.jacobian(q), atol=TOL)
        np.testing.assert_allclose(urdf.mass_matrix(q), dh.mass_matrix(q), atol=TOL)
        np.testing.assert_allclose(urdf.coriolis(q, qd), dh.coriolis(q, qd), atol=TOL)
        np.testing.assert_allclose(urdf.gravity(q), dh.gravity(q), atol=TOL)
        np.testing.assert_allclose(urdf.christoffel(q), dh.christoffel(q), atol=TOL)


def test_from_urdf_accepts_xml_text():
    robot = from_urdf(HAND_2R, tip_frame="tip")
    assert robot.n == 2 and robot.name == "hand_2r"


@pytest.mark.parametrize(
    "text, match",
    [
        ("<robot name='x'><link name='a'/>", "does not parse"),
        ("<notarobot/>", "root element must be <robot>"),
        ("<robot name='x'><link name='a'/></robot>", "no movable joint"),
        (
            "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='floating'>"
            "<parent link='a'/><child link='b'/></joint></robot>",
            "floating",
        ),
    ],
)
def test_bad_urdf_raises(text, match):
    with pytest.raises(ArmtrackError, match=match):
        from_urdf(text)


def test_missing_file_and_bad_tip_frame_raise(tmp_path):
    with pytest.raises(ArmtrackError, match="no URDF file"):
        from_urdf(str(tmp_path / "missing.urdf"))
    with pytest.raises(ArmtrackError, match="tip_frame 'nope' is not a frame"):
        from_urdf(HAND_2R, tip_frame="nope")
    with pytest.raises(ArmtrackError, match="path must be a URDF file path"):
        from_urdf(42)
