"""The robot's drawn parts: DH joint cylinders and link rods, or a URDF's visuals.

* DH robots (``robot.links`` is a table): a cylinder along each joint axis (a box
  for prismatic joints) at the joint's frame, a rod along each link's ``d`` and
  ``a``, a frame triad at the tool, one colour per link. Rods are computed from the
  DH frames, so prismatic joints stretch their ``d`` rod.
* URDF robots: the URDF's own visuals through pinocchio (``pin.buildGeomFromUrdf``
  with ``GeometryType.VISUAL``): meshes (STL, OBJ, DAE) and box/cylinder/sphere
  primitives. Mesh files are embedded only from inside the URDF's folder and the
  given ``package_dirs`` (see :func:`resolve_mesh`); visuals whose mesh is missing
  or outside those folders are dropped with one warning naming them. A URDF
  without any visual gets rods between consecutive joint origins instead.
"""

from __future__ import annotations

import os
import re
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .geometry import (
    BASE_COLOR,
    JOINT_COLOR_MIX,
    PALETTE,
    ROOT,
    RX90,
    Kin,
    Part,
    rgb_int,
    rod_ends,
    rod_matrix,
    shade,
)

if TYPE_CHECKING:
    from ..robot import Robot

Array = NDArray[np.float64]


class PartBuilder:
    """Builds the list of :class:`Part` of one robot (used once by the Viewer).

    Args:
        robot: the robot.
        mc: the meshcat module.
        radius: rod radius [m].
        reach: the robot's reach [m] (sizes the tool triad).
        kin: callable q -> :class:`Kin` (world poses at q).
    """

    def __init__(
        self,
        robot: Robot,
        mc: Any,
        radius: float,
        reach: float,
        kin: Callable[[Array], Kin],
    ) -> None:
        self.robot = robot
        self._mc = mc
        self.radius = radius
        self.reach = reach
        self._kin = kin
        self._parts: list[Part] = []

    def build(self, package_dirs: Sequence[str] | None) -> tuple[list[Part], str]:
        """Return the parts and the geometry source ("dh", "urdf" or "stick")."""
        source = self._build_parts(package_dirs)
        return self._parts, source

    def _build_parts(self, package_dirs: Sequence[str] | None) -> str:
        r = self.robot
        g = self._mc.geometry
        rad = self.radius
        base = g.Mesh(
            g.Cylinder(rad, radius=3.0 * rad), g.MeshLambertMaterial(color=BASE_COLOR)
        )
        below = np.eye(4)
        below[2, 3] = -0.5 * rad
        self._parts.append(
            Part(f"{ROOT}/robot/base", base, lambda k: k.frames[0] @ below @ RX90)
        )
        source = "dh"
        if r.links is None:
            if self._urdf_parts(package_dirs):
                source = "urdf"
            else:
                self._stick_parts("stick")
                source = "stick"
        else:
            self._stick_parts(r.convention)
        # tool: a rod from the flange to the tool point, and a triad
        n = r.n
        self._add_rod(
            f"{ROOT}/robot/tool_rod",
            lambda k: (k.frames[n, :3, 3], k.tool[:3, 3]),
            BASE_COLOR,
        )
        self._parts.append(
            Part(
                f"{ROOT}/robot/tool_frame", g.triad(0.12 * self.reach), lambda k: k.tool
            )
        )
        return source

    def _add_rod(self, path: str, ends: Any, color: int) -> None:
        """Add a rod part unless it has zero length in every sampled configuration."""
        r = self.robot
        rng = np.random.default_rng(1)
        samples = [r.default_q, np.zeros(r.n), *(r.random_q(rng) for _ in range(3))]
        lengths = []
        for q in samples:
            p0, p1 = ends(self._kin(np.asarray(q, dtype=float)))
            lengths.append(float(np.linalg.norm(p1 - p0)))
        if max(lengths) < 1e-9:
            return
        g = self._mc.geometry
        obj = g.Mesh(
            g.Cylinder(1.0, radius=self.radius), g.MeshLambertMaterial(color=color)
        )
        self._parts.append(Part(path, obj, lambda k: rod_matrix(*ends(k))))

    def _stick_parts(self, kind: str) -> None:
        """Joint cylinders and link rods from the chain's frames.

        ``kind`` is ``"standard"`` (joint i on z of frame i-1; rods along d then a),
        ``"modified"`` (joint i on z of frame i; rods along a then d) or
        ``"stick"`` (URDF without visuals: joint i at joint frame i along its
        axis, one rod between consecutive joint origins).
        """
        r = self.robot
        g = self._mc.geometry
        rad = self.radius
        for i in range(1, r.n + 1):
            color = PALETTE[(i - 1) % len(PALETTE)]
            joint_color = shade(color, JOINT_COLOR_MIX)
            at = i - 1 if kind == "standard" else i
            axis_local = RX90 if kind != "stick" else self._urdf_axis_rotation(i)
            if r.joint_types[i - 1] == "prismatic":
                geom = g.Box([2.6 * rad, 4.0 * rad, 2.6 * rad])
            else:
                geom = g.Cylinder(4.0 * rad, radius=1.5 * rad)
            obj = g.Mesh(geom, g.MeshLambertMaterial(color=joint_color))
            self._parts.append(
                Part(
                    f"{ROOT}/robot/joint{i}",
                    obj,
                    lambda k, at=at, A=axis_local: k.frames[at] @ A,
                    label=f"joint {i}",
                )
            )
            if kind == "standard":
                self._add_rod(f"{ROOT}/robot/link{i}_d", rod_ends(i, 2, True), color)
                self._add_rod(f"{ROOT}/robot/link{i}_a", rod_ends(i, 2, False), color)
            elif kind == "modified":
                self._add_rod(f"{ROOT}/robot/link{i}_a", rod_ends(i, 0, True), color)
                self._add_rod(f"{ROOT}/robot/link{i}_d", rod_ends(i, 0, False), color)
            else:
                self._add_rod(
                    f"{ROOT}/robot/link{i}",
                    lambda k, i=i: (k.frames[i - 1, :3, 3], k.frames[i, :3, 3]),
                    color,
                )

    def _urdf_axis_rotation(self, i: int) -> Array:
        """Rotation (4x4) taking meshcat's +y onto joint i's axis in its frame."""
        jm = self.robot.model.joints[i]
        short = jm.shortname()
        if short.endswith("X"):
            axis = np.array([1.0, 0.0, 0.0])
        elif short.endswith("Y"):
            axis = np.array([0.0, 1.0, 0.0])
        elif short.endswith("Z"):
            axis = np.array([0.0, 0.0, 1.0])
        else:
            axis = np.asarray(getattr(jm, "axis", (0.0, 0.0, 1.0)), dtype=float)
        M = rod_matrix(-0.5 * axis, 0.5 * axis)
        M[:3, 3] = 0.0
        return M

    def _urdf_parts(self, package_dirs: Sequence[str] | None) -> bool:
        """Add the URDF's visuals; return False when there are none to draw."""
        r = self.robot
        path = r.urdf_path
        if path is None or not os.path.isfile(path):
            return False
        import pinocchio as pin

        dirs = [] if package_dirs is None else [str(d) for d in package_dirs]
        dirs += [str(d) for d in getattr(r, "package_dirs", None) or []]
        xml = _urdf_with_resolvable_meshes(path, dirs)
        if xml is None:
            return False
        try:
            gm = pin.buildGeomFromUrdfString(r.model, xml, pin.GeometryType.VISUAL)
        except (RuntimeError, ValueError) as err:
            warnings.warn(
                f"robots.viz: pinocchio could not read the visuals of {path!r} "
                f"({err}); "
                "drawing stick geometry instead",
                stacklevel=3,
            )
            return False
        g = self._mc.geometry
        added = 0
        default_color = np.array([0.9, 0.9, 0.9, 1.0])
        for k, go in enumerate(gm.geometryObjects):
            obj, local = self._visual_object(go, g)
            if obj is None:
                continue
            rgba = np.asarray(go.meshColor, dtype=float)
            if np.allclose(rgba, default_color):
                color = PALETTE[max(int(go.parentJoint) - 1, 0) % len(PALETTE)]
            else:
                color = rgb_int(rgba)
            obj.material = g.MeshLambertMaterial(
                color=color, opacity=float(rgba[3]), transparent=bool(rgba[3] < 1.0)
            )
            placement = go.placement.homogeneous @ local
            j = int(go.parentJoint)
            if j == 0:
                place = lambda kin, P=placement: kin.frames[0] @ P  # noqa: E731
            else:
                place = lambda kin, j=j, P=placement: kin.joints[j - 1] @ P  # noqa: E731
            safe = re.sub(r"[^A-Za-z0-9_.\-]", "_", go.name) or "visual"
            self._parts.append(Part(f"{ROOT}/robot/visuals/{k:03d}_{safe}", obj, place))
            added += 1
        return added > 0

    @staticmethod
    def _visual_object(go: Any, g: Any) -> tuple[Any, Array]:
        """Return (meshcat Mesh, local 4x4 incl. scale) of a pinocchio visual."""
        geom = go.geometry
        kind = type(geom).__name__
        local = np.eye(4)
        mesh_path = str(go.meshPath or "")
        ext = os.path.splitext(mesh_path)[1].lower()
        if mesh_path and os.path.isfile(mesh_path) and ext in (".stl", ".obj", ".dae"):
            if ext == ".stl":
                mg = g.StlMeshGeometry.from_file(mesh_path)
            elif ext == ".obj":
                mg = g.ObjMeshGeometry.from_file(mesh_path)
            else:
                mg = g.DaeMeshGeometry.from_file(mesh_path)
            local[:3, :3] = np.diag(np.asarray(go.meshScale, dtype=float))
            return g.Mesh(mg), local
        if kind == "Box":
            return g.Mesh(
                g.Box(list(2.0 * np.asarray(geom.halfSide, dtype=float)))
            ), local
        if kind == "Sphere":
            return g.Mesh(g.Sphere(float(geom.radius))), local
        if kind in ("Cylinder", "Capsule"):
            height = 2.0 * float(geom.halfLength)
            return g.Mesh(g.Cylinder(height, radius=float(geom.radius))), RX90.copy()
        if mesh_path:
            warnings.warn(
                f"robots.viz: cannot draw mesh {mesh_path!r} "
                "(need .stl, .obj or .dae); "
                "skipped",
                stacklevel=4,
            )
        return None, local


