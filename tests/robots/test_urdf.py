"""The same arm as a DH table and as a URDF gives the same kinematics and dynamics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from robots import ArmtrackError, from_urdf, models
from robots.errors import InvalidURDF
from robots.limits_defaults import ACCEL_SHARE, ALIM_FALLBACK, JERK_RAMP_TIME
from robots.urdf import DerivedLimitsWarning
from robots.urdf_checks import MAX_URDF_JOINTS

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


# --------------------------------------------------------------- trees and checks
def _link(name, mass=1.0, com="0 0 0.1", inertia=(0.01, 0, 0, 0.01, 0, 0.01)):
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    attrs = " ".join(f'{k}="{v}"' for k, v in zip(keys, inertia, strict=True))
    return (
        f'<link name="{name}"><inertial><origin xyz="{com}"/>'
        f'<mass value="{mass}"/><inertia {attrs}/></inertial></link>'
    )


def _joint(
    name,
    parent,
    child,
    jtype="revolute",
    *,
    limit=(-2, 2),
    axis="0 0 1",
    extra="",
    xyz="0 0 0.2",
):
    lim = (
        f'<limit lower="{limit[0]}" upper="{limit[1]}" effort="10" velocity="2"/>'
        if jtype in ("revolute", "prismatic")
        else ""
    )
    return (
        f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/>'
        f'<child link="{child}"/><origin xyz="{xyz}"/><axis xyz="{axis}"/>{lim}'
        f"{extra}</joint>"
    )


def gripper_arm(**changes):
    """3-joint arm + a two-finger gripper (finger 2 mimics finger 1) + a tcp."""
    links = {n: _link(n) for n in ("base", "l1", "l2", "l3", "hand", "f1", "f2")}
    links["tcp"] = '<link name="tcp"/>'
    joints = {
        "j1": _joint("j1", "base", "l1"),
        "j2": _joint("j2", "l1", "l2", axis="0 1 0", limit=(0.5, 2.5)),
        "j3": _joint(
            "j3", "l2", "l3", extra='<dynamics damping="0.7" friction="0.2"/>'
        ),
        "hand": _joint("hand", "l3", "hand", "fixed"),
        "tcp": _joint("tcp_joint", "hand", "tcp", "fixed", xyz="0 0 0.1"),
        "f1": _joint("f1", "hand", "f1", "prismatic", limit=(0, 0.04), axis="0 1 0"),
        "f2": _joint(
            "f2",
            "hand",
            "f2",
            "prismatic",
            limit=(-0.04, 0),
            axis="0 1 0",
            extra='<mimic joint="f1" multiplier="-1"/>',
        ),
    }
    links.update(changes.pop("links", {}))
    joints.update(changes.pop("joints", {}))
    assert not changes
    body = "".join(links.values()) + "".join(j for j in joints.values() if j)
    return f'<?xml version="1.0"?><robot name="gripper_arm">{body}</robot>'


def load(xml, **kwargs):
    with pytest.warns(DerivedLimitsWarning):
        return from_urdf(xml, **kwargs)


def test_gripper_arm_defaults_lock_the_fingers_and_pick_the_tcp():
    robot = load(gripper_arm(), lock={"f1": 0.03})
    assert robot.n == 3 and robot.tip_frame == "tcp"
    assert robot.locked_joints == {"f1": 0.03, "f2": -0.03}  # mimic follows
    # joint 2's range [0.5, 2.5] excludes 0: mid-range
    np.testing.assert_allclose(robot.default_q, [0.0, 1.5, 0.0])
    np.testing.assert_array_equal(robot.viscous, [0.0, 0.0, 0.7])
    np.testing.assert_array_equal(robot.coulomb, [0.0, 0.0, 0.2])
    # oracle: pinocchio's own model of the file, fingers locked by hand (its
    # buildReducedModel refuses a fixed joint named like its child link: rename)
    full = pin.buildModelFromXML(
        gripper_arm().replace('joint name="hand"', 'joint name="hj"')
    )
    q_ref = pin.neutral(full)
    q_ref[3], q_ref[4] = 0.03, -0.03
    raw = pin.buildReducedModel(full, [4, 5], q_ref)
    data = raw.createData()
    q = np.array([0.3, 1.1, -0.7])
    pin.framesForwardKinematics(raw, data, q)
    T = data.oMf[raw.getFrameId("tcp")].homogeneous
    np.testing.assert_allclose(robot.fk(q), T, atol=1e-14)
    np.testing.assert_allclose(robot.mass_matrix(q), pin.crba(raw, data, q), atol=1e-14)


def test_tool_offset_is_applied_after_the_tip_frame():
    tool = np.eye(4)
    tool[:3, :3] = pin.rpy.rpyToMatrix(0.1, -0.2, 0.3)
    tool[:3, 3] = [0.01, 0.02, 0.15]
    plain = load(gripper_arm())
    with_tool = load(gripper_arm(), tool=tool)
    q = np.array([0.4, 1.0, 0.5])
    np.testing.assert_allclose(with_tool.fk(q), plain.fk(q) @ tool, atol=1e-14)
    np.testing.assert_allclose(with_tool.tool, tool)
    assert with_tool.tip_frame == "tcp"
    # the Jacobian is the tool point's: its linear part matches finite differences
    eps = 1e-7
    J_fd = np.column_stack(
        [
            (with_tool.fk(q + eps * e)[:3, 3] - with_tool.fk(q - eps * e)[:3, 3])
            / (2 * eps)
            for e in np.eye(3)
        ]
    )
    np.testing.assert_allclose(with_tool.jacobian(q)[:3], J_fd, atol=1e-7)


def test_derived_limits_follow_the_documented_formula():
    # one joint about z, point mass m at radius r, no rotational inertia: D = m r²
    m, r, tau = 2.0, 0.5, 10.0
    xml = (
        '<robot name="one"><link name="base"/>'
        f'<link name="l1"><inertial><origin xyz="{r} 0 0"/><mass value="{m}"/>'
        '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
        f'<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="{tau}" velocity="1"/>'
        "</joint></robot>"
    )
    with pytest.warns(DerivedLimitsWarning, match="derived") as record:
        robot = from_urdf(xml)
    assert len(record) == 1  # said once
    alim = ACCEL_SHARE * tau / (m * r**2)
    np.testing.assert_allclose(robot.alim, [alim], rtol=1e-12)
    np.testing.assert_allclose(robot.jlim, [alim / JERK_RAMP_TIME], rtol=1e-12)
    assert robot.limits_source["acceleration"].startswith("derived")
    assert robot.limits_source["torque"] == "URDF <limit effort>"
    given = from_urdf(xml, alim=[3.0], jlim=[30.0])
    np.testing.assert_array_equal(given.alim, [3.0])
    np.testing.assert_array_equal(given.jlim, [30.0])
    assert given.limits_source["acceleration"] == "given (alim=)"


def test_joints_selects_a_branch_and_srdf_groups_and_states():
    srdf = (
        '<robot name="gripper_arm"><group name="arm"><chain base_link="base" '
        'tip_link="l3"/></group><group name="both"><group name="arm"/>'
        '<joint name="f1"/></group>'
        '<group_state name="home" group="arm"><joint name="j1" value="0.2"/>'
        '<joint name="j2" value="1.0"/><joint name="j3" value="-0.3"/></group_state>'
        '<group_state name="open" group="hand"><joint name="f1" value="0.02"/>'
        "</group_state>"
        '<disable_collisions link1="l1" link2="l2" reason="Adjacent"/></robot>'
    )
    robot = load(gripper_arm(), joints="arm", srdf=srdf)
    assert robot.n == 3 and robot.tip_frame == "tcp"
    np.testing.assert_allclose(robot.default_q, [0.2, 1.0, -0.3])
    assert robot.locked_joints == {"f1": 0.02, "f2": -0.02}
    assert robot.disabled_collision_pairs == (("l1", "l2"),)
    sub = load(gripper_arm(), joints=["j2", "j3"])
    assert sub.n == 2 and set(sub.locked_joints) == {"j1", "f1", "f2"}
    with pytest.raises(InvalidURDF, match="mimic joint 'f2' would be locked"):
        from_urdf(gripper_arm(), joints="both", srdf=srdf)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"joints": ["j1", "nope"]}, "'nope' is not a joint of the URDF"),
        ({"joints": ["j1", "f2"]}, "'f2' mimics 'f1'"),
        ({"joints": ["j1", "j2", "j3", "f1"]}, "mimic joint 'f2' would be locked"),
        ({"joints": "arm"}, "names an SRDF group, but no srdf"),
        ({"lock": {"f1": 0.5}}, "locked joint 'f1' at 0.5 is outside its limits"),
        ({"lock": {"j1": 0.1}}, "'j1' is kept"),
        ({"lock": {"f2": 0.0}}, "lock the leader"),
        ({"lock": {"f1": float("nan")}}, "finite number"),
        ({"tip_frame": "nope"}, "tip_frame 'nope' is not a frame"),
        ({"joints": ["j2", "j3"], "tip_frame": "l1"}, "does not move with the last"),
        ({"package_dirs": ["/no/such/dir"]}, "is not a directory"),
    ],
)
def test_bad_selection_raises_naming_it(kwargs, match):
    with pytest.raises(InvalidURDF, match=match):
        from_urdf(gripper_arm(), **kwargs)


def test_joints_on_two_branches_are_refused():
    xml = gripper_arm(
        joints={
            "f1": _joint("f1", "hand", "f1", "prismatic", limit=(0, 0.04)),
            "f2": _joint("f2", "l1", "f2", "prismatic", limit=(0, 0.04)),
        }
    )
    with pytest.raises(InvalidURDF, match="different branches"):
        from_urdf(xml, joints=["j1", "j2", "f2"])


def test_ambiguous_frame_name_names_the_candidates():
    # a fixed joint and its child link with the same name (as the Z1's gripperStator)
    xml = gripper_arm(
        links={"tcp": '<link name="stator"/>'},
        joints={"tcp": _joint("stator", "hand", "stator", "fixed")},
    )
    with pytest.raises(InvalidURDF, match=r"matches 2 frames.*FIXED_JOINT.*BODY"):
        from_urdf(xml, tip_frame="stator")
    robot = load(xml, tip_frame=("stator", "BODY"))
    assert robot.tip_frame == "stator" and robot.n == 3


def test_missing_mesh_is_named(tmp_path):
    mesh = '<collision><geometry><mesh filename="package://nopkg/m.stl"/></geometry></collision>'
    xml = gripper_arm(links={"l2": '<link name="l2">' + mesh + "</link>"})
    path = tmp_path / "arm.urdf"
    path.write_text(xml)
    with pytest.raises(InvalidURDF, match=r"nopkg/m\.stl") as err:
        from_urdf(str(path))
    assert err.value.argument == "package_dirs"
    # without collision geometry it loads
    robot = load(str(path), collision=False)
    assert robot.collision_model is None


def test_primitive_collision_geometry_is_loaded_and_reduced():
    box = '<collision><geometry><box size="0.1 0.2 0.3"/></geometry></collision>'
    xml = gripper_arm(
        links={
            "f1": '<link name="f1">' + box + "</link>",
            "l2": '<link name="l2">' + box + "</link>",
        }
    )
    robot = load(xml)
    geom = robot.collision_model
    assert geom.ngeoms == 2
    parents = sorted(
        robot.model.frames[o.parentFrame].name for o in geom.geometryObjects
    )
    assert parents == ["f1", "l2"]
    # the locked finger's box is carried by joint 3 now
    f1 = [o for o in geom.geometryObjects if o.name.startswith("f1")][0]
    assert robot.model.names[f1.parentJoint] == "j3"


@pytest.mark.parametrize(
    "change, match",
    [
        ({"links": {"l2": _link("l2", mass=-1.0)}}, "link 'l2': mass must be"),
        ({"links": {"l2": _link("l2", mass="nan")}}, "link 'l2': mass must be"),
        ({"links": {"l2": _link("l2", com="0 nan 0")}}, "link 'l2': inertial origin"),
        (
            {"links": {"l3": _link("l3", inertia=(1, 0, 0, -1, 0, 1))}},
            "link 'l3': inertia is not positive semi-definite",
        ),
        (
            {"joints": {"j1": _joint("j1", "base", "l1", limit=(1, -1))}},
            "joint 'j1': limit lower 1.0 is greater than upper -1.0",
        ),
        (
            {"joints": {"j3": _joint("j3", "l2", "l3", axis="0 0 0")}},
            "joint 'j3': axis must be",
        ),
        (
            {"joints": {"j3": _joint("j3", "l2", "l3", xyz="0 inf 0")}},
            "joint 'j3': origin xyz",
        ),
        (
            {
                "joints": {
                    "j3": _joint("j3", "l2", "l3", extra='<dynamics damping="-1"/>')
                }
            },
            "joint 'j3': dynamics damping",
        ),
        (
            {
                "joints": {
                    "f2": _joint(
                        "f2", "hand", "f2", "prismatic", extra='<mimic joint="ghost"/>'
                    )
                }
            },
            "joint 'f2': mimics 'ghost'",
        ),
    ],
)
def test_bad_urdf_values_name_the_link_or_joint(change, match):
    with pytest.raises(InvalidURDF, match=match):
        from_urdf(gripper_arm(**change))


def test_long_chains_are_refused_before_pinocchio():
    n = MAX_URDF_JOINTS + 1
    links = "".join(f'<link name="l{i}"/>' for i in range(n + 1))
    joints = "".join(_joint(f"j{i}", f"l{i}", f"l{i + 1}") for i in range(n))
    with pytest.raises(InvalidURDF, match=f"{n} movable joints"):
        from_urdf(f'<robot name="long">{links}{joints}</robot>')


def test_xml_string_with_a_bom_is_xml_not_a_path():
    robot = load("\ufeff" + gripper_arm())
    assert robot.n == 3


def test_absent_limits_are_said_in_limits_source():
    # HAND_2R's joint 2 is continuous with no <limit>: no velocity, effort limit
    robot = load(HAND_2R, tip_frame="tip")
    src = robot.limits_source
    assert src["velocity"] == "URDF <limit velocity>; absent (unlimited) for joints 2"
    assert src["torque"] == "URDF <limit effort>; absent (unlimited) for joints 2"
    assert src["acceleration"].endswith(
        "fallback constant for joints 2 (no effort limit or no inertia)"
    )
    assert robot.alim[1] == ALIM_FALLBACK and robot.jlim[1] == ALIM_FALLBACK / 0.05
