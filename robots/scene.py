r"""A :class:`Scene`: the robot, obstacles and held objects, with collision queries.

``Scene(robot)`` starts from the robot's collision geometry and self-collision
pairs (:mod:`robots.collision`). Obstacles are shapes (:mod:`robots.shapes`) at
4x4 poses in the world frame (the frame of ``robot.base``); objects attached to
the tool move with it. Which pairs are checked:

* robot–robot: the self-collision pairs of :func:`robots.collision.robot_geometry`;
* robot–obstacle: every moving robot body against every obstacle (the fixed base
  is not checked against obstacles: that distance never changes, so an obstacle
  touching the base is allowed);
* attached–obstacle, and attached–robot except the tool's own link (the body
  the tool frame is on) and the bodies named in ``touch_links``;
* obstacle–obstacle: never (obstacles may touch or overlap each other).

Distances are signed (negative in penetration for primitive pairs; see
:mod:`robots.shapes` for meshes) and computed by coal through pinocchio
(``pin.computeDistances``/``pin.computeCollisions``, the latter through an AABB-tree
broad phase). ``check_motion`` is the
certified segment check of :mod:`robots.motion_check`.

An attached object's ``mass``, ``com`` (in the object's frame) and ``inertia``
(about the COM, axes of the object's frame) are a payload: :attr:`Scene.robot` is a
copy of the robot with those bodies appended to the tool's joint, so its
dynamics, torque-limit checks and computed torque see the payload; the robot
passed in is never modified (:attr:`Scene.base_robot`).

Reads (every query) may run from several threads at once: each thread gets its
own pinocchio ``Data`` and ``GeometryData``. Mutations (add, remove, attach,
detach) must not race with queries. Scenes pickle (the robot and the object
list; geometry is rebuilt on load).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .collision import RobotGeometry, robot_geometry
from .errors import InvalidArgument, InvalidScene
from .motion_check import DISTANCE_FLOOR, DISTANCE_MARGIN, MotionReport, certify_path
from .scene_geometry import (
    Attached,
    DistanceReport,
    Obstacle,
    PlacedShape,
    SceneGeometry,
    checked_payload,
    frozen,
    shape_of,
)
from .shapes import Shape, check_shape, coal_geometry
from .validation import as_array, as_scalar, as_transform, as_vector

_BroadPhase = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager
Array = NDArray[np.float64]


class Scene:
    """The robot plus named obstacles and attached objects (see module docstring).

    Args:
        robot: a :class:`~robots.Robot` (DH or URDF) with collision geometry.

    Raises:
        InvalidArgument: ``robot`` is not a Robot or has no collision geometry.
    """

    def __init__(self, robot: Any) -> None:
        if not hasattr(robot, "model") or not hasattr(robot, "tool_frame_id"):
            raise InvalidArgument(
                f"robot must be a robots.Robot, got {type(robot).__name__}",
                argument="robot",
            )
        self.base_robot = robot
        self.geometry: RobotGeometry = robot_geometry(robot)
        self._obstacles: dict[str, Obstacle] = {}
        self._attached: dict[str, Attached] = {}
        self._init_caches()

    def _init_caches(self) -> None:
        self._local = threading.local()
        self._built: SceneGeometry | None = None
        self._payload_robot: Any = None
        self._lock = threading.Lock()

    # ------------------------------------------------------------ contents
    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        """The obstacles, in the order they were added."""
        return tuple(self._obstacles.values())

    @property
    def attached(self) -> tuple[Attached, ...]:
        """The attached objects, in the order they were attached."""
        return tuple(self._attached.values())

    @property
    def robot(self) -> Any:
        """The robot whose dynamics include the attached objects' payload.

        A copy with the payload bodies appended to the tool's joint; the input
        robot itself when nothing with mass is attached.
        """
        if self._payload_robot is None:
            self._payload_robot = self._make_payload_robot()
        return self._payload_robot

    def _make_payload_robot(self) -> Any:
        robot = self.base_robot
        heavy = [a for a in self._attached.values() if a.mass > 0]
        if not heavy:
            return robot
        new = robot.copy()
        frame = new.model.frames[new.tool_frame_id]
        for a in heavy:
            inertia = pin.Inertia(a.mass, np.array(a.com), np.array(a.inertia))
            placement = frame.placement * pin.SE3(a.pose_in_tool)
            new.model.appendBodyToJoint(frame.parentJoint, inertia, placement)
        return new

    def _check_name(self, name: Any) -> str:
        if not isinstance(name, str) or not name:
            raise InvalidArgument(
                f"name must be a non-empty string, got {name!r}", argument="name"
            )
        taken = (
            set(self._obstacles) | set(self._attached) | set(self.geometry.body_names)
        )
        if name in taken:
            raise InvalidScene(
                f"name {name!r} is already used in this scene (obstacles, attached "
                "objects and robot bodies share one name space)",
                argument="name",
            )
        return name

    def add(self, shape: Shape, pose: Any = None, *, name: str) -> None:
        """Add an obstacle ``shape`` at ``pose`` (4x4, world frame; default I).

        Raises:
            InvalidArgument: not a shape, a pose that is not a rigid transform, or
                an empty name.
            InvalidScene: the name is already used.
        """
        shape = check_shape(shape)
        T = np.eye(4) if pose is None else as_transform(pose, "pose")
        name = self._check_name(name)
        coal_geometry(shape)  # a mesh that coal cannot read fails here
        self._obstacles[name] = Obstacle(name, shape, frozen(T))
        self._changed(payload=False)

    def remove(self, name: str) -> None:
        """Remove the obstacle called ``name``.

        Raises:
            InvalidScene: no obstacle of that name (the message lists them).
        """
        if name not in self._obstacles:
            raise InvalidScene(
                f"remove: no obstacle named {name!r}; obstacles: "
                f"{sorted(self._obstacles)}",
                argument="name",
            )
        del self._obstacles[name]
        self._changed(payload=False)

    def attach(
        self,
        shape: Shape,
        pose_in_tool: Any = None,
        *,
        name: str,
        mass: float = 0.0,
        com: Any = (0.0, 0.0, 0.0),
        inertia: Any = None,
        touch_links: Sequence[str] = (),
    ) -> None:
        """Attach ``shape`` to the tool at ``pose_in_tool`` (4x4, tool frame).

        Args:
            shape: the held object's shape.
            pose_in_tool: its pose in the tool frame (default I).
            name: its name (unique in the scene).
            mass: payload mass [kg], >= 0.
            com: (3,) centre of mass in the object's frame [m].
            inertia: (3, 3) symmetric PSD inertia about the COM, object axes
                [kg·m²] (default zeros: a point mass).
            touch_links: robot body names the object may touch (not checked).

        Raises:
            InvalidArgument: bad shape, pose, mass, com, inertia or touch_links.
            InvalidScene: the name is already used.
        """
        shape = check_shape(shape)
        T, mass, c, I = checked_payload(pose_in_tool, mass, com, inertia)
        links = tuple(touch_links)
        unknown = [t for t in links if t not in self.geometry.body_names]
        if unknown:
            raise InvalidArgument(
                f"touch_links: unknown robot bodies {unknown}; bodies: "
                f"{sorted(set(self.geometry.body_names))}",
                argument="touch_links",
            )
        name = self._check_name(name)
        coal_geometry(shape)
        self._attached[name] = Attached(name, shape, T, mass, c, I, links)
        self._changed(payload=True)

    def detach(self, name: str) -> Attached:
        """Detach the object called ``name`` and return it.

        Raises:
            InvalidScene: nothing of that name is attached.
        """
        if name not in self._attached:
            raise InvalidScene(
                f"detach: no attached object named {name!r}; attached: "
                f"{sorted(self._attached)}",
                argument="name",
            )
        out = self._attached.pop(name)
        self._changed(payload=True)
        return out

    def _changed(self, *, payload: bool) -> None:
        with self._lock:
            self._built = None
            if payload:
                self._payload_robot = None

    # -------------------------------------------------------------- workers
    def _state(self) -> tuple[SceneGeometry, Any, Any]:
        built = self._built
        if built is None:
            with self._lock:
                if self._built is None:
                    self._built = SceneGeometry(self)
                built = self._built
        local = self._local
        if getattr(local, "built", None) is not built:
            local.built = built
            local.data = built.model.createData()
            local.gdata = pin.GeometryData(built.gm)
            local.broad = None
        return built, local.data, local.gdata

    def _broad_phase(self) -> Any:
        """This thread's AABB-tree broad phase over the scene's geometry."""
        built, _, gdata = self._state()
        local = self._local
        if local.broad is None:
            local.broad = _BroadPhase(built.model, built.gm, gdata)
        return local.broad

    def _distance_fn(self) -> tuple[SceneGeometry, Any]:
        built, data, gdata = self._state()
        minimum = built.pairs.minimum
        if built.n_pairs == 0:
            return built, lambda q: np.inf

        def distance(q: Array) -> float:
            return minimum(data, gdata, q)[0]

        return built, distance

    def _q(self, q: Any, name: str = "q") -> Array:
        return as_vector(q, self.base_robot.n, name)

    # -------------------------------------------------------------- queries
    def in_collision(self, q: Any) -> bool:
        """Return True when any checked pair is in contact at ``q`` (n,).

        Through coal's AABB-tree broad phase (only the checked pairs whose
        bounding boxes overlap reach the exact test).
        """
        q = self._q(q)
        built, data, gdata = self._state()
        if built.n_pairs == 0:
            return False
        broad = self._broad_phase()
        return bool(pin.computeCollisions(built.model, data, broad, q, True))

    def first_collision(self, Q: Any) -> int:
        """Return the index of the first row of ``Q`` (m, n) in collision, or -1.

        :meth:`in_collision` row by row in the given order, stopping at the
        first contact (one validation for all rows).

        Raises:
            InvalidArgument: Q not an (m, n) array of finite numbers.
        """
        Q = as_array(Q, (None, self.base_robot.n), "Q")
        built, data, _ = self._state()
        if built.n_pairs == 0:
            return -1
        broad, model, test = self._broad_phase(), built.model, pin.computeCollisions
        for k, q in enumerate(Q):
            if test(model, data, broad, q, True):
                return k
        return -1

    def collisions(self, q: Any) -> list[tuple[str, str]]:
        """Return the colliding body pairs at ``q`` by name (each pair once)."""
        q = self._q(q)
        built, data, gdata = self._state()
        if built.n_pairs == 0:
            return []
        pin.computeCollisions(built.model, data, built.gm, gdata, q, False)
        out: list[tuple[str, str]] = []
        for cp, res in zip(
            built.gm.collisionPairs, gdata.collisionResults, strict=True
        ):
            if res.isCollision():
                pair = (built.names[cp.first], built.names[cp.second])
                if pair not in out:
                    out.append(pair)
        return out

    def distance(self, q: Any) -> float:
        """Return the smallest signed distance [m] at ``q`` (n,).

        Negative in penetration; inf when the scene checks no pair.
        """
        q = self._q(q)
        return float(self._distance_fn()[1](q))

    def distance_report(self, q: Any) -> DistanceReport:
        """Return the smallest signed distance at ``q`` with its pair and points."""
        q = self._q(q)
        built, data, gdata = self._state()
        if built.n_pairs == 0:
            return DistanceReport(np.inf, None, None)
        k = built.pairs.minimum(data, gdata, q)[1]
        res, cp = gdata.distanceResults[k], built.gm.collisionPairs[k]
        points = frozen(np.array([res.getNearestPoint1(), res.getNearestPoint2()]))
        pair = (built.names[cp.first], built.names[cp.second])
        return DistanceReport(float(res.min_distance), pair, points)

    def distances(self, q: Any) -> list[DistanceReport]:
        """Return the signed distance of every checked pair at ``q`` (n,).

        One :class:`DistanceReport` per pair (robot–robot, robot–obstacle,
        attached–...), in the scene's pair order; slower than :meth:`distance`.
        """
        q = self._q(q)
        built, data, gdata = self._state()
        if built.n_pairs == 0:
            return []
        pin.computeDistances(built.model, data, built.gm, gdata, q)
        out = []
        for cp, res in zip(built.gm.collisionPairs, gdata.distanceResults, strict=True):
            points = np.array([res.getNearestPoint1(), res.getNearestPoint2()])
            pair = (built.names[cp.first], built.names[cp.second])
            out.append(DistanceReport(float(res.min_distance), pair, frozen(points)))
        return out

    @property
    def joint_radii(self) -> Array:
        """(n,) r_i of the displacement bound [m/rad; 1 for prismatic joints]."""
        zeros = np.zeros(self.base_robot.n)
        return self._state()[0].bounds_for(zeros, zeros)[0].copy()

    def displacement_bound(self, dq: Any, q: Any = None) -> float:
        """Return Σ r_i |Δq_i| [m], a bound on any point's motion along ``dq``.

        No robot or attached point moves farther along the straight joint step
        ``dq`` (n,) (see :mod:`robots.motion_check`). ``q`` (the step's start) is
        needed only for unlimited prismatic joints.
        """
        dq = self._q(dq, "dq")
        q0 = np.zeros_like(dq) if q is None else self._q(q)
        r = self._state()[0].bounds_for(q0, q0 + dq)[0]
        return float(np.abs(dq) @ r)

    def certify_path(
        self, Q: Any, *, margin: float = 0.0, all_pairs: bool = False
    ) -> MotionReport:
        """Certify the piecewise-linear joint path through the rows of ``Q`` (m, n).

        Args:
            Q: (m, n) path vertices, joined by straight joint segments.
            margin: clearance to certify [m] (>= 0): free means every checked
                pair stays at least ``margin`` apart all along the path.
            all_pairs: compute every pair's distance at every sample (the plain
                reference of the lazy evaluation, :mod:`robots.distance`; slower).

        Returns:
            a :class:`~robots.motion_check.MotionReport`: free, or the first
            segment and parameter where the check stopped.

        Raises:
            InvalidArgument: Q not (m, n) finite with m >= 1, or a bad margin.
        """
        Q = as_array(Q, (None, self.base_robot.n), "Q")
        if len(Q) == 0:
            raise InvalidArgument("Q must have at least one row", argument="Q")
        margin = as_scalar(margin, "margin", nonnegative=True)
        built, data, gdata = self._state()
        M = built.bounds_for(Q.min(axis=0), Q.max(axis=0))[1]
        floor, eps = DISTANCE_FLOOR + margin, DISTANCE_MARGIN + margin
        if not all_pairs and len(Q) > 1:
            Q = np.ascontiguousarray(Q)
            return built.pairs.certify_polyline(data, gdata, Q, M, floor, eps)
        make = (
            built.pairs.segment_clearance_all_pairs
            if all_pairs
            else built.pairs.segment_clearance
        )

        def clearance_for(dq: Array) -> Any:
            return make(data, gdata, M @ np.abs(dq), floor, eps)

        return certify_path(clearance_for, np.ascontiguousarray(Q), floor=floor)

    def check_motion(self, q_a: Any, q_b: Any, *, margin: float = 0.0) -> bool:
        """Return True only if the straight joint segment is proved collision-free.

        Certified, not sampled (:mod:`robots.motion_check`): ``q_a → q_b``, (n,)
        each; with ``margin`` [m], proved to keep that clearance.
        """
        q_a = self._q(q_a, "q_a")
        q_b = self._q(q_b, "q_b")
        return self.certify_path(np.stack([q_a, q_b]), margin=margin).free

    def check_path(self, Q: Any, *, margin: float = 0.0) -> bool:
        """Return True only if every segment of the joint path is proved free.

        ``Q`` (m, n): the path's vertices, joined by straight joint segments;
        ``margin`` [m]: the clearance to prove.
        """
        return self.certify_path(Q, margin=margin).free

    def shapes(self, q: Any) -> list[PlacedShape]:
        """Return every piece of geometry placed at ``q`` (n,), for drawing.

        Robot geometry, attached objects and obstacles, with world poses.
        """
        q = self._q(q)
        built, data, gdata = self._state()
        pin.forwardKinematics(built.model, data, q)
        pin.updateGeometryPlacements(built.model, data, built.gm, gdata)
        n_robot = len(self.geometry.body_names)
        objects = built.gm.geometryObjects
        kinds = ["robot"] * n_robot + ["attached"] * len(self._attached)
        kinds += ["obstacle"] * len(self._obstacles)
        own = [shape_of(objects[k]) for k in range(n_robot)]
        own += [a.shape for a in self._attached.values()]
        own += [o.shape for o in self._obstacles.values()]
        return [
            PlacedShape(
                g.name,
                built.names[k],
                kinds[k],
                own[k],
                frozen(gdata.oMg[k].homogeneous),
            )
            for k, g in enumerate(objects)
        ]

    # ------------------------------------------------------------ files, pickle
    @classmethod
    def from_file(cls, path: str | os.PathLike[str], robot: Any = None) -> Scene:
        """Load a scene from YAML (see :mod:`robots.scene_io`)."""
        from .scene_io import load_scene

        return load_scene(path, robot, cls)

    def to_file(self, path: str | os.PathLike[str]) -> str:
        """Write the scene as YAML (see :mod:`robots.scene_io`); returns the path."""
        from .scene_io import save_scene

        return save_scene(self, path)

    def __getstate__(self) -> dict[str, Any]:
        return {
            "robot": self.base_robot,
            "obstacles": list(self._obstacles.values()),
            "attached": list(self._attached.values()),
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.base_robot = state["robot"]
        self.geometry = robot_geometry(self.base_robot)
        self._obstacles = {o.name: o for o in state["obstacles"]}
        self._attached = {a.name: a for a in state["attached"]}
        self._init_caches()

    def __repr__(self) -> str:
        return (
            f"Scene(robot={self.base_robot.name!r}, obstacles="
            f"{list(self._obstacles)}, attached={list(self._attached)})"
        )


__all__ = ["Scene", "Obstacle", "Attached", "DistanceReport", "PlacedShape"]