def _inside(path: str, roots: Sequence[str]) -> bool:
    real = os.path.realpath(path)
    for root in roots:
        r = os.path.realpath(root)
        if real == r or real.startswith(r.rstrip(os.sep) + os.sep):
            return True
    return False


def resolve_mesh(
    uri: str, urdf_dir: str, dirs: Sequence[str]
) -> tuple[str | None, str]:
    """Resolve a URDF mesh URI to a file that may be embedded.

    Only files inside the URDF's folder or one of ``dirs`` (the package
    directories) are embedded, after resolving symbolic links and ``..``; a
    ``package://NAME/...`` URI also resolves in the URDF folder's parent when
    that folder is the package NAME itself (the ROS layout ``NAME/urdf/x.urdf``
    with ``NAME/meshes/``). Absolute paths and ``file://`` URIs are accepted
    only inside those folders too.

    Args:
        uri: the ``filename`` of a URDF ``<mesh>``.
        urdf_dir: the URDF file's folder.
        dirs: package directories.

    Returns:
        ``(path, "")`` for an existing file inside the allowed folders, else
        ``(None, reason)`` with reason ``"not found"`` or ``"outside the URDF's
        folder and package_dirs"``.
    """
    roots = [urdf_dir, *dirs]
    if uri.startswith("file://"):
        uri = uri[len("file://") :]
    if uri.startswith("package://"):
        rest = uri[len("package://") :]
        pkg, _, sub = rest.partition("/")
        candidates = []
        for d in dirs:
            candidates += [os.path.join(d, rest), os.path.join(d, sub)]
        parent = os.path.dirname(urdf_dir)
        if sub and os.path.basename(parent) == pkg:
            candidates.append(os.path.join(parent, sub))
            roots.append(parent)
    elif os.path.isabs(uri):
        candidates = [uri]
    else:
        candidates = [os.path.join(urdf_dir, uri)]
    existing = [c for c in candidates if os.path.isfile(c)]
    for c in existing:
        if _inside(c, roots):
            return os.path.realpath(c), ""
    if existing:
        return None, "outside the URDF's folder and package_dirs"
    return None, "not found"


