"""Read a URDF's raw XML and refuse the values its parsers accept silently.

urdfdom (pinocchio's URDF parser) drops an ``<inertial>`` whose mass or origin is
NaN, accepts a negative mass, a non positive semi-definite inertia, ``lower >
upper`` and a zero joint axis, and a very long chain makes pinocchio run out of
memory or crash. These checks read the XML first and raise :class:`InvalidURDF`
naming the link or joint. A rigid body's rotational inertia about its COM must be
symmetric positive semi-definite (its eigenvalues, the principal moments, are
sums ``∫ (r_j² + r_k²) dm ≥ 0``).
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InvalidURDF
from .robot import MAX_JOINTS

#: Largest number of movable joints accepted (pinocchio runs out of memory or
#: crashes on chains of 1 000–5 000 joints; 400 took 9 s and 4.1 GB): the same
#: bound as DH tables and description files, :data:`robots.robot.MAX_JOINTS`.
MAX_URDF_JOINTS = MAX_JOINTS
#: Largest number of ``<joint>`` elements, fixed ones included.
MAX_URDF_ELEMENTS = 8 * MAX_URDF_JOINTS
#: Largest URDF text accepted [bytes].
MAX_URDF_BYTES = 50_000_000

MOVABLE = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class JointInfo:
    """One URDF ``<joint>``: type, links, mimic and dynamics (from the raw XML)."""

    name: str
    type: str
    parent: str
    child: str
    mimic: tuple[str, float, float] | None  # (leader, multiplier, offset)


def read_xml(
    path: Any,
    argument: str = "path",
    kind: str = "URDF",
    max_bytes: int = MAX_URDF_BYTES,
) -> tuple[str, str | None]:
    """Return ``(xml text, file path or None)`` for a file path or XML string.

    A string whose first non-blank character (after an optional byte-order mark)
    is ``<`` is XML text; anything else is a file path.

    Args:
        path: the path or the XML text.
        argument: argument name in error messages.
        kind: "URDF" or "SRDF", for messages.
        max_bytes: largest text accepted.
    """
    a = argument
    if not isinstance(path, (str, os.PathLike)):
        raise InvalidURDF(
            f"{a} must be a {kind} file path or a {kind} XML string, "
            f"got {type(path).__name__}",
            argument=a,
        )
    text = os.fspath(path)
    if not isinstance(text, str):
        raise InvalidURDF(f"{a} must be a str path, not bytes", argument=a)
    if text.lstrip("\ufeff \t\r\n").startswith("<"):
        if len(text) > max_bytes:
            raise InvalidURDF(
                f"{a}: {kind} text longer than {max_bytes} characters", argument=a
            )
        return text.lstrip("\ufeff"), None
    if "\x00" in text or not os.path.isfile(text):
        raise InvalidURDF(f"{a}: no {kind} file at {text[:200]!r}", argument=a)
    if os.path.getsize(text) > max_bytes:
        raise InvalidURDF(f"{a}: {text!r} is larger than {max_bytes} bytes", argument=a)
    try:
        with open(text, encoding="utf-8-sig") as fh:
            return fh.read(), text
    except (OSError, UnicodeDecodeError) as err:
        raise InvalidURDF(
            f"{a}: cannot read {kind} file {text!r}: {err}", argument=a
        ) from err


def parse_xml(xml: str, argument: str, prefix: str) -> ET.Element:
    """Return the root element of ``xml``.

    Raises:
        InvalidURDF: the text does not parse (message ``"{prefix} does not parse
            as XML: ..."``, ``argument=argument``).
    """
    try:
        return ET.fromstring(xml)
    except ET.ParseError as err:
        raise InvalidURDF(
            f"{prefix} does not parse as XML: {err}", argument=argument
        ) from err


def parse_root(xml: str) -> ET.Element:
    """Parse the XML and check the root element and the size of the tree."""
    root = parse_xml(xml, "path", "path: URDF")
    if root.tag != "robot":
        raise InvalidURDF(
            f"path: URDF root element must be <robot>, got <{root.tag}>",
            argument="path",
        )
    joints = root.findall("joint")
    movable = sum(j.get("type") in MOVABLE for j in joints)
    if movable > MAX_URDF_JOINTS or len(joints) > MAX_URDF_ELEMENTS:
        raise InvalidURDF(
            f"path: the URDF has {movable} movable joints ({len(joints)} in all); "
            f"armtrack accepts at most {MAX_URDF_JOINTS} movable joints and "
            f"{MAX_URDF_ELEMENTS} joint elements (MAX_URDF_JOINTS)",
            argument="path",
        )
    return root


def _numbers(el: ET.Element | None, attr: str, n: int, default: str) -> np.ndarray:
    text = default if el is None else el.get(attr, default)
    try:
        vals = np.array([float(x) for x in text.split()], dtype=float)
    except ValueError:
        vals = np.full(n, np.nan)
    return vals if vals.shape == (n,) else np.full(n, np.nan)


def _bad(what: str, text: str) -> InvalidURDF:
    return InvalidURDF(f"path: {what} {text}", argument="path")


def _check_inertial(link: ET.Element) -> None:
    name = link.get("name")
    inertial = link.find("inertial")
    if inertial is None:
        return
    mass = _numbers(inertial.find("mass"), "value", 1, "0")[0]
    if not (math.isfinite(mass) and mass >= 0):
        raise _bad(f"link {name!r}:", f"mass must be a finite number >= 0, got {mass}")
    origin = inertial.find("origin")
    for attr in ("xyz", "rpy"):
        if not np.isfinite(_numbers(origin, attr, 3, "0 0 0")).all():
            raise _bad(f"link {name!r}:", f"inertial origin {attr} must be 3 finites")
    el = inertial.find("inertia")
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    v = [_numbers(el, k, 1, "0")[0] for k in keys]
    inertia = np.array([[v[0], v[1], v[2]], [v[1], v[3], v[4]], [v[2], v[4], v[5]]])
    if not np.isfinite(inertia).all():
        raise _bad(f"link {name!r}:", "inertia must be finite")
    eig = np.linalg.eigvalsh(inertia)
    if eig[0] < -1e-9 * max(1.0, abs(eig[-1])):
        raise _bad(
            f"link {name!r}:",
            "inertia is not positive semi-definite (principal moments "
            f"{np.array2string(eig, precision=4)})",
        )


def _check_joint(joint: ET.Element, links: set[str]) -> JointInfo:
    name = str(joint.get("name"))
    jtype = str(joint.get("type"))
    where = f"joint {name!r}:"
    if jtype in ("floating", "planar"):
        raise _bad(
            f"joint {name!r} is {jtype};",
            "armtrack handles fixed-base chains of revolute, continuous and "
            "prismatic joints",
        )
    parent = joint.find("parent")
    child = joint.find("child")
    if parent is None or child is None:
        raise _bad(where, "needs <parent link> and <child link>")
    for end in (parent.get("link"), child.get("link")):
        if end not in links:
            raise _bad(where, f"names link {end!r}, which is not a <link>")
    origin = joint.find("origin")
    for attr in ("xyz", "rpy"):
        if not np.isfinite(_numbers(origin, attr, 3, "0 0 0")).all():
            raise _bad(where, f"origin {attr} must be 3 finite numbers")
    mimic = None
    if jtype in MOVABLE:
        axis = _numbers(joint.find("axis"), "xyz", 3, "1 0 0")
        if not np.isfinite(axis).all() or np.linalg.norm(axis) < 1e-12:
            raise _bad(where, f"axis must be 3 finite numbers, not all 0; got {axis}")
        _check_limit(joint.find("limit"), where, jtype)
        dyn = joint.find("dynamics")
        for attr in ("damping", "friction"):
            val = _numbers(dyn, attr, 1, "0")[0]
            if not (math.isfinite(val) and val >= 0):
                raise _bad(where, f"dynamics {attr} must be finite and >= 0")
        m = joint.find("mimic")
        if m is not None:
            mult = _numbers(m, "multiplier", 1, "1")[0]
            off = _numbers(m, "offset", 1, "0")[0]
            if not (math.isfinite(mult) and math.isfinite(off)):
                raise _bad(where, "mimic multiplier and offset must be finite")
            mimic = (str(m.get("joint")), float(mult), float(off))
    return JointInfo(
        name, jtype, str(parent.get("link")), str(child.get("link")), mimic
    )


def _check_limit(lim: ET.Element | None, where: str, jtype: str) -> None:
    if lim is None:
        return
    for attr in ("effort", "velocity"):
        val = _numbers(lim, attr, 1, "0")[0]
        if not (math.isfinite(val) and val >= 0):
            raise _bad(where, f"limit {attr} must be finite and >= 0, got {val}")
    if jtype == "continuous":
        return
    lo = _numbers(lim, "lower", 1, "0")[0]
    hi = _numbers(lim, "upper", 1, "0")[0]
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise _bad(where, f"limit lower/upper must be finite, got {lo}, {hi}")
    if lo > hi:
        raise _bad(where, f"limit lower {lo} is greater than upper {hi}")


def check_values(root: ET.Element) -> dict[str, JointInfo]:
    """Check every link's inertial and every joint; return the joints by name.

    Raises:
        InvalidURDF: naming the link or joint with a bad value, a duplicate
            joint name, or a mimic joint whose leader is not a movable joint.
    """
    links = set()
    for link in root.findall("link"):
        links.add(link.get("name"))
        _check_inertial(link)
    joints: dict[str, JointInfo] = {}
    for el in root.findall("joint"):
        info = _check_joint(el, links)
        if info.name in joints:
            raise _bad(f"joint {info.name!r}:", "is defined twice")
        joints[info.name] = info
    for info in joints.values():
        if info.mimic is not None:
            leader = joints.get(info.mimic[0])
            if leader is None or leader.type not in MOVABLE or leader.mimic:
                raise _bad(
                    f"joint {info.name!r}:",
                    f"mimics {info.mimic[0]!r}, which is not a movable, non-mimic "
                    "joint of the URDF",
                )
    return joints


def unlimit_continuous(root: ET.Element) -> None:
    """Turn continuous joints into revolute ones with ±1e10 limits (in place).

    Pinocchio models a continuous joint with (cos, sin) coordinates (nq = 2);
    armtrack keeps one angle per joint, so the limits are set back to ±inf after
    parsing.
    """
    for joint in root.iter("joint"):
        if joint.get("type") != "continuous":
            continue
        joint.set("type", "revolute")
        lim = joint.find("limit")
        if lim is None:
            lim = ET.SubElement(joint, "limit")
        lim.set("lower", str(-1e10))
        lim.set("upper", str(1e10))
        lim.set("effort", lim.get("effort", "0"))
        lim.set("velocity", lim.get("velocity", "0"))
