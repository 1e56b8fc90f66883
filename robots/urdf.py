"""URDF in and out: :func:`from_urdf` (pinocchio's parser) and :func:`to_urdf`.

``from_urdf`` accepts serial chains of revolute, continuous and prismatic joints
(fixed joints are merged by pinocchio). Continuous joints are read as revolute
joints without position limits so that joint vectors stay of length ``n``.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .errors import InvalidURDF

if TYPE_CHECKING:
    from .robot import Robot


def _read_xml(path: Any) -> tuple[str, str | None]:
    if not isinstance(path, (str, os.PathLike)):
        raise InvalidURDF(
            "path must be a URDF file path or a URDF XML string, "
            f"got {type(path).__name__}",
            argument="path",
        )
    text = os.fspath(path)
    if text.lstrip().startswith("<"):
        return text, None
    if not os.path.isfile(text):
        raise InvalidURDF(f"path: no URDF file at {text!r}", argument="path")
    try:
        with open(text, encoding="utf-8") as fh:
            return fh.read(), text
    except (OSError, UnicodeDecodeError) as err:
        raise InvalidURDF(
            f"path: cannot read URDF file {text!r}: {err}", argument="path"
        ) from err


def from_urdf(
    path: Any,
    *,
    tip_frame: str | None = None,
    gravity: Any = (0.0, 0.0, -9.81),
    package_dirs: list[str] | None = None,
) -> Robot:
    """Build a :class:`Robot` from a URDF file (or an XML string).

    Args:
        path: path to a ``.urdf`` file, or the URDF XML text itself.
        tip_frame: name of the frame used as the tool (default: the frame named
            ``tool`` if present, else the last frame of the chain).
        gravity: (3,) gravity in the world frame [m/s²].
        package_dirs: directories to resolve ``package://`` mesh paths (viewer only).

    Raises:
        InvalidURDF: the file does not exist or does not parse, has a floating or
            multi-DOF joint, or ``tip_frame`` is not a frame of the model.
    """
    from .robot import Robot
    from .validation import as_vector

    xml, file_path = _read_xml(path)
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as err:
        raise InvalidURDF(
            f"path: URDF does not parse as XML: {err}", argument="path"
        ) from err
    if root.tag != "robot":
        raise InvalidURDF(
            f"path: URDF root element must be <robot>, got <{root.tag}>",
            argument="path",
        )
    for joint in root.iter("joint"):
        jtype = joint.get("type")
        if jtype == "continuous":
            joint.set("type", "revolute")
            lim = joint.find("limit")
            if lim is None:
                lim = ET.SubElement(joint, "limit")
            lim.set("lower", str(-1e10))
            lim.set("upper", str(1e10))
            lim.set("effort", lim.get("effort", "0"))
            lim.set("velocity", lim.get("velocity", "0"))
        elif jtype in ("floating", "planar"):
            raise InvalidURDF(
                f"path: joint {joint.get('name')!r} is {jtype}; armtrack handles "
                "fixed-base "
                "serial chains of revolute, continuous and prismatic joints",
                argument="path",
            )
    try:
        model = pin.buildModelFromXML(ET.tostring(root, encoding="unicode"))
    except (RuntimeError, ValueError) as err:
        raise InvalidURDF(
            f"path: pinocchio could not build the URDF model: {err}", argument="path"
        ) from err
    if model.nq == 0:
        raise InvalidURDF("path: the URDF has no movable joint", argument="path")
    if model.nq != model.nv:
        raise InvalidURDF(
            "path: the URDF has multi-DOF joints (nq != nv)", argument="path"
        )
    # unlimited continuous joints back to ±inf
    lo = np.array(model.lowerPositionLimit)
    hi = np.array(model.upperPositionLimit)
    lo[lo <= -1e9] = -np.inf
    hi[hi >= 1e9] = np.inf
    model.lowerPositionLimit = lo
    model.upperPositionLimit = hi
    # zero effort/velocity in URDF means "not given"
    eff = np.array(model.effortLimit)
    eff[eff <= 0] = np.inf
    model.effortLimit = eff
    vel = np.array(model.velocityLimit)
    vel[vel <= 0] = np.inf
    model.velocityLimit = vel
    g = as_vector(gravity, 3, "gravity")
    model.gravity = pin.Motion(np.concatenate([g, np.zeros(3)]))

    joint_types = []
    for j in range(1, model.njoints):
        short = model.joints[j].shortname()
        if short.startswith("JointModelP"):
            joint_types.append("prismatic")
        elif short.startswith("JointModelR"):
            joint_types.append("revolute")
        else:
            raise InvalidURDF(f"path: unsupported joint type {short}", argument="path")
    parents = [model.parents[j] for j in range(1, model.njoints)]
    if any(p != j for j, p in enumerate(parents)):
        raise InvalidURDF(
            "path: the URDF is not a serial chain (a joint has two children)",
            argument="path",
        )

    names = [f.name for f in model.frames]
    if tip_frame is None:
        tip_frame = "tool" if "tool" in names else names[-1]
    if not isinstance(tip_frame, str) or not model.existFrame(tip_frame):
        raise InvalidURDF(
            f"tip_frame {tip_frame!r} is not a frame of the URDF; frames are {names}",
            argument="tip_frame",
        )
    tool_id = model.getFrameId(tip_frame)
    link_ids = []
    for j in range(1, model.njoints):
        jname = model.names[j]
        link_ids.append(model.getFrameId(jname))
    return Robot(
        model,
        tool_frame_id=tool_id,
        link_frame_ids=link_ids,
        joint_types=joint_types,
        name=model.name,
        links=None,
        convention="urdf",
        urdf_path=file_path,
        package_dirs=list(package_dirs) if package_dirs else None,
    )


def _origin(parent: ET.Element, M: pin.SE3) -> None:
    rpy = pin.rpy.matrixToRpy(M.rotation)
    ET.SubElement(
        parent,
        "origin",
        xyz=" ".join(repr(float(x)) for x in M.translation),
        rpy=" ".join(repr(float(x)) for x in rpy),
    )


def _fmt(x: float) -> str:
    return repr(float(x)) if math.isfinite(x) else "0"


def to_urdf(robot: Robot, path: str | None = None) -> str:
    """Return a URDF describing ``robot`` (joints, inertias, limits, simple visuals).

    Joint origins are pinocchio's joint placements, so ``from_urdf(to_urdf(r))``
    has the same FK, Jacobian and dynamics as ``r``; the tool becomes a fixed
    child link named ``tool``. Visuals are cylinders along each link's a and d.
    Reflected motor inertia is not representable in URDF and is dropped (a note is
    written as an XML comment).

    Args:
        robot: the robot.
        path: if given, the file to write (its directory must exist).
    """
    model = robot.model
    root = ET.Element("robot", name=robot.name or "armtrack_robot")
    ET.SubElement(root, "link", name="base_link")
    parent_link = "base_link"
    for j in range(1, model.njoints):
        link_name = f"link{j}"
        link = ET.SubElement(root, "link", name=link_name)
        Y = model.inertias[j]
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(
            inertial,
            "origin",
            xyz=" ".join(repr(float(c)) for c in Y.lever),
            rpy="0 0 0",
        )
        ET.SubElement(inertial, "mass", value=repr(float(Y.mass)))
        I = Y.inertia
        ET.SubElement(
            inertial,
            "inertia",
            ixx=repr(float(I[0, 0])),
            ixy=repr(float(I[0, 1])),
            ixz=repr(float(I[0, 2])),
            iyy=repr(float(I[1, 1])),
            iyz=repr(float(I[1, 2])),
            izz=repr(float(I[2, 2])),
        )
        if robot.links is not None:
            _dh_visuals(link, robot, j - 1)
        jtype = "prismatic" if robot.joint_types[j - 1] == "prismatic" else "revolute"
        joint = ET.SubElement(root, "joint", name=model.names[j], type=jtype)
        _origin(joint, model.jointPlacements[j])
        ET.SubElement(joint, "parent", link=parent_link)
        ET.SubElement(joint, "child", link=link_name)
        ET.SubElement(joint, "axis", xyz="0 0 1")
        lo = model.lowerPositionLimit[j - 1]
        hi = model.upperPositionLimit[j - 1]
        if not (math.isfinite(lo) and math.isfinite(hi)):
            if jtype == "revolute":
                joint.set("type", "continuous")
                lo = hi = 0.0
            else:
                lo, hi = -1e3, 1e3
        ET.SubElement(
            joint,
            "limit",
            lower=_fmt(lo),
            upper=_fmt(hi),
            effort=_fmt(model.effortLimit[j - 1]),
            velocity=_fmt(model.velocityLimit[j - 1]),
        )
        parent_link = link_name
    # tool frame as a fixed link
    tool_frame = model.frames[robot.tool_frame_id]
    ET.SubElement(root, "link", name="tool")
    fixed = ET.SubElement(root, "joint", name="tool_joint", type="fixed")
    _origin(fixed, tool_frame.placement)
    ET.SubElement(fixed, "parent", link=parent_link)
    ET.SubElement(fixed, "child", link="tool")
    if np.any(np.asarray(model.armature) != 0):
        root.insert(
            0, ET.Comment("armtrack: reflected motor inertia (armature) not in URDF")
        )
    ET.indent(root)
    text = '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
    if path is not None:
        from .validation import as_output_path

        with open(as_output_path(path, "path"), "w", encoding="utf-8") as fh:
            fh.write(text)
    return text


def _dh_visuals(link: ET.Element, robot: Robot, i: int) -> None:
    """Cylinders for link i: the joint axis, and segments along d and a."""
    L = robot.links[i]  # type: ignore[index]
    radius = 0.03
    vis = ET.SubElement(link, "visual")
    ET.SubElement(vis, "origin", xyz="0 0 0", rpy="0 0 0")
    geom = ET.SubElement(vis, "geometry")
    ET.SubElement(geom, "cylinder", radius=repr(radius * 1.3), length=repr(radius * 3))
    if abs(L.a) > 1e-9:
        vis = ET.SubElement(link, "visual")
        ET.SubElement(vis, "origin", xyz=f"{L.a / 2!r} 0 0", rpy=f"0 {math.pi / 2!r} 0")
        geom = ET.SubElement(vis, "geometry")
        ET.SubElement(geom, "cylinder", radius=repr(radius), length=repr(abs(L.a)))