def _urdf_with_resolvable_meshes(path: str, dirs: Sequence[str]) -> str | None:
    """Return the URDF text with mesh URIs made absolute and other visuals dropped.

    Pinocchio aborts the whole geometry model on one missing mesh, so visuals
    whose mesh cannot be found, or lies outside the allowed folders (see
    :func:`resolve_mesh`), are removed, with one warning naming them. Returns
    None when the URDF has no visual left.
    """
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return None
    urdf_dir = os.path.dirname(os.path.abspath(path))
    kept = 0
    skipped: list[str] = []
    for link in root.iter("link"):
        for vis in list(link.findall("visual")):
            mesh = vis.find("geometry/mesh")
            if mesh is not None:
                uri = mesh.get("filename", "")
                found, reason = resolve_mesh(uri, urdf_dir, dirs)
                if found is None:
                    skipped.append(f"{uri!r} of link {link.get('name')!r} ({reason})")
                    link.remove(vis)
                    continue
                mesh.set("filename", found)
            kept += 1
    if skipped:
        warnings.warn(
            "robots.viz: these visuals are not drawn (meshes are embedded only "
            f"from {[urdf_dir, *dirs]}): " + "; ".join(skipped),
            stacklevel=4,
        )
    if kept == 0:
        return None
    return ET.tostring(root, encoding="unicode")
