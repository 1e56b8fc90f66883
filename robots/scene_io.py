"""Scene files: obstacles and attached objects in YAML.

A file looks like this (lengths in metres, angles in radians)::

    robot: ur5                  # optional: catalog name or robot file, used when
                                # Scene.from_file gets no robot
    obstacles:
      - {name: table, shape: box, size: [1.2, 0.8, 0.05], xyz: [0.5, 0, -0.025]}
      - {name: ball, shape: sphere, radius: 0.1, xyz: [0.4, 0.2, 0.3],
         rpy: [0, 0, 0.5]}
      - {name: post, shape: cylinder, radius: 0.03, length: 0.6,
         pose: [[1, 0, 0, 0.3], [0, 1, 0, -0.4], [0, 0, 1, 0.3], [0, 0, 0, 1]]}
      - {name: part, shape: mesh, path: meshes/part.stl, scale: 0.001}
    attached:
      - {name: can, shape: capsule, radius: 0.03, length: 0.1, xyz: [0, 0, 0.08],
         mass: 0.4, com: [0, 0, 0], inertia: [1e-4, 1e-4, 5e-5],
         touch_links: [link6]}

A pose is ``pose`` (a 4x4 matrix) or ``xyz`` and/or ``rpy`` (roll-pitch-yaw,
``R = Rz(yaw) Ry(pitch) Rx(roll)``), in the world frame for obstacles and the tool
frame for attached objects; the default is the identity. Shape fields are those of
:mod:`robots.shapes`; a mesh ``path`` is relative to the scene file's folder.
``inertia`` is a 3x3 matrix or three principal moments. Files are read with
``yaml.safe_load``, at most :data:`MAX_FILE_BYTES` long; every error names the
file, the entry (``obstacles[2]``) and the field.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .errors import ArmtrackError, InvalidScene
from .shapes import SHAPES, Mesh, Shape, shape_to_dict

#: Largest scene file read [bytes].
MAX_FILE_BYTES = 1_000_000
_TOP = {"robot", "obstacles", "attached", "description"}
_POSE = {"pose", "xyz", "rpy"}
_FIELDS = {
    "box": {"size"},
    "sphere": {"radius"},
    "cylinder": {"radius", "length"},
    "capsule": {"radius", "length"},
    "mesh": {"path", "scale"},
}
_PAYLOAD = {"mass", "com", "inertia", "touch_links"}


def _fail(where: str, msg: str, **data: Any) -> InvalidScene:
    return InvalidScene(f"{where}: {msg}", argument="path", **data)


def _read(path: Any) -> tuple[dict[str, Any], Path]:
    import yaml

    if not isinstance(path, (str, os.PathLike)):
        raise InvalidScene(
            f"path must be a scene file path, got {type(path).__name__}",
            argument="path",
        )
    p = Path(path)
    if not p.is_file():
        raise InvalidScene(f"{p}: no such scene file", argument="path")
    size = p.stat().st_size
    if size > MAX_FILE_BYTES:
        raise _fail(
            str(p), f"file is {size} bytes; scene files are limited to {MAX_FILE_BYTES}"
        )
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as err:
        raise _fail(str(p), f"not valid YAML: {err}") from err
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise _fail(str(p), f"top level must be a mapping, got {type(data).__name__}")
    unknown = set(data) - _TOP
    if unknown:
        raise _fail(
            str(p),
            f"unknown key(s) {sorted(unknown)}; valid keys: {sorted(_TOP)}",
            field=sorted(unknown)[0],
        )
    return data, p


def _pose(entry: dict[str, Any], key: str, where: str) -> np.ndarray:
    if key in entry and ({"xyz", "rpy"} & set(entry)):
        raise _fail(where, f"give either {key} or xyz/rpy, not both", field=key)
    try:
        if key in entry:
            from .validation import as_transform

            return as_transform(entry[key], key)
        T = np.eye(4)
        if "rpy" in entry:
            rpy = np.asarray(entry["rpy"], dtype=float)
            if rpy.shape != (3,) or not np.isfinite(rpy).all():
                raise _fail(
                    where + ".rpy", "must be 3 finite angles [rad]", field="rpy"
                )
            T[:3, :3] = pin.rpy.rpyToMatrix(*rpy)
        if "xyz" in entry:
            xyz = np.asarray(entry["xyz"], dtype=float)
            if xyz.shape != (3,) or not np.isfinite(xyz).all():
                raise _fail(where + ".xyz", "must be 3 finite numbers [m]", field="xyz")
            T[:3, 3] = xyz
        return T
    except InvalidScene:
        raise
    except (ArmtrackError, TypeError, ValueError) as err:
        field = key if key in entry else ("rpy" if "rpy" in entry else "xyz")
        raise _fail(f"{where}.{field}", str(err), field=field) from err


def _shape(entry: dict[str, Any], where: str, folder: Path, extra: set[str]) -> Shape:
    kind = entry.get("shape")
    if kind not in SHAPES:
        raise _fail(
            where + ".shape",
            f"must be one of {sorted(SHAPES)}, got {kind!r}",
            field="shape",
        )
    allowed = {"name", "shape"} | _FIELDS[kind] | extra
    unknown = set(entry) - allowed
    if unknown:
        raise _fail(
            where,
            f"unknown field(s) {sorted(unknown)} for a {kind}; valid "
            f"fields: {sorted(allowed)}",
            field=sorted(unknown)[0],
        )
    kw = {k: entry[k] for k in _FIELDS[kind] if k in entry}
    if kind == "mesh" and isinstance(kw.get("path"), str):
        kw["path"] = str(folder / kw["path"])
    missing = sorted(_FIELDS[kind] - set(kw) - {"scale"})
    if missing:
        raise _fail(where, f"missing field(s) {missing} for a {kind}", field=missing[0])
    try:
        return SHAPES[kind](**kw)
    except ArmtrackError as err:
        field = str(err.argument or "shape").split(".")[-1]
        raise _fail(f"{where}.{field}", str(err), field=field) from err


def _entries(data: dict[str, Any], key: str, where: str) -> list[dict[str, Any]]:
    rows = data.get(key) or []
    if not isinstance(rows, list):
        raise _fail(where, f"{key} must be a list of entries", field=key)
    for i, row in enumerate(rows):
        if not isinstance(row, dict):
            raise _fail(f"{where}: {key}[{i}]", "must be a mapping", entry=i)
        if not isinstance(row.get("name"), str) or not row["name"]:
            raise _fail(
                f"{where}: {key}[{i}].name",
                "must be a non-empty string",
                entry=i,
                field="name",
            )
    return rows


def load_scene(
    path: str | os.PathLike[str], robot: Any, make: Callable[[Any], Any]
) -> Any:
    """Build a scene from a scene file (module docstring).

    Args:
        path: the YAML file.
        robot: the robot; None: the file's ``robot`` entry (catalog name or file).
        make: the scene class (``robots.Scene``), called with the robot.

    Raises:
        InvalidScene: any problem, naming the file, the entry and the field.
    """
    from .description import resolve_robot

    data, p = _read(path)
    where = str(p)
    if robot is None:
        spec = data.get("robot")
        if not isinstance(spec, str):
            raise _fail(
                where,
                "no robot given and the file has no 'robot' entry "
                "(a catalog name or robot file)",
                field="robot",
            )
        try:
            robot = resolve_robot(spec)
        except ArmtrackError as err:
            raise _fail(where + ".robot", str(err), field="robot") from err
    scene = make(robot)
    for key, extra in (
        ("obstacles", _POSE),
        ("attached", _PAYLOAD | {"pose_in_tool", "xyz", "rpy"}),
    ):
        for i, entry in enumerate(_entries(data, key, where)):
            at = f"{where}: {key}[{i}]"
            shape = _shape(entry, at, p.parent, extra)
            try:
                if key == "obstacles":
                    scene.add(shape, _pose(entry, "pose", at), name=entry["name"])
                    continue
                inertia = entry.get("inertia")
                if inertia is not None and np.shape(inertia) == (3,):
                    inertia = np.diag(np.asarray(inertia, dtype=float))
                scene.attach(
                    shape,
                    _pose(entry, "pose_in_tool", at),
                    name=entry["name"],
                    mass=entry.get("mass", 0.0),
                    com=entry.get("com", (0, 0, 0)),
                    inertia=inertia,
                    touch_links=entry.get("touch_links", ()),
                )
            except InvalidScene as err:
                if str(err).startswith(where):
                    raise
                field = getattr(err, "argument", None)
                raise _fail(f"{at}.{field}", str(err), entry=i, field=field) from err
            except ArmtrackError as err:
                field = getattr(err, "argument", None)
                raise _fail(f"{at}.{field}", str(err), entry=i, field=field) from err
    return scene


def _pose_dict(T: np.ndarray, key: str) -> dict[str, Any]:
    if np.array_equal(T, np.eye(4)):
        return {}
    return {key: [[float(v) for v in row] for row in T]}


def scene_dict(scene: Any, folder: Path | None = None) -> dict[str, Any]:
    """Return the scene-file mapping of ``scene`` (mesh paths relative to folder)."""
    from . import models

    out: dict[str, Any] = {}
    robot = scene.base_robot
    if robot.name in models.CATALOG:
        out["robot"] = robot.name
    elif getattr(robot, "urdf_path", None):
        out["robot"] = str(robot.urdf_path)

    def shape(s: Shape) -> dict[str, Any]:
        d = shape_to_dict(s)
        if isinstance(s, Mesh) and folder is not None:
            d["path"] = os.path.relpath(s.path, folder)
        return d

    out["obstacles"] = [
        {"name": o.name, **shape(o.shape), **_pose_dict(o.pose, "pose")}
        for o in scene.obstacles
    ]
    out["attached"] = [
        {
            "name": a.name,
            **shape(a.shape),
            **_pose_dict(a.pose_in_tool, "pose_in_tool"),
            "mass": a.mass,
            "com": [float(c) for c in a.com],
            "inertia": [[float(v) for v in row] for row in a.inertia],
            **({"touch_links": list(a.touch_links)} if a.touch_links else {}),
        }
        for a in scene.attached
    ]
    return out


def save_scene(scene: Any, path: str | os.PathLike[str]) -> str:
    """Write ``scene`` as a scene file; returns the path written.

    Raises:
        InvalidScene: the path cannot be written.
    """
    import yaml

    from .validation import as_output_path, writing

    try:
        text_path = as_output_path(path, "path")
    except ArmtrackError as err:
        raise InvalidScene(str(err), argument="path") from err
    p = Path(text_path)
    text = yaml.safe_dump(
        scene_dict(scene, p.resolve().parent),
        sort_keys=False,
        default_flow_style=None,
        width=100,
    )
    with writing(text_path, "path"):
        p.write_text("# armtrack scene\n" + text, encoding="utf-8")
    return text_path


__all__ = ["load_scene", "save_scene", "scene_dict", "MAX_FILE_BYTES"]
