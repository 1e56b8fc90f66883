"""Objects a task holds between its grasp and release events.

A :class:`HeldObject` is what :meth:`planner.Task.grasp` attaches to the tool of
the task's scene (:meth:`robots.Scene.attach`): a collision shape at a pose in
the tool frame and, optionally, its rigid-body inertia (a payload).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.shapes import Shape, check_shape
from robots.validation import as_array, as_scalar, as_transform, as_vector

Array = NDArray[np.float64]


@dataclass(frozen=True)
class HeldObject:
    """A grasped object: shape, pose in the tool frame and inertia.

    Build it with :func:`held_object` (which checks every field).

    Attributes:
        shape: collision shape (``robots.Box``, ``Sphere``, ...).
        pose_in_tool: 4x4 pose of the object's frame in the tool frame.
        mass: payload mass [kg] (0: collision only).
        com: (3,) centre of mass in the object's frame [m].
        inertia: (3, 3) inertia about the COM, object axes [kg·m²].
        name: its name in the scene (unique there).
        touch_links: robot bodies it may touch (not checked against it).
    """

    shape: Shape
    pose_in_tool: Array
    mass: float = 0.0
    com: Array = field(default_factory=lambda: np.zeros(3))
    inertia: Array = field(default_factory=lambda: np.zeros((3, 3)))
    name: str = "object"
    touch_links: tuple[str, ...] = ()

    def attach_to(self, scene: Any) -> None:
        """Attach this object to ``scene``'s tool (:meth:`robots.Scene.attach`)."""
        scene.attach(
            self.shape,
            self.pose_in_tool,
            name=self.name,
            mass=self.mass,
            com=self.com,
            inertia=self.inertia,
            touch_links=self.touch_links,
        )


def held_object(
    shape: Any,
    pose_in_tool: Any = None,
    *,
    mass: Any = 0.0,
    com: Any = (0.0, 0.0, 0.0),
    inertia: Any = None,
    name: str = "object",
    touch_links: Any = (),
    prefix: str = "",
) -> HeldObject:
    """Return a checked :class:`HeldObject`.

    Args:
        shape: its collision shape.
        pose_in_tool: 4x4 pose in the tool frame (default I).
        mass: mass [kg], >= 0.
        com: (3,) centre of mass in the object's frame [m].
        inertia: (3, 3) symmetric inertia about the COM [kg·m²] (default 0).
        name: its scene name (a non-empty string).
        touch_links: robot body names it may touch.
        prefix: prefix of the argument names in error messages (e.g. ``"obj_"``).

    Raises:
        InvalidArgument: a field of the wrong form (named with ``prefix``).
    """
    s = check_shape(shape, prefix.rstrip("_") or "shape")
    T = np.eye(4)
    if pose_in_tool is not None:
        T = as_transform(pose_in_tool, f"{prefix}pose_in_tool")
    m = as_scalar(mass, f"{prefix}mass", nonnegative=True)
    c = as_vector(com, 3, f"{prefix}com")
    inertia_name = f"{prefix}inertia"
    I = np.zeros((3, 3)) if inertia is None else as_array(inertia, (3, 3), inertia_name)
    if not np.allclose(I, I.T, atol=1e-12) or np.linalg.eigvalsh(I).min() < -1e-12:
        raise InvalidArgument(
            f"{inertia_name} must be a symmetric positive semi-definite 3x3 matrix "
            "[kg·m²] about the centre of mass",
            argument=inertia_name,
        )
    if not isinstance(name, str) or not name:
        raise InvalidArgument(
            f"{prefix}name must be a non-empty string, got {name!r}",
            argument=f"{prefix}name",
        )
    links = tuple(str(t) for t in touch_links)
    return HeldObject(s, T, m, c, I, name, links)


def check_held(obj: Any, name: str) -> HeldObject:
    """Return ``obj`` if it is a :class:`HeldObject`, else raise naming ``name``."""
    if not isinstance(obj, HeldObject):
        raise InvalidArgument(
            f"{name} must be a planner.task_objects.HeldObject (see held_object), "
            f"got {type(obj).__name__}",
            argument=name,
        )
    return obj
