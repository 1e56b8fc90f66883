"""Collision shapes for scenes (frozen, validated dataclasses).

:class:`Box`, :class:`Sphere`, :class:`Cylinder`, :class:`Capsule`, :class:`Mesh`.

Each shape is described in its own frame; a scene places it with a 4x4 pose.
Conventions (those of coal, which computes the distances):

* ``Box(size)``: full edge lengths ``(x, y, z)`` [m], centred on the origin;
* ``Sphere(radius)``: centred on the origin;
* ``Cylinder(radius, length)`` and ``Capsule(radius, length)``: axis along the
  local z axis, centred on the origin; ``length`` is the length of the straight
  part (a capsule adds a hemisphere of ``radius`` at each end, so it spans
  ``length + 2 radius`` along z);
* ``Mesh(path, scale)``: a mesh file (STL, OBJ, DAE, ... as coal's loader reads
  them) in its own frame, scaled by ``scale`` (a number or three per-axis
  factors). Distances to a mesh are those of its triangle soup: penetration depth
  is not signed inside a mesh (a point inside reads distance 0 or the distance to
  the nearest triangle), so give thin or closed obstacles as primitives where
  you can.

:func:`coal_geometry` turns a shape into the coal object pinocchio's
``GeometryObject`` takes; :func:`support_points` gives points whose convex hull
(inflated by the returned radius) contains the shape, for the displacement bound
of the certified motion check (:mod:`robots.motion_check`).
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import InvalidArgument
from .validation import as_scalar

Array = NDArray[np.float64]


def _check_lengths(shape: Any, *fields: str, zero_ok: str = "") -> None:
    """Replace each named field of a frozen shape by its checked value [m].

    Every field must be a finite number > 0, the one named ``zero_ok`` >= 0;
    errors name ``"<Class>.<field>"``.
    """
    for name in fields:
        value = as_scalar(
            getattr(shape, name),
            f"{type(shape).__name__}.{name}",
            positive=name != zero_ok,
            nonnegative=name == zero_ok,
        )
        object.__setattr__(shape, name, value)


def _positive3(value: Any, name: str, *, scalar_ok: bool = False) -> tuple[float, ...]:
    form = "a number or 3 positive numbers" if scalar_ok else "3 positive numbers"
    if isinstance(value, (str, bytes)):
        raise InvalidArgument(f"{name} must be {form}, got {value!r}", argument=name)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise InvalidArgument(
            f"{name} must be {form}, got {value!r}", argument=name
        ) from err
    if scalar_ok and arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,) or not (np.isfinite(arr).all() and (arr > 0).all()):
        raise InvalidArgument(f"{name} must be {form}, got {value!r}", argument=name)
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class Box:
    """A box of full edge lengths ``size = (x, y, z)`` [m], centred on its frame."""

    size: tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "size", _positive3(self.size, "Box.size"))


@dataclass(frozen=True)
class Sphere:
    """A sphere of ``radius`` [m] centred on its frame."""

    radius: float

    def __post_init__(self) -> None:
        _check_lengths(self, "radius")


@dataclass(frozen=True)
class Cylinder:
    """A cylinder of ``radius`` and ``length`` [m], axis z, centred on its frame."""

    radius: float
    length: float

    def __post_init__(self) -> None:
        _check_lengths(self, "radius", "length")


@dataclass(frozen=True)
class Capsule:
    """A capsule: segment of ``length`` along z, centred, swept by a ``radius`` ball."""

    radius: float
    length: float

    def __post_init__(self) -> None:
        _check_lengths(self, "radius", "length", zero_ok="length")


@dataclass(frozen=True)
class Mesh:
    """A mesh file (STL/OBJ/DAE...) scaled by ``scale`` (one or three factors)."""

    path: str
    scale: tuple[float, float, float] | float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.path, (str, os.PathLike)):
            raise InvalidArgument(
                f"Mesh.path must be a file path, got {self.path!r}", argument="path"
            )
        path = os.fspath(self.path)
        if not os.path.isfile(path):
            raise InvalidArgument(
                f"Mesh.path: no mesh file at {path!r}", argument="path"
            )
        object.__setattr__(self, "path", path)
        object.__setattr__(
            self, "scale", _positive3(self.scale, "Mesh.scale", scalar_ok=True)
        )


Shape = Box | Sphere | Cylinder | Capsule | Mesh
SHAPES: dict[str, type] = {
    "box": Box,
    "sphere": Sphere,
    "cylinder": Cylinder,
    "capsule": Capsule,
    "mesh": Mesh,
}


def check_shape(shape: Any, name: str = "shape") -> Shape:
    """Return ``shape`` if it is one of the shape classes, else raise.

    Raises:
        InvalidArgument: not a Box, Sphere, Cylinder, Capsule or Mesh.
    """
    if not isinstance(shape, (Box, Sphere, Cylinder, Capsule, Mesh)):
        raise InvalidArgument(
            f"{name} must be a Box, Sphere, Cylinder, Capsule or Mesh, got "
            f"{type(shape).__name__}",
            argument=name,
        )
    return shape


def coal_geometry(shape: Shape) -> Any:
    """Return the coal collision geometry of ``shape``.

    Raises:
        InvalidArgument: a mesh file coal cannot read.
    """
    import coal

    if isinstance(shape, Box):
        return coal.Box(*shape.size)
    if isinstance(shape, Sphere):
        return coal.Sphere(shape.radius)
    if isinstance(shape, Cylinder):
        return coal.Cylinder(shape.radius, shape.length)
    if isinstance(shape, Capsule):
        return coal.Capsule(shape.radius, shape.length)
    return _load_mesh(shape.path, shape.scale)


@functools.lru_cache(maxsize=64)
def _load_mesh(path: str, scale: tuple[float, float, float]) -> Any:
    """Read a mesh once (scenes rebuild their geometry on every change)."""
    import coal

    try:
        return coal.MeshLoader().load(path, np.array(scale))
    except Exception as err:  # noqa: BLE001 - coal raises plain RuntimeErrors
        raise InvalidArgument(
            f"Mesh.path: coal cannot read {path!r}: {err}", argument="path"
        ) from err


def support_points(geometry: Any) -> tuple[Array, float]:
    """Return ``(points (k, 3), radius)`` enclosing a coal geometry.

    The geometry lies within ``radius`` of the convex hull of ``points`` (local
    frame of the geometry).

    Spheres and capsules are exact (centre or segment ends plus the radius);
    convex hulls and meshes use their vertices; other coal geometries the corners
    of their local axis-aligned bounding box (exact for a box, an enclosure for a
    cylinder).
    """
    import coal

    if isinstance(geometry, coal.Sphere):
        return np.zeros((1, 3)), float(geometry.radius)
    if isinstance(geometry, coal.Capsule):
        h = float(geometry.halfLength)
        return np.array([[0.0, 0.0, -h], [0.0, 0.0, h]]), float(geometry.radius)
    if isinstance(geometry, coal.ConvexBase):
        return np.array(geometry.points()), 0.0
    if isinstance(geometry, coal.BVHModelBase):
        return np.array(geometry.vertices()), 0.0
    geometry.computeLocalAABB()
    box = geometry.aabb_local
    lo, hi = np.array(box.min_), np.array(box.max_)
    corners = np.array(
        [
            [(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]]
            for i in (0, 1)
            for j in (0, 1)
            for k in (0, 1)
        ]
    )
    return corners, 0.0


def shape_to_dict(shape: Shape) -> dict[str, Any]:
    """Return the YAML mapping of ``shape`` (``{"shape": "box", "size": [...]}``)."""
    if isinstance(shape, Box):
        return {"shape": "box", "size": list(shape.size)}
    if isinstance(shape, Sphere):
        return {"shape": "sphere", "radius": shape.radius}
    if isinstance(shape, (Cylinder, Capsule)):
        kind = "cylinder" if isinstance(shape, Cylinder) else "capsule"
        return {"shape": kind, "radius": shape.radius, "length": shape.length}
    scale = shape.scale
    return {
        "shape": "mesh",
        "path": shape.path,
        "scale": scale[0] if len(set(scale)) == 1 else list(scale),  # type: ignore[arg-type]
    }


__all__ = [
    "Box",
    "Sphere",
    "Cylinder",
    "Capsule",
    "Mesh",
    "Shape",
    "SHAPES",
    "check_shape",
    "coal_geometry",
    "support_points",
    "shape_to_dict",
]
