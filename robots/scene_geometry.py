"""The combined geometry of a :class:`~robots.Scene` state (robot, held, world).

:class:`SceneGeometry` joins the robot's collision geometry
(:mod:`robots.collision`), the attached objects (on the tool's joint) and the
obstacles (on the universe) into one pinocchio ``GeometryModel`` with the checked
pairs (see :mod:`robots.scene`), and holds the displacement and pair bounds of
:mod:`robots.motion_check`. It is immutable: a scene builds a new one when its
contents change.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .distance import PairDistances
from .errors import InvalidArgument
from .motion_check import geometry_radii, pair_radii
from .shapes import Box, Capsule, Cylinder, Mesh, Shape, Sphere, coal_geometry
from .validation import as_array, as_scalar, as_transform, as_vector

Array = NDArray[np.float64]


def frozen(a: Array) -> Array:
    """Return a read-only float64 copy of ``a``."""
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def checked_payload(
    pose_in_tool: Any, mass: Any, com: Any, inertia: Any
) -> tuple[Array, float, Array, Array]:
    """The checked, read-only ``(pose_in_tool, mass, com, inertia)`` of an object.

    ``pose_in_tool`` None is I; ``inertia`` None is zeros (a point mass); the
    inertia returned is the symmetric part of a symmetric PSD (3, 3) matrix.

    Raises:
        InvalidArgument: a bad pose, a negative mass, a com that is not 3
            finite numbers, an inertia that is not symmetric PSD (3, 3).
    """
    T = (
        np.eye(4)
        if pose_in_tool is None
        else as_transform(pose_in_tool, "pose_in_tool")
    )
    mass = as_scalar(mass, "mass", nonnegative=True)
    c = as_vector(
        np.asarray(com, dtype=float) if not isinstance(com, str) else com, 3, "com"
    )
    I = np.zeros((3, 3)) if inertia is None else as_array(inertia, (3, 3), "inertia")
    if np.abs(I - I.T).max() > 1e-9 * max(1.0, np.abs(I).max()) or (
        np.linalg.eigvalsh(0.5 * (I + I.T))[0] < -1e-12
    ):
        raise InvalidArgument(
            "inertia must be a symmetric positive semi-definite 3x3 matrix",
            argument="inertia",
        )
    return frozen(T), mass, frozen(c), frozen(0.5 * (I + I.T))


@dataclass(frozen=True)
class Obstacle:
    """An obstacle: ``shape`` at ``pose`` (4x4, world frame), called ``name``."""

    name: str
    shape: Shape
    pose: Array


@dataclass(frozen=True)
class Attached:
    """An object held by the tool: ``shape`` at ``pose_in_tool`` and its payload.

    ``com`` [m] is in the object's frame, ``inertia`` [kg·m²] about the COM in the
    object's axes, ``mass`` [kg]. ``touch_links``: robot bodies it may touch.
    """

    name: str
    shape: Shape
    pose_in_tool: Array
    mass: float
    com: Array
    inertia: Array
    touch_links: tuple[str, ...] = ()


@dataclass(frozen=True)
class DistanceReport:
    """The smallest signed distance and where it is.

    Attributes:
        distance: smallest signed distance [m] over the checked pairs (negative in
            penetration; inf when nothing is checked).
        pair: the names of the two bodies (robot link, obstacle or attached
            object), or None when nothing is checked.
        points: the witness points (2, 3) on each body, world frame [m] (None when
            nothing is checked).
    """

    distance: float
    pair: tuple[str, str] | None
    points: Array | None


@dataclass(frozen=True)
class PlacedShape:
    """A piece of geometry for drawing: ``shape`` at ``pose`` (world) on ``body``.

    ``kind`` is ``"robot"``, ``"attached"`` or ``"obstacle"``.
    """

    name: str
    body: str
    kind: str
    shape: Shape
    pose: Array


class SceneGeometry:
    """The combined geometry model of one scene state (immutable once built).

    Args:
        scene: the :class:`~robots.Scene` (its robot, geometry, attached objects
            and obstacles are read).
    """

    def __init__(self, scene: Any) -> None:
        robot = scene.base_robot
        gm, names, pairs = _assemble(scene)
        self.model = robot.model
        self.gm = gm
        self.pairs = PairDistances(robot.model, gm)
        self.names = tuple(names)
        self.n_pairs = len(pairs)
        self.pair_list = pairs
        self.pieces = [
            (g.parentJoint, g.placement, g.geometry) for g in gm.geometryObjects
        ]
        self.joints = [g.parentJoint for g in gm.geometryObjects]
        lim = robot.qlim
        prismatic = np.array([t == "prismatic" for t in robot.joint_types])
        self.open_prismatic = prismatic & ~np.isfinite(lim).all(axis=1)
        extent = np.where(prismatic, np.abs(lim).max(axis=1), 0.0)
        extent[self.open_prismatic] = 0.0
        self.extent = extent
        self.bounds = self._bounds(extent)

    def _bounds(self, extent: Array) -> tuple[Array, Array]:
        R = geometry_radii(self.model, self.pieces, extent)
        r = R.max(axis=0) if len(R) else np.zeros(self.model.nv)
        return r, pair_radii(self.model, self.joints, R, self.pair_list)

    def bounds_for(self, q_lo: Array, q_hi: Array) -> tuple[Array, Array]:
        """Return (r (n,), M (p, n)) valid for configurations within q_lo..q_hi."""
        if not self.open_prismatic.any():
            return self.bounds
        extent = self.extent.copy()
        reach = np.maximum(np.abs(q_lo), np.abs(q_hi))
        extent[self.open_prismatic] = reach[self.open_prismatic]
        return self._bounds(extent)


def _assemble(scene: Any) -> tuple[Any, list[str], list[tuple[int, int]]]:
    """Return the combined GeometryModel, body names and checked pairs.

    Geometry order: robot, attached objects, obstacles (module docstring).
    """
    robot, geo = scene.base_robot, scene.geometry
    gm = geo.model.copy()
    gm.removeAllCollisionPairs()
    names = list(geo.body_names)
    n_robot = len(names)
    objs = gm.geometryObjects
    moving = [i for i in range(n_robot) if objs[i].parentJoint]
    frame = robot.model.frames[robot.tool_frame_id]
    tool_joint = frame.parentJoint
    attached_ids, obstacle_ids = [], []
    for a in scene.attached:
        placement = frame.placement * pin.SE3(a.pose_in_tool)
        obj = pin.GeometryObject(a.name, tool_joint, placement, coal_geometry(a.shape))
        gm.addGeometryObject(obj)
        attached_ids.append(len(names))
        names.append(a.name)
    for o in scene.obstacles:
        obj = pin.GeometryObject(o.name, 0, pin.SE3(o.pose), coal_geometry(o.shape))
        gm.addGeometryObject(obj)
        obstacle_ids.append(len(names))
        names.append(o.name)
    pairs = list(geo.self_pairs)
    pairs += [(i, k) for i in moving for k in obstacle_ids]
    objs = gm.geometryObjects
    for a, i in zip(scene.attached, attached_ids, strict=True):
        pairs += [(i, k) for k in obstacle_ids]
        pairs += [
            (r, i)
            for r in range(n_robot)
            if objs[r].parentJoint != tool_joint and names[r] not in a.touch_links
        ]
    for i, j in pairs:
        gm.addCollisionPair(pin.CollisionPair(i, j))
    return gm, names, pairs


def shape_of(g: Any) -> Shape:
    """Return our shape for a coal geometry (meshes: the GeometryObject's file)."""
    import coal

    geom = g.geometry
    if isinstance(geom, coal.Sphere):
        return Sphere(geom.radius)
    if isinstance(geom, coal.Capsule):
        return Capsule(geom.radius, 2 * geom.halfLength)
    if isinstance(geom, coal.Cylinder):
        return Cylinder(geom.radius, 2 * geom.halfLength)
    if isinstance(geom, coal.Box):
        return Box(tuple(2 * np.asarray(geom.halfSide)))
    return Mesh(g.meshPath, tuple(np.asarray(g.meshScale, dtype=float)))


__all__ = [
    "Attached",
    "DistanceReport",
    "Obstacle",
    "PlacedShape",
    "SceneGeometry",
    "frozen",
    "shape_of",
]
