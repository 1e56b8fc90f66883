"""Read the parts of an SRDF (MoveIt's semantic robot description) armtrack uses.

An SRDF names joint *groups* (``<group>`` of ``<joint>``, ``<chain base_link
tip_link>``, ``<link>`` and nested ``<group>`` elements), named configurations
(``<group_state name group>`` with ``<joint name value>``), the pairs of links
whose collisions are never checked (``<disable_collisions link1 link2>``) and end
effectors (``<end_effector parent_link group>``). Everything else is ignored.
Joint names are resolved against the URDF's joint tree by :func:`group_joints`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from .errors import InvalidURDF
from .urdf_checks import parse_xml, read_xml

#: Largest SRDF accepted [bytes] (the biggest example-robot-data SRDF is 0.1 MB).
MAX_SRDF_BYTES = 20_000_000

#: group_state names used as a home configuration, in order of preference.
HOME_STATE_NAMES = ("home", "ready", "default")


@dataclass(frozen=True)
class SRDF:
    """The semantic description: groups, named states, disabled collision pairs.

    Attributes:
        groups: group name -> list of member elements, each ``("joint", name)``,
            ``("chain", (base_link, tip_link))``, ``("link", name)`` or
            ``("group", name)``, in file order.
        group_states: list of ``(state name, group name, {joint: value})`` in file
            order (values in rad or m).
        disabled_collisions: ``(link1, link2)`` pairs, in file order.
        end_effectors: list of ``(name, parent_link, group)``.
    """

    groups: dict[str, list[tuple[str, Any]]] = field(default_factory=dict)
    group_states: list[tuple[str, str, dict[str, float]]] = field(default_factory=list)
    disabled_collisions: tuple[tuple[str, str], ...] = ()
    end_effectors: list[tuple[str, str, str]] = field(default_factory=list)


def _value(text: str | None, where: str) -> float:
    try:
        value = float(text if text is not None else "nan")
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise InvalidURDF(
            f"srdf: {where} must have a finite value, got {text!r}", argument="srdf"
        )
    return value


def read_srdf(srdf: Any) -> SRDF:
    """Parse an SRDF file path or XML string.

    Raises:
        InvalidURDF: the file is missing, does not parse, or a group_state value is
            not a finite number (``argument="srdf"``).
    """
    text = read_xml(srdf, "srdf", "SRDF", MAX_SRDF_BYTES)[0]
    root = parse_xml(text, "srdf", "srdf:")
    groups: dict[str, list[tuple[str, Any]]] = {}
    for g in root.findall("group"):  # top level only: nested ones are references
        members: list[tuple[str, Any]] = []
        for el in g:
            if el.tag == "chain":
                members.append(("chain", (el.get("base_link"), el.get("tip_link"))))
            elif el.tag in ("joint", "link", "group") and el.get("name"):
                members.append((el.tag, el.get("name")))
        groups[str(g.get("name"))] = members
    states = []
    for s in root.iter("group_state"):
        values = {
            str(j.get("name")): _value(
                j.get("value"), f"group_state {s.get('name')!r} joint {j.get('name')!r}"
            )
            for j in s.iter("joint")
        }
        states.append((str(s.get("name")), str(s.get("group")), values))
    pairs = tuple(
        (str(d.get("link1")), str(d.get("link2")))
        for d in root.iter("disable_collisions")
    )
    effectors = [
        (str(e.get("name")), str(e.get("parent_link")), str(e.get("group")))
        for e in root.iter("end_effector")
    ]
    return SRDF(groups, states, pairs, effectors)


def group_joints(
    srdf: SRDF,
    name: str,
    chain_joints: Any,
    link_joint: dict[str, str],
    _seen: frozenset[str] = frozenset(),
) -> list[str]:
    """Return the joint names of SRDF group ``name`` (members expanded, in order).

    Args:
        srdf: the parsed SRDF.
        name: group name.
        chain_joints: callable ``(base_link, tip_link) -> [joint names]`` of the URDF.
        link_joint: URDF link name -> name of the joint whose child it is.

    Raises:
        InvalidURDF: no such group (the message lists the groups), or groups nest
            in a cycle (``argument="joints"``).
    """
    if name not in srdf.groups:
        raise InvalidURDF(
            f"joints: {name!r} is not an SRDF group; groups are {sorted(srdf.groups)}",
            argument="joints",
        )
    if name in _seen:
        raise InvalidURDF(
            f"joints: SRDF group {name!r} contains itself", argument="joints"
        )
    out: list[str] = []
    for kind, what in srdf.groups[name]:
        if kind == "joint":
            out.append(what)
        elif kind == "chain":
            out.extend(chain_joints(*what))
        elif kind == "link" and what in link_joint:
            out.append(link_joint[what])
        elif kind == "group":
            out.extend(
                group_joints(srdf, what, chain_joints, link_joint, _seen | {name})
            )
    return list(dict.fromkeys(out))


def home_values(srdf: SRDF | None, joint_names: list[str]) -> dict[str, float]:
    """Return SRDF home values for ``joint_names`` (``HOME_STATE_NAMES`` order).

    For each joint, the first state among "home", "ready", "default" (in that
    order, file order within a name) that gives it a value; joints no such state
    names are absent from the result.
    """
    out: dict[str, float] = {}
    if srdf is None:
        return out
    for wanted in HOME_STATE_NAMES:
        for state, _group, values in srdf.group_states:
            if state.lower() != wanted:
                continue
            for j in joint_names:
                if j in values and j not in out:
                    out[j] = values[j]
    return out


def any_state_values(srdf: SRDF | None, joint_names: list[str]) -> dict[str, float]:
    """Return, per joint, the value from the first group_state that names it."""
    out = home_values(srdf, joint_names)
    if srdf is None:
        return out
    for _state, _group, values in srdf.group_states:
        for j in joint_names:
            if j in values and j not in out:
                out[j] = values[j]
    return out
