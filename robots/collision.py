r"""Robot collision geometry: DH link capsules or the URDF's ``<collision>`` shapes.

Every robot gets a pinocchio ``GeometryModel`` (coal shapes) attached to its
joints, and the list of self-collision pairs worth checking.

**DH robots** (the whole catalog; no URDF needed). Each DH row *i* contributes a
capsule of the row's ``radius`` (:class:`~robots.dh.DHLink`, default
:data:`~robots.dh.DEFAULT_RADIUS`) around each of its two segments:

* standard DH (``A_i = Rot_z(θ_i) Trans_z(d_i) Trans_x(a_i) Rot_x(α_i)``): the
  ``d`` segment runs along ``z_{i-1}`` from the origin of frame *i-1*, the ``a``
  segment along ``x_i`` to the origin of frame *i*;
* modified DH (``Rot_x(α_{i-1}) Trans_x(a_{i-1}) Rot_z(θ_i) Trans_z(d_i)``): the
  ``a`` segment runs along ``x_{i-1}`` from the origin of frame *i-1*, the ``d``
  segment along ``z_i`` to the origin of frame *i*.

A segment is attached to the body it moves with. An ``a`` segment after joint
*i*'s rotation belongs to link *i* (standard) or to link *i-1* (modified: it
comes before joint *i*). A revolute joint's ``d`` segment lies on that joint's
axis, so it is attached to link *i* (the joint's rotation leaves it in place),
except for joint 1, whose axial segment is the pedestal and belongs to the fixed
base. A prismatic joint's ``d`` segment has a variable length; it is modelled as
the rail on the parent body that covers the whole stroke (``d + offset + qlim``,
and the origin of the parent frame; only ``d + offset`` when the joint is
unlimited). A non-identity tool adds a segment from the last DH frame to the tool
origin (last row's radius). A moving link left without any segment (both ``a``
and ``d`` zero, as in spherical wrists) gets a sphere of its radius at its joint,
the joint housing. Segments shorter than 1e-9 m are dropped; a radius of 0 gives
the row no geometry. Body names: ``"base"``, ``"link1"`` ... ``"linkN"``.

**URDF robots**: the ``<collision>`` geometry read by pinocchio (primitives and
meshes; each mesh is replaced by its convex hull, which contains it: distances
are fast, signed and never larger than the mesh's), as :func:`robots.from_urdf`
stores it in ``robot.collision_model`` (already reduced to the kept joints), with
the SRDF's ``robot.disabled_collision_pairs``. Body names are the URDF link
names.

**Self-collision pairs**: all pairs of geometries on different bodies, minus
pairs on adjacent bodies (one joint's body and its parent's), minus the SRDF's
``disable_collisions`` pairs, minus pairs that touch at ``robot.default_q``
(distance ≤ :data:`TOUCH_TOLERANCE`): those are in contact by design.

**Fixed geometry.** Geometry on the universe (the base) never moves, so its
distance to a world obstacle is a constant: such pairs carry no information for
planning and are not checked. An obstacle standing on (or through) the robot's
base is therefore allowed.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .errors import InvalidArgument

Array = NDArray[np.float64]

#: Pairs at most this far apart [m] at ``default_q`` are treated as touching.
TOUCH_TOLERANCE = 1e-6
_MIN_LENGTH = 1e-9


@dataclass(frozen=True)
class RobotGeometry:
    """The robot's collision geometry and its self-collision pairs.

    Attributes:
        model: pinocchio ``GeometryModel`` of the robot's geometry, attached to the
            joints of ``robot.model``.
        body_names: name of the body (link) of each geometry object.
        self_pairs: index pairs ``(i, j)``, ``i < j``, checked for self-collision.
        source: ``"dh"`` (capsules from the DH table) or ``"urdf"``.
    """

    model: Any
    body_names: tuple[str, ...]
    self_pairs: tuple[tuple[int, int], ...]
    source: str
    disabled: frozenset[frozenset[str]] = field(default_factory=frozenset)

    @property
    def fixed(self) -> tuple[bool, ...]:
        """Per geometry: True when it is attached to the universe (the base)."""
        return tuple(g.parentJoint == 0 for g in self.model.geometryObjects)


def capsule_placement(p0: Array, p1: Array) -> tuple[pin.SE3, float]:
    """Return the placement (z axis from ``p0`` to ``p1``, centred) and the length."""
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    z = np.array([0.0, 0.0, 1.0])
    if length < _MIN_LENGTH:
        R = np.eye(3)
    else:
        R = pin.Quaternion.FromTwoVectors(z, axis / length).matrix()
    return pin.SE3(R, 0.5 * (p0 + p1)), length


def _dh_segments(robot: Any) -> list[tuple[int, Array, Array, float, str]]:
    """Return (joint, p0_world, p1_world, radius, name) at q = 0 for a DH robot."""
    links = robot.links
    n = len(links)
    q0 = np.zeros(n)
    frames = np.concatenate([robot.base[None], robot.fk_all(q0)])  # DH frames 0..n
    segs: list[tuple[int, Array, Array, float, str]] = []
    standard = robot.convention == "standard"
    for i, L in enumerate(links, start=1):
        r = L.radius
        if r <= 0:
            continue
        F = frames[i - 1]
        o_prev, o_i = F[:3, 3], frames[i][:3, 3]
        if standard:
            z, a_dir = F[:3, 2], frames[i][:3, 0]
            bend = o_prev + (L.d + L.offset if not L.is_revolute else L.d) * z
            d_seg, a_seg = (o_prev, bend), (bend, bend + L.a * a_dir)
            a_joint = i
        else:
            z = frames[i][:3, 2]
            bend = o_prev + L.a * F[:3, 0]
            a_seg, d_seg = (o_prev, bend), (bend, o_i)
            a_joint = i - 1
        segs.append((a_joint, *a_seg, r, f"a{i}"))
        if L.is_revolute:
            segs.append((i if i > 1 else 0, *d_seg, r, f"d{i}"))
        else:
            base = d_seg[0] if standard else bend
            fixed = L.d + L.offset
            lo, hi = (
                (fixed, fixed)
                if L.qlim is None
                else (fixed + L.qlim[0], fixed + L.qlim[1])
            )
            segs.append(
                (i - 1, base + min(0.0, lo) * z, base + max(0.0, hi) * z, r, f"rail{i}")
            )
    if not np.allclose(robot.tool[:3, 3], 0.0) and links[-1].radius > 0:
        T = frames[n] @ robot.tool
        segs.append((n, frames[n][:3, 3], T[:3, 3], links[-1].radius, "tool"))
    segs = [s for s in segs if np.linalg.norm(s[2] - s[1]) >= _MIN_LENGTH]
    have = {s[0] for s in segs}
    for i, L in enumerate(links, start=1):
        if i not in have and L.radius > 0:
            # no segment moves with link i: a sphere at its joint (the housing)
            o = frames[i][:3, 3]
            segs.append((i, o, o, L.radius, f"joint{i}"))
    return segs


def _body_name(model: pin.Model, joint: int) -> str:
    return "base" if joint == 0 else f"link{joint}"


def dh_geometry_model(robot: Any) -> tuple[Any, list[str]]:
    """Return the capsule ``GeometryModel`` of a DH robot and its body names."""
    import coal

    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, np.zeros(robot.n))
    gm = pin.GeometryModel()
    names: list[str] = []
    for joint, p0, p1, r, tag in _dh_segments(robot):
        Minv = data.oMi[joint].inverse()
        placement, length = capsule_placement(Minv.act(p0), Minv.act(p1))
        geom = coal.Sphere(r) if length < _MIN_LENGTH else coal.Capsule(r, length)
        body = _body_name(model, joint)
        frame = model.getFrameId(body) if joint > 0 else 0
        obj = pin.GeometryObject(f"{body}/{tag}", joint, frame, placement, geom)
        gm.addGeometryObject(obj)
        names.append(body)
    return gm, names


def _urdf_geometry_model(robot: Any) -> tuple[Any, list[str]]:
    gm = getattr(robot, "collision_model", None)
    if gm is None:
        raise InvalidArgument(
            f"robot {robot.name!r} has no collision geometry: neither a DH table "
            "nor a URDF loaded with its <collision> elements (from_urdf(..., "
            "collision=True))",
            argument="robot",
        )
    hulls = pin.GeometryModel()
    for g in gm.geometryObjects:
        hulls.addGeometryObject(_convex(g))
    gm = hulls
    names = [
        robot.model.frames[g.parentFrame].name
        if 0 < g.parentFrame < len(robot.model.frames)
        else robot.model.names[g.parentJoint]
        for g in gm.geometryObjects
    ]
    return gm, names


def _convex(g: Any) -> Any:
    """Return a copy of the GeometryObject ``g`` with a mesh replaced by its hull.

    Distances between triangle soups are slow (milliseconds per pair) and unsigned;
    the convex hull contains the link, so its distances never exceed the mesh's
    (the certified check stays sound) and penetration is signed.
    """
    import coal

    out = pin.GeometryObject(g)
    geom = g.geometry
    if isinstance(geom, coal.BVHModelBase) and geom.num_vertices >= 4:
        geom = geom.clone()
        geom.buildConvexHull(True, "Qt")
        out.geometry = geom.convex
    return out


def _disabled(robot: Any) -> frozenset[frozenset[str]]:
    pairs = getattr(robot, "disabled_collision_pairs", None) or ()
    return frozenset(frozenset(p) for p in pairs)


def touching_pairs(
    robot: Any, gm: Any, pairs: Iterable[tuple[int, int]], q: Array
) -> set[tuple[int, int]]:
    """Return the pairs among ``pairs`` in contact (≤ TOUCH_TOLERANCE) at ``q``."""
    pairs = list(pairs)
    if not pairs:
        return set()
    test = gm.copy()
    test.removeAllCollisionPairs()
    for i, j in pairs:
        test.addCollisionPair(pin.CollisionPair(i, j))
    gd = pin.GeometryData(test)
    data = robot.model.createData()
    pin.computeDistances(robot.model, data, test, gd, q)
    pin.computeCollisions(test, gd, False)
    out = set()
    for k, (i, j) in enumerate(pairs):
        touching = gd.distanceResults[k].min_distance <= TOUCH_TOLERANCE
        if touching or gd.collisionResults[k].isCollision():
            out.add((i, j))
    return out


def robot_geometry(robot: Any) -> RobotGeometry:
    """Return the collision geometry of ``robot`` (see the module docstring).

    Raises:
        InvalidArgument: a robot with neither a DH table nor a URDF.
    """
    if (
        getattr(robot, "links", None) is not None
        and getattr(robot, "collision_model", None) is None
    ):
        gm, names = dh_geometry_model(robot)
        source = "dh"
    else:
        gm, names = _urdf_geometry_model(robot)
        source = "urdf"
    parents = robot.model.parents
    disabled = _disabled(robot)
    candidates = []
    objs = gm.geometryObjects
    for i in range(len(objs)):
        for j in range(i + 1, len(objs)):
            ji, jj = objs[i].parentJoint, objs[j].parentJoint
            if ji == jj or parents[ji] == jj or parents[jj] == ji:
                continue
            if frozenset((names[i], names[j])) in disabled:
                continue
            candidates.append((i, j))
    touching = touching_pairs(robot, gm, candidates, robot.default_q)
    pairs = tuple(p for p in candidates if p not in touching)
    return RobotGeometry(gm, tuple(names), pairs, source, disabled)


__all__ = [
    "RobotGeometry",
    "TOUCH_TOLERANCE",
    "robot_geometry",
    "dh_geometry_model",
    "capsule_placement",
    "touching_pairs",
]
