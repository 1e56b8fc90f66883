"""Robot description files: a DH table with limits and inertial data in YAML.

A file looks like this (angles in radians unless ``angle_unit: deg``)::

    name: my_arm
    convention: standard          # or modified
    gravity: [0, 0, -9.81]        # m/s², world frame
    structure: ur                 # optional: names singularities
    default_q: [0, -1.57, 1.57, -1.57, -1.57, 0]
    base: [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]   # optional 4x4
    tool: [[1,0,0,0],[0,1,0,0],[0,0,1,0.1],[0,0,0,1]] # optional 4x4
    links:
      - {a: 0, alpha: 1.5708, d: 0.089, theta: 0, joint: revolute,
         qlim: [-6.28, 6.28], vlim: 3.14, alim: 15, jlim: 150, tau_lim: 150,
         mass: 3.7, com: [0, -0.02, 0], inertia: [0.01, 0.01, 0.006],
         motor_inertia: 0, gear_ratio: 1}

``inertia`` is a 3x3 matrix or three principal moments (about the COM, axes of
the link's DH frame). With ``angle_unit: deg``, alpha, theta, revolute offsets,
and revolute position/velocity/acceleration/jerk limits are in degrees.
Files are read with ``yaml.safe_load`` (no arbitrary object construction).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from .dh import DEFAULT_RADIUS, DHLink
from .errors import ArmtrackError, InvalidDescription

_TOP = {
    "name",
    "convention",
    "gravity",
    "structure",
    "default_q",
    "base",
    "tool",
    "links",
    "angle_unit",
    "task_rows",
    "description",
}
_LINK = {
    "a",
    "alpha",
    "d",
    "theta",
    "joint",
    "offset",
    "qlim",
    "vlim",
    "alim",
    "jlim",
    "tau_lim",
    "mass",
    "com",
    "inertia",
    "motor_inertia",
    "gear_ratio",
    "radius",
}
_REQUIRED = ("a", "alpha", "d", "theta")
DATA_DIR = Path(__file__).resolve().parent / "data"


def _fail(where: str, msg: str, **data: Any) -> InvalidDescription:
    return InvalidDescription(f"{where}: {msg}", argument="path", **data)


def load_description(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a description file into a plain dict (safe YAML), checking its keys.

    Raises:
        InvalidDescription: missing file, YAML syntax error, not a mapping, or an
            unknown key (the message lists the valid ones).
    """
    import yaml

    if not isinstance(path, (str, os.PathLike)):
        raise InvalidDescription(
            f"path must be a file path, got {type(path).__name__}", argument="path"
        )
    p = Path(path)
    if not p.is_file():
        raise InvalidDescription(f"{p}: no such description file", argument="path")
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as err:
        raise _fail(str(p), f"not valid YAML: {err}") from err
    if not isinstance(data, dict):
        raise _fail(str(p), f"top level must be a mapping, got {type(data).__name__}")
    unknown = set(data) - _TOP
    if unknown:
        raise _fail(
            str(p), f"unknown key(s) {sorted(unknown)}; valid keys: {sorted(_TOP)}"
        )
    return data


def from_file(path: str | os.PathLike[str]) -> Any:
    """Build a :class:`~robots.Robot` from a YAML description file.

    Raises:
        InvalidDescription: any problem, naming the file, the row
            (``links[i]``) and the field.
    """
    from .robot import from_dh

    data = load_description(path)
    where = str(path)
    unit = data.get("angle_unit", "rad")
    if unit not in ("rad", "deg"):
        raise _fail(where, f"angle_unit must be 'rad' or 'deg', got {unit!r}")
    k = math.pi / 180 if unit == "deg" else 1.0
    rows = data.get("links")
    if not isinstance(rows, list) or not rows:
        raise _fail(where, "links must be a non-empty list of DH rows")
    links = []
    for i, row in enumerate(rows):
        rw = f"{where}: links[{i}]"
        if not isinstance(row, dict):
            raise InvalidDescription(
                f"{rw}: must be a mapping of DH fields, got {type(row).__name__}",
                argument="path",
                row=i,
            )
        unknown = set(row) - _LINK
        if unknown:
            raise InvalidDescription(
                f"{rw}: unknown field(s) {sorted(unknown)}; "
                f"valid fields: {sorted(_LINK)}",
                argument="path",
                row=i,
                field=sorted(unknown)[0],
            )
        missing = [f for f in _REQUIRED if f not in row]
        if missing:
            raise InvalidDescription(
                f"{rw}: missing field(s) {missing}",
                argument="path",
                row=i,
                field=missing[0],
            )
        kw = dict(row)
        revolute = kw.get("joint", "revolute") == "revolute"
        try:
            for key in ("alpha", "theta"):
                kw[key] = float(kw[key]) * k
            if revolute:
                if "offset" in kw:
                    kw["offset"] = float(kw["offset"]) * k
                for key in ("vlim", "alim", "jlim"):
                    if kw.get(key) is not None:
                        kw[key] = float(kw[key]) * k
                if kw.get("qlim") is not None:
                    kw["qlim"] = tuple(float(x) * k for x in kw["qlim"])
        except (TypeError, ValueError) as err:
            raise InvalidDescription(
                f"{rw}: angles and limits must be numbers ({err})",
                argument="path",
                row=i,
            ) from err
        try:
            links.append(DHLink(**kw))
        except ArmtrackError as err:
            field = getattr(err, "argument", None)
            raise InvalidDescription(
                f"{rw}.{field}: {err}", argument="path", row=i, field=field
            ) from err
    opts: dict[str, Any] = {}
    for key in ("gravity", "base", "tool", "default_q", "task_rows", "structure"):
        if key in data and data[key] is not None:
            opts[key] = data[key]
    try:
        return from_dh(
            links,
            name=str(data.get("name", Path(where).stem)),
            convention=data.get("convention", "standard"),
            **opts,
        )
    except InvalidDescription:
        raise
    except ArmtrackError as err:
        raise _fail(where, str(err), field=getattr(err, "argument", None)) from err


