"""The :class:`Viewer`: a meshcat scene of one robot, recorded offline or live."""

from __future__ import annotations

import logging
import os
import weakref
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidArgument
from ..validation import (
    as_array,
    as_count,
    as_output_path,
    as_scalar,
    as_transform,
    as_vector,
)
from .animation import (
    animation_clips,
    frame_times,
    held_interval,
    sample_positions,
)
from .geometry import (
    ROOT,
    Kin,
    Part,
    SceneRecord,
    check_color,
    check_name,
    sigma_colors,
)
from .html import _meshcat, scene_html
from .parts import PartBuilder
from .scene_parts import IN_COLLISION_COLOR, ScenePart, build_scene_parts, check_scene
from .server import _Server

if TYPE_CHECKING:
    from ..robot import Robot

Array = NDArray[np.float64]

_log = logging.getLogger("robots.viz")


class Viewer:
    """A meshcat scene of one robot: poses, animations, paths and targets.

    Without ``serve`` the scene is recorded offline (nothing listens on any
    port) and written by :meth:`save_html`. With ``serve=True`` a meshcat server
    is started in a subprocess, bound to 127.0.0.1 only (both its web and ZeroMQ
    sockets), its URL is printed to stdout and every command is sent to it as
    well; stop it with :meth:`close` or use the viewer as a context manager.

    Example:
        >>> v = Viewer(robots.models.ur5())            # doctest: +SKIP
        >>> v.play(traj, fps=30); v.save_html("ur5.html")  # doctest: +SKIP

    Args:
        robot: the robot to draw (a :class:`robots.Robot`).
        serve: start a live meshcat server on 127.0.0.1 and print its URL.
        package_dirs: directories to resolve ``package://`` mesh URIs of a URDF
            robot (meshes are embedded only from these and the URDF's folder).
        radius: rod radius [m] for DH/stick geometry (default from the robot's
            size: 2.5 % of its reach, within [0.008, 0.05]).
        title: the HTML page title (default the robot's name).
        scene: a :class:`robots.Scene` of this robot: its obstacles and attached
            objects are drawn, and :meth:`show` colours the bodies in collision
            red (the robot's collision shape of that body appears, red).
        collision: also draw the robot's collision geometry (semi-transparent)
            when it is not in collision (needs ``scene``).

    The scene is drawn as it is when the viewer is made (obstacles added later
    are not drawn).

    Raises:
        InvalidArgument: ``robot`` is not a Robot, bad radius, ``scene`` not a
            Scene of a robot with the same joints.
        ViewerServerError: ``serve=True`` and the server did not start.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        serve: bool = False,
        package_dirs: Sequence[str] | None = None,
        radius: float | None = None,
        title: str | None = None,
        scene: Any = None,
        collision: bool = False,
    ) -> None:
        from ..robot import Robot

        if not isinstance(robot, Robot):
            raise InvalidArgument(
                f"robot must be a robots.Robot, got {type(robot).__name__}",
                argument="robot",
            )
        self._mc = _meshcat()
        self.robot = robot
        self.n = robot.n
        self.title = title if title is not None else (robot.name or "armtrack")
        self._scene = SceneRecord()
        self._server: _Server | None = None
        self._finalizer: weakref.finalize | None = None
        self.q: Array = np.array(robot.default_q, dtype=float)
        self.reach = self._reach()
        if radius is None:
            self.radius = float(np.clip(0.025 * self.reach, 0.008, 0.05))
        else:
            self.radius = as_scalar(radius, "radius", positive=True)
        self._parts: list[Part]
        self._parts, self.geometry_source = PartBuilder(
            robot, self._mc, self.radius, self.reach, self._kin
        ).build(package_dirs)
        self.scene = check_scene(scene, self.n)
        self.collision = bool(collision)
        self._scene_parts: list[ScenePart] = []
        if self.scene is not None:
            self._scene_parts = build_scene_parts(
                self.scene, self._mc, collision=self.collision
            )
            self._parts = [*self._parts, *self._scene_parts]
        self._red: set[str] = set()
        if serve:
            self._server = _Server.start()
            self._finalizer = weakref.finalize(self, self._server.stop)
            msg = f"armtrack viewer (meshcat) at {self._server.web_url}"
            _log.info(msg)
            print(msg, flush=True)
        for part in self._parts:
            self._emit(self._set_object(part.path, part.obj))
        for sp in self._scene_parts:
            if sp.kind == "robot" and not self.collision:
                self._set_visible(sp.path, False)
        self._set_camera()
        self.show(self.q)

    # ----------------------------------------------------------- properties
    @property
    def url(self) -> str | None:
        """The live viewer's URL (http://127.0.0.1:PORT/static/) or None offline."""
        return None if self._server is None else self._server.web_url

    @property
    def zmq_url(self) -> str | None:
        """The live server's ZeroMQ URL (tcp://127.0.0.1:PORT) or None offline."""
        return None if self._server is None else self._server.zmq_url

    @property
    def server_pid(self) -> int | None:
        """Process id of the live server, or None offline."""
        return None if self._server is None else self._server.proc.pid

    @property
    def part_paths(self) -> list[str]:
        """Scene paths of the robot's parts (one meshcat object each)."""
        return [p.path for p in self._parts]

    # -------------------------------------------------------------- public
    def show(self, q: Any) -> None:
        """Pose the robot at configuration ``q``.

        Args:
            q: (n,) joint vector [rad or m].

        Raises:
            InvalidArgument: wrong length, non-numeric, NaN or inf.
        """
        q = np.array(as_vector(q, self.n, "q"), dtype=float)
        kin = self._kin(q)
        for part in self._parts:
            self._emit(self._set_transform(part.path, part.place(kin)))
        self.q = q
        if self.scene is not None:
            self._colour_collisions(q)

    @property
    def in_collision(self) -> list[str]:
        """Scene bodies drawn red (in collision) at the last :meth:`show`, sorted."""
        return sorted(self._red)

    def play(
        self,
        traj: Any,
        fps: float = 30.0,
        *,
        repetitions: int = 1,
        autoplay: bool = True,
    ) -> int:
        """Animate the robot along a trajectory (a meshcat animation).

        The animation is part of the scene, so it plays in the HTML written by
        :meth:`save_html` without a server. Frames are sampled at ``fps`` from
        t = 0 to ``traj.duration`` (the end time always included); the robot is
        left posed at the start until the animation runs. With a scene whose
        objects are attached and a ``traj`` with a ``"grasp"`` event (as
        :func:`planner.pick_and_place` marks), the held objects move with the
        tool from the grasp to the ``"release"`` event and rest where the tool
        was at those events outside them; without one they follow the tool
        throughout.

        Args:
            traj: anything with ``duration`` [s] and ``sample(t) -> (q, qd, qdd)``
                (t scalar or (m,) array), e.g. a ``planner.Trajectory``.
            fps: frames per second of the animation (> 0).
            repetitions: how many times the animation plays (>= 1).
            autoplay: start playing when the page loads.

        Returns:
            The number of animation frames.

        Raises:
            InvalidArgument: ``traj`` lacks duration/sample, has a negative or
                non-finite duration, samples of the wrong shape or NaN; bad fps
                or repetitions.
        """
        fps = as_scalar(fps, "fps", positive=True)
        duration, times = frame_times(traj, fps)
        repetitions = as_count(repetitions, "repetitions")
        Q = sample_positions(traj, times, self.n)
        mc = self._mc
        frames = [self._kin(q) for q in Q]
        held = [p for p in self._scene_parts if p.kind == "attached"]
        hold = held_interval(traj, duration) if held else None
        clips, rest = animation_clips(
            mc, self._parts, (held, hold), times, frames, fps,
            lambda t: self._kin(sample_positions(traj, np.array([t]), self.n)[0]),
        )  # fmt: skip
        clips = {self._path(path): clip for path, clip in clips.items()}
        anim = mc.animation.Animation(clips=clips, default_framerate=fps)
        self.show(Q[0])
        for p in held if rest is not None else ():
            self._emit(self._set_transform(p.path, p.place(rest)))
        self._emit(
            mc.commands.SetAnimation(
                anim, play=bool(autoplay), repetitions=int(repetitions)
            ).lower()
        )
        return len(times)

    def draw_path(
        self,
        points: Any,
        values: Any = None,
        *,
        threshold: float | None = None,
        upper: float | None = None,
        name: str = "path",
        color: int = 0x222222,
        point_size: float | None = None,
    ) -> Array:
        """Draw a polyline (e.g. the tool path), optionally coloured by a value.

        With ``values`` (e.g. σ_min at each point) the vertices are coloured by
        :func:`sigma_colors`: red at or below ``threshold`` (near singular),
        green at or above ``upper`` (far from singular). Vertices are also drawn
        as points so that colours stay visible (WebGL lines are 1 px wide).

        Args:
            points: (m, 3) positions in the world frame [m], m >= 2.
            values: optional (m,) finite values, one per point.
            threshold: value drawn pure red (default: the smallest value).
            upper: value drawn pure green (see :func:`sigma_colors`).
            name: scene name of the path (letters, digits, ``_.-``); drawing the
                same name again replaces it.
            color: 0xRRGGBB colour when ``values`` is None.
            point_size: vertex point size [m] (default 1.5 rod radii).

        Returns:
            (m, 3) RGB vertex colours in [0, 1].

        Raises:
            InvalidArgument: points not (m, 3) with m >= 2, NaN/inf, values not
                of length m, or a bad name.
        """
        P = as_array(points, (None, 3), "points")
        if P.shape[0] < 2:
            raise InvalidArgument(
                f"points must be an array of shape (m, 3) with m >= 2, got {P.shape}",
                argument="points",
            )
        name = check_name(name)
        color = check_color(color)
        if values is None:
            c = ((color >> 16) & 255, (color >> 8) & 255, color & 255)
            rgb = np.tile(np.array(c, dtype=float) / 255.0, (P.shape[0], 1))
        else:
            v = as_array(values, (None,), "values")
            if v.shape[0] != P.shape[0]:
                raise InvalidArgument(
                    f"values must be a vector of length {P.shape[0]} (one per point), "
                    f"got length {v.shape[0]}",
                    argument="values",
                )
            rgb = sigma_colors(v, threshold, upper=upper)
        g = self._mc.geometry
        geom = g.PointsGeometry(
            position=P.T.astype(np.float32), color=rgb.T.astype(np.float32)
        )
        size = self.radius * 1.5 if point_size is None else point_size
        size = as_scalar(size, "point_size", positive=True)
        base = f"{ROOT}/paths/{name}"
        line = g.Line(geom, g.LineBasicMaterial(vertexColors=True))
        pts = g.Points(geom, g.PointsMaterial(size=size))
        self._emit(self._set_object(f"{base}/line", line))
        self._emit(self._set_object(f"{base}/points", pts))
        return rgb

    def add_target(
        self,
        T: Any,
        name: str = "target",
        *,
        scale: float | None = None,
        color: int = 0xFFD700,
    ) -> None:
        """Mark a pose (e.g. a pick or place frame) with a triad and a sphere.

        Args:
            T: 4x4 rigid transform, the target pose in the world frame.
            name: scene name (letters, digits, ``_.-``); same name replaces.
            scale: triad length [m] (default 12 % of the robot's reach).
            color: 0xRRGGBB colour of the sphere at the origin.

        Raises:
            InvalidArgument: T not a 4x4 rigid transform, bad name or scale.
        """
        M = as_transform(T, "T")
        name = check_name(name)
        length = 0.12 * self.reach if scale is None else scale
        length = as_scalar(length, "scale", positive=True)
        g = self._mc.geometry
        base = f"{ROOT}/targets/{name}"
        self._emit(self._set_object(f"{base}/triad", g.triad(length)))
        self._emit(
            self._set_object(
                f"{base}/sphere",
                g.Mesh(g.Sphere(0.15 * length), g.MeshLambertMaterial(color=color)),
            )
        )
        self._emit(self._set_transform(base, M))

    def html(self) -> str:
        """Return the scene as a self-contained HTML page (see :func:`scene_html`)."""
        return scene_html(self.commands(), title=self.title)

    def save_html(self, path: str | os.PathLike[str]) -> str:
        """Write the scene (and animation, if any) as one self-contained HTML file.

        The file embeds meshcat's viewer and the scene; it opens by double-click
        in a browser, without a server or network.

        Args:
            path: file to write; its directory must exist.

        Returns:
            The path written (as a string).

        Raises:
            InvalidArgument: path is not a path, is a directory, its directory
                does not exist, or the file cannot be written (no space, a NUL
                in the name, a name too long, no permission).
        """
        text_path = as_output_path(path, "path")
        html = self.html()
        try:
            with open(text_path, "w", encoding="utf-8") as fh:
                fh.write(html)
        except (OSError, ValueError) as err:
            raise InvalidArgument(
                f"path: cannot write {text_path!r} ({err})", argument="path"
            ) from err
        return text_path

    def commands(self) -> list[dict[str, Any]]:
        """Return the scene as lowered meshcat commands, in replay order."""
        s = self._scene
        out = list(s.objects.values()) + list(s.properties.values())
        out += list(s.transforms.values())
        if s.animation is not None:
            out.append(s.animation)
        return out

    def close(self) -> None:
        """Stop the live server (if any); the viewer goes on offline. Idempotent.

        After ``close`` the scene is still recorded (``show``, ``play``,
        ``save_html`` work) and ``url`` is None.
        """
        if self._finalizer is not None:
            self._finalizer()
            self._finalizer = None
        self._server = None

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        where = self.url or "offline"
        return f"Viewer(robot={self.robot.name!r}, parts={len(self._parts)}, {where})"

    # ------------------------------------------------------------ internals
    def _set_visible(self, path: str, visible: bool) -> None:
        prop = self._mc.commands.SetProperty("visible", bool(visible), self._path(path))
        self._emit(dict(prop.lower()))

    def _colour_collisions(self, q: Array) -> None:
        """Colour red the scene parts of the bodies in collision at ``q``."""
        red = {name for pair in self.scene.collisions(q) for name in pair}
        for sp in self._scene_parts:
            now, before = sp.body in red, sp.body in self._red
            if now == before:
                continue
            color = IN_COLLISION_COLOR if now else sp.color
            rgb = [((color >> s) & 255) / 255.0 for s in (16, 8, 0)]
            prop = self._mc.commands.SetProperty(
                "color", [*rgb, 1.0], self._path(sp.path)
            )
            self._emit(dict(prop.lower()))
            if sp.kind == "robot" and not self.collision:
                self._set_visible(sp.path, now)
        self._red = red

    @staticmethod
    def _path(text: str) -> Any:
        from meshcat.path import Path

        return Path(tuple(e for e in text.split("/") if e))

    def _set_object(self, path: str, obj: Any) -> dict[str, Any]:
        return dict(self._mc.commands.SetObject(obj, path=self._path(path)).lower())

    def _set_transform(self, path: str, M: Array) -> dict[str, Any]:
        return dict(
            self._mc.commands.SetTransform(np.asarray(M), self._path(path)).lower()
        )

    def _emit(self, cmd: dict[str, Any]) -> None:
        s = self._scene
        kind = cmd["type"]
        if kind == "set_object":
            s.objects[cmd["path"]] = cmd
        elif kind == "set_transform":
            s.transforms[cmd["path"]] = cmd
        elif kind == "set_property":
            s.properties[(cmd["path"], cmd["property"])] = cmd
        elif kind == "set_animation":
            s.animation = cmd
        if self._server is not None:
            self._server.send(cmd)

    def _kin(self, q: Array) -> Kin:
        r = self.robot
        frames = np.empty((r.n + 1, 4, 4))
        frames[0] = r.base
        frames[1:] = r.fk_all(q)
        tool = r.fk(q)
        joints = np.array(
            [r.data.oMi[j].homogeneous for j in range(1, r.model.njoints)]
        )
        return Kin(frames=frames, tool=tool, joints=joints, q=q)

    def _reach(self) -> float:
        r = self.robot
        rng = np.random.default_rng(0)
        best = 0.0
        for q in [r.default_q, np.zeros(r.n), *(r.random_q(rng) for _ in range(3))]:
            kin = self._kin(np.asarray(q, dtype=float))
            pts = np.vstack([kin.frames[:, :3, 3], kin.tool[None, :3, 3]])
            steps = np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()
            best = max(best, float(steps))
        return best if best > 1e-6 else 1.0

    def _set_camera(self) -> None:
        r = self.robot
        kin = self._kin(np.asarray(r.default_q, dtype=float))
        pts = np.vstack([kin.frames[:, :3, 3], kin.tool[None, :3, 3]])
        center = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
        M = np.eye(4)
        M[:3, 3] = center
        self._emit(self._set_transform("/Cameras/default", M))
        d = 0.8 * self.reach
        # offset in the camera's Y-up frame: in front (+x), to the side, above
        prop = self._mc.commands.SetProperty(
            "position",
            [d, 0.6 * d, 0.9 * d],
            self._path("/Cameras/default/rotated/<object>"),
        )
        self._emit(dict(prop.lower()))
