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

``theta`` may be omitted (0). ``inertia`` is a 3x3 matrix or three principal
moments (about the COM, axes of the link's DH frame). With ``angle_unit: deg``,
alpha, theta, revolute offsets, and revolute position/velocity/acceleration/jerk
limits are in degrees, and errors about them quote degrees; ``default_q`` is in
radians either way. Values obey :class:`~robots.DHLink`'s bounds.

Files are read by :mod:`robots.safe_yaml`: no arbitrary object construction, at
most 1 MB, 32 levels of nesting and 100 000 nodes with aliases expanded (an
"alias bomb" is refused up front), and YAML 1.2 scalars (``1e3`` is a float,
``1:30`` a string, ``012`` the integer 12, only ``true``/``false`` are booleans).
Messages quote at most 120 characters of the file's content.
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
_REQUIRED = ("a", "alpha", "d")  # theta defaults to 0
#: Fields in degrees when ``angle_unit: deg`` (the last five for revolute joints).
_ANGLES = ("alpha", "theta", "offset", "qlim", "vlim", "alim", "jlim")
_ALWAYS_ANGLES = ("alpha", "theta")
_DEG = 180.0 / math.pi


#: Longest text of a message quoting file content [characters].
_MAX_QUOTE = 120


def _fail(where: str, msg: str, **data: Any) -> InvalidDescription:
    return InvalidDescription(f"{_clip(where)}: {msg}", argument="path", **data)


def _clip(text: str) -> str:
    """Shorten quoted file content so that a message stays one readable line."""
    if len(text) <= _MAX_QUOTE:
        return text
    return f"{text[: _MAX_QUOTE - 3]}... ({len(text)} characters)"


def load_description(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a description file into a plain dict (safe YAML), checking its keys.

    Raises:
        InvalidDescription: missing file, YAML syntax error, not a mapping, or an
            unknown key (the message lists the valid ones).
    """
    import yaml

    from . import safe_yaml

    if not isinstance(path, (str, os.PathLike)):
        raise InvalidDescription(
            f"path must be a file path, got {type(path).__name__}", argument="path"
        )
    p = Path(path)
    if not p.is_file():
        raise InvalidDescription(f"{p}: no such description file", argument="path")
    if p.stat().st_size > safe_yaml.MAX_BYTES:
        raise _fail(
            str(p),
            f"file of {p.stat().st_size} bytes; a description file may have at most "
            f"{safe_yaml.MAX_BYTES} bytes",
        )
    try:
        with open(p, "rb") as fh:
            raw = fh.read(safe_yaml.MAX_BYTES + 1)
        data = safe_yaml.load(raw.decode("utf-8"))
    except safe_yaml.YAMLLimitError as err:
        raise _fail(str(p), f"refused: {err}") from err
    except (yaml.YAMLError, UnicodeDecodeError) as err:
        raise _fail(str(p), f"not valid YAML: {_clip(str(err))}") from err
    if not isinstance(data, dict):
        raise _fail(str(p), f"top level must be a mapping, got {type(data).__name__}")
    unknown = [k for k in data if k not in _TOP]
    if unknown:
        raise _fail(
            str(p),
            f"unknown key(s) {_clip(repr(unknown))}; valid keys: {sorted(_TOP)}",
        )
    return data


def from_file(path: str | os.PathLike[str]) -> Any:
    """Build a :class:`~robots.Robot` from a YAML description file.

    Raises:
        InvalidDescription: any problem, naming the file, the row
            (``links[i]``) and the field; angles are quoted in the file's unit.
    """
    from .dh import from_dh
    from .robot import MAX_JOINTS

    data = load_description(path)
    where = str(path)
    unit = data.get("angle_unit", "rad")
    if unit not in ("rad", "deg"):
        raise _fail(
            where, f"angle_unit must be 'rad' or 'deg', got {_clip(repr(unit))}"
        )
    rows = data.get("links")
    if not isinstance(rows, list) or not rows:
        raise _fail(where, "links must be a non-empty list of DH rows")
    if len(rows) > MAX_JOINTS:
        raise _fail(
            where,
            f"links has {len(rows)} rows; armtrack handles at most MAX_JOINTS = "
            f"{MAX_JOINTS} joints",
        )
    links = [
        _link(row, i, f"{_clip(where)}: links[{i}]", unit) for i, row in enumerate(rows)
    ]
    name = data.get("name", Path(where).stem)
    if not isinstance(name, str):
        raise _fail(where, f"name must be a string, got {type(name).__name__}")
    opts: dict[str, Any] = {}
    for key in ("gravity", "base", "tool", "default_q", "task_rows", "structure"):
        if key in data and data[key] is not None:
            opts[key] = data[key]
    try:
        return from_dh(
            links, name=name, convention=data.get("convention", "standard"), **opts
        )
    except ArmtrackError as err:
        raise _fail(where, str(err), field=getattr(err, "argument", None)) from err


def _link(row: Any, i: int, rw: str, unit: str) -> DHLink:
    """Return the DHLink of ``links[i]`` (angles converted from ``unit``)."""
    if not isinstance(row, dict):
        raise InvalidDescription(
            f"{rw}: must be a mapping of DH fields, got {type(row).__name__}",
            argument="path",
            row=i,
        )
    unknown = [f for f in row if f not in _LINK]
    if unknown:
        raise InvalidDescription(
            f"{rw}: unknown field(s) {_clip(repr(unknown))}; "
            f"valid fields: {sorted(_LINK)}",
            argument="path",
            row=i,
            field=_clip(str(unknown[0])),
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
    if unit == "deg":
        revolute = kw.get("joint", "revolute") == "revolute"
        fields = [f for f in _ANGLES if f in kw and (revolute or f in _ALWAYS_ANGLES)]
        for f in fields:
            kw[f] = _from_degrees(kw[f], f, rw, i)
    try:
        return DHLink(**kw)
    except ArmtrackError as err:
        field = getattr(err, "argument", None)
        raise InvalidDescription(
            f"{rw}.{field}: {err}", argument="path", row=i, field=field
        ) from err


def _from_degrees(value: Any, field: str, rw: str, i: int) -> Any:
    """Convert a degree value (or qlim pair) to radians, checking it in degrees."""
    from .dh_checks import MAX_ANGLE, MAX_LIMIT

    bound = (MAX_LIMIT if field in ("vlim", "alim", "jlim") else MAX_ANGLE) * _DEG
    if value is None and field != "alpha" and field != "theta":
        return None
    pair = field == "qlim"
    items = value if pair and isinstance(value, list) else [value]
    if pair and len(items) != 2:
        raise _row_fail(
            rw, i, field, f"must be [min, max] in deg, got {_clip(repr(value))}"
        )
    out = []
    for x in items:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise _row_fail(
                rw, i, field, f"must be a number in deg, got {_clip(repr(x))}"
            )
        try:
            v = float(x)
        except OverflowError as err:
            raise _row_fail(
                rw, i, field, "must be finite, got an int too large for a float"
            ) from err
        if not (math.isfinite(v) and abs(v) <= bound):
            raise _row_fail(
                rw,
                i,
                field,
                f"must be finite with |value| <= {bound:g} deg, got {v:g} deg",
            )
        out.append(v)
    if pair and out[0] > out[1]:
        raise _row_fail(
            rw,
            i,
            field,
            f"must have min <= max, got min {out[0]:g} deg > max {out[1]:g} deg",
        )
    rad = [v / _DEG for v in out]
    return (rad[0], rad[1]) if pair else rad[0]


def _row_fail(rw: str, i: int, field: str, msg: str) -> InvalidDescription:
    return InvalidDescription(
        f"{rw}.{field}: {msg}", argument="path", row=i, field=field
    )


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

    from .validation import as_output_path, writing

    try:
        p = Path(as_output_path(path, "path"))
    except ArmtrackError as err:
        raise InvalidDescription(str(err), argument="path") from err
    text = yaml.safe_dump(
        to_dict(robot), sort_keys=False, default_flow_style=None, width=100
    )
    with writing(str(p), "path"):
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
]
