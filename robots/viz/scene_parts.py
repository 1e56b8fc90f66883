"""Drawn parts of a :class:`robots.Scene`: obstacles, held objects, collision geometry.

Obstacles are static (their pose in the world frame), attached objects move with
the tool (``T_world_tool @ pose_in_tool``), and the robot's collision geometry
(DH link capsules or a URDF's ``<collision>`` shapes) follows its body, placed
from :meth:`robots.Scene.shapes`. Shapes are drawn as meshcat primitives:
boxes, spheres, cylinders (meshcat's run along y, so they are turned onto z),
capsules as a cylinder with two end spheres, meshes from their file.

:class:`ScenePart` remembers which scene body a part belongs to, so that
:meth:`robots.viz.Viewer.show` can colour the bodies in collision red.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidArgument
from .geometry import ROOT, RX90, Kin, Part

Array = NDArray[np.float64]

#: 0xRRGGBB colours of the scene's kinds of geometry, and of a body in collision.
OBSTACLE_COLOR = 0x8C7B6B
ATTACHED_COLOR = 0x2E8B57
COLLISION_COLOR = 0x4A90D9
IN_COLLISION_COLOR = 0xFF0000


@dataclass
class ScenePart(Part):
    """A drawn piece of scene geometry, with the scene body it belongs to."""

    body: str = ""
    kind: str = "obstacle"  # "obstacle", "attached" or "robot"
    color: int = OBSTACLE_COLOR


def _shift_z(z: float) -> Array:
    M = np.eye(4)
    M[2, 3] = z
    return M


def shape_objects(shape: Any, g: Any) -> list[tuple[Any, Array]]:
    """Return ``[(meshcat geometry, local 4x4)]`` drawing one shape in its frame."""
    kind = type(shape).__name__
    if kind == "Box":
        return [(g.Box(list(shape.size)), np.eye(4))]
    if kind == "Sphere":
        return [(g.Sphere(shape.radius), np.eye(4))]
    if kind == "Cylinder":
        return [(g.Cylinder(shape.length, radius=shape.radius), RX90.copy())]
    if kind == "Capsule":
        half = 0.5 * shape.length
        out = [
            (g.Sphere(shape.radius), _shift_z(half)),
            (g.Sphere(shape.radius), _shift_z(-half)),
        ]
        if shape.length > 0:
            out.append((g.Cylinder(shape.length, radius=shape.radius), RX90.copy()))
        return out
    ext = os.path.splitext(shape.path)[1].lower()
    loaders = {
        ".stl": g.StlMeshGeometry,
        ".obj": g.ObjMeshGeometry,
        ".dae": g.DaeMeshGeometry,
    }
    if ext not in loaders:
        return []
    local = np.eye(4)
    local[:3, :3] = np.diag(np.broadcast_to(np.asarray(shape.scale, float), 3))
    return [(loaders[ext].from_file(shape.path), local)]


def build_scene_parts(scene: Any, mc: Any, *, collision: bool) -> list[ScenePart]:
    """Return the parts drawing ``scene`` (robot collision shapes only if asked).

    Robot collision shapes are always built (they turn red when in collision);
    without ``collision`` they are hidden until then.
    """
    g = mc.geometry
    placed = scene.shapes(scene.robot.default_q)
    robot_index = {id(p): k for k, p in enumerate(placed) if p.kind == "robot"}
    attached = {a.name: a for a in scene.attached}
    cache: dict[str, Any] = {"q": None, "shapes": None}

    def robot_pose(k: int) -> Any:
        def place(kin: Kin) -> Array:
            if cache["q"] is None or not np.array_equal(cache["q"], kin.q):
                cache["q"], cache["shapes"] = kin.q.copy(), scene.shapes(kin.q)
            return cache["shapes"][k].pose

        return place

    parts: list[ScenePart] = []
    for k, p in enumerate(placed):
        if p.kind == "obstacle":
            color = OBSTACLE_COLOR
            base = lambda kin, P=p.pose: P  # noqa: E731
        elif p.kind == "attached":
            color = ATTACHED_COLOR
            base = lambda kin, P=attached[p.body].pose_in_tool: kin.tool @ P  # noqa: E731
        else:
            color = COLLISION_COLOR
            base = robot_pose(robot_index[id(p)])
        opacity = 0.45 if p.kind == "robot" else 1.0
        for m, (geom, local) in enumerate(shape_objects(p.shape, g)):
            material = g.MeshLambertMaterial(
                color=color, opacity=opacity, transparent=opacity < 1.0
            )
            safe = "".join(c if c.isalnum() or c in "_.-" else "_" for c in p.name)
            parts.append(
                ScenePart(
                    f"{ROOT}/scene/{p.kind}/{k:03d}_{safe}/{m}",
                    g.Mesh(geom, material),
                    lambda kin, base=base, L=local: base(kin) @ L,
                    label=p.name,
                    body=p.body,
                    kind=p.kind,
                    color=color,
                )
            )
    return parts


def check_scene(scene: Any, n: int) -> Any:
    """Return ``scene`` (None or a Scene of an n-joint robot) or raise."""
    if scene is None:
        return None
    from ..scene import Scene

    if not isinstance(scene, Scene):
        raise InvalidArgument(
            f"scene must be a robots.Scene, got {type(scene).__name__}",
            argument="scene",
        )
    if scene.robot.n != n:
        raise InvalidArgument(
            f"scene must be a Scene of a robot with {n} joints, "
            f"got one with {scene.robot.n}",
            argument="scene",
        )
    return scene


__all__ = ["ScenePart", "build_scene_parts", "check_scene", "shape_objects"]
