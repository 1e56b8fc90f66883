"""URDF out: :func:`to_urdf` writes a :class:`robots.Robot` as a URDF."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from .robot import Robot


def _origin(parent: ET.Element, M: pin.SE3) -> None:
    rpy = pin.rpy.matrixToRpy(M.rotation)
    ET.SubElement(
        parent,
        "origin",
        xyz=" ".join(repr(float(x)) for x in M.translation),
        rpy=" ".join(repr(float(x)) for x in rpy),
    )


def _inertial(link: ET.Element, Y: pin.Inertia) -> None:
    """Write ``<inertial>``: COM origin, mass and the inertia about the COM."""
    inertial = ET.SubElement(link, "inertial")
    xyz = " ".join(repr(float(c)) for c in Y.lever)
    ET.SubElement(inertial, "origin", xyz=xyz, rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=repr(float(Y.mass)))
    I = Y.inertia
    keys = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1)}
    keys.update({"iyz": (1, 2), "izz": (2, 2)})
    ET.SubElement(
        inertial, "inertia", **{k: repr(float(I[ij])) for k, ij in keys.items()}
    )


def _axis(joint: pin.JointModel) -> str:
    """The joint axis in its frame: RX/RY/RZ (PX/...) or an unaligned joint's."""
    short = joint.shortname()
    if "Unaligned" in short:
        return " ".join(repr(float(c)) for c in joint.extract().axis)
    return {"X": "1 0 0", "Y": "0 1 0"}.get(short[-1], "0 0 1")


def _fmt(x: float) -> str:
    return repr(float(x)) if math.isfinite(x) else "0"


def to_urdf(robot: Robot, path: str | None = None) -> str:
    """Return a URDF describing ``robot`` (joints, inertias, limits, simple visuals).

    Joint origins and axes are pinocchio's joint placements and axes, so
    ``from_urdf(to_urdf(r))`` has the same FK, Jacobian and dynamics as ``r``
    (joint friction ``robot.viscous``/``robot.coulomb`` as ``<dynamics>``); the
    tool becomes a fixed child link named ``tool``. Visuals (DH robots) are
    cylinders along each link's a and d. Reflected motor inertia is not
    representable in URDF and is dropped (a note is written as an XML comment).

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
        _inertial(link, model.inertias[j])
        if robot.links is not None:
            _dh_visuals(link, robot, j - 1)
        jtype = "prismatic" if robot.joint_types[j - 1] == "prismatic" else "revolute"
        joint = ET.SubElement(root, "joint", name=model.names[j], type=jtype)
        _origin(joint, model.jointPlacements[j])
        ET.SubElement(joint, "parent", link=parent_link)
        ET.SubElement(joint, "child", link=link_name)
        ET.SubElement(joint, "axis", xyz=_axis(model.joints[j]))
        b = float(getattr(robot, "viscous", np.zeros(robot.n))[j - 1])
        c = float(getattr(robot, "coulomb", np.zeros(robot.n))[j - 1])
        if b or c:
            ET.SubElement(joint, "dynamics", damping=repr(b), friction=repr(c))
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
        from .validation import as_output_path, writing

        target = as_output_path(path, "path")
        with writing(target, "path"), open(target, "w", encoding="utf-8") as fh:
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