def _num(x: float) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def to_dict(robot: Any) -> dict[str, Any]:
    """Return the description-file dict of a DH robot (radians, SI units).

    Raises:
        InvalidDescription: the robot has no DH table (e.g. it came from a URDF).
    """
    if getattr(robot, "links", None) is None:
        raise InvalidDescription(
            "robot: only DH robots can be written as description files "
            "(this one has no DH table; use robot.to_urdf())",
            argument="robot",
        )
    rows = []
    for L in robot.links:
        row: dict[str, Any] = {
            "a": L.a,
            "alpha": L.alpha,
            "d": L.d,
            "theta": L.theta,
            "joint": L.joint,
        }
        if L.offset:
            row["offset"] = L.offset
        if L.qlim is not None:
            row["qlim"] = [float(L.qlim[0]), float(L.qlim[1])]
        for key in ("vlim", "alim", "jlim", "tau_lim"):
            if getattr(L, key) is not None:
                row[key] = float(getattr(L, key))
        row["mass"] = L.mass
        row["com"] = [float(c) for c in L.com]
        I = np.asarray(L.inertia)
        if np.count_nonzero(I - np.diag(np.diag(I))) == 0:
            row["inertia"] = [float(v) for v in np.diag(I)]
        else:
            row["inertia"] = [[float(v) for v in r] for r in I]
        if L.motor_inertia:
            row["motor_inertia"] = L.motor_inertia
        if L.gear_ratio != 1.0:
            row["gear_ratio"] = L.gear_ratio
        if L.radius != DEFAULT_RADIUS:
            row["radius"] = L.radius
        rows.append(row)
    out: dict[str, Any] = {
        "name": robot.name,
        "convention": robot.convention,
        "gravity": [float(g) for g in robot.gravity_vector],
    }
    if robot.structure:
        out["structure"] = robot.structure
    out["default_q"] = [float(v) for v in robot.default_q]
    if robot.task_rows is not None:
        out["task_rows"] = list(robot.task_rows)
    if not np.allclose(robot.base, np.eye(4)):
        out["base"] = robot.base.tolist()
    if not np.allclose(robot.tool, np.eye(4)):
        out["tool"] = robot.tool.tolist()
    out["links"] = rows
    return out


def to_file(robot: Any, path: str | os.PathLike[str]) -> Path:
    """Write ``robot`` as a YAML description file; returns the path written."""
    import yaml

    from .validation import as_output_path

    try:
        p = Path(as_output_path(path, "path"))
    except ArmtrackError as err:
        raise InvalidDescription(str(err), argument="path") from err
    text = yaml.safe_dump(
        to_dict(robot), sort_keys=False, default_flow_style=None, width=100
    )
    p.write_text(
        f"# armtrack robot description: {robot.name}\n" + text, encoding="utf-8"
    )
    return p


def resolve_robot(spec: str) -> Any:
    """Return a robot from a catalog name or a description/URDF file path.

    Raises:
        InvalidDescription: neither a catalog name nor an existing file; the message
            lists the catalog names.
    """
    from . import models
    from .urdf import from_urdf

    if spec in models.CATALOG:
        return models.CATALOG[spec]()
    p = Path(spec)
    if p.is_file():
        if p.suffix.lower() == ".urdf":
            return from_urdf(str(p))
        return from_file(p)
    raise InvalidDescription(
        f"robot {spec!r} is neither a catalog name ({', '.join(models.CATALOG)}) "
        "nor an existing .yaml/.urdf file",
        argument="robot",
    )


__all__ = [
    "from_file",
    "to_file",
    "to_dict",
    "load_description",
    "resolve_robot",
    "DATA_DIR",
]
