r"""Meshcat scenes of robots and trajectories, live or as a self-contained HTML file.

This is the only module of armtrack that imports meshcat, and it does so lazily:
``import robots`` never loads it. A :class:`Viewer` records the scene as meshcat's
own command stream (the lowered ``set_object``/``set_transform``/``set_animation``
messages of :mod:`meshcat.commands`), so it needs no server:
:meth:`Viewer.save_html` writes one HTML file with meshcat's viewer JavaScript
inlined and the msgpack-encoded commands embedded, which opens by double-click.
With ``serve=True`` the same commands are also forwarded to a meshcat server
(web and ZeroMQ sockets bound to 127.0.0.1 only) for live viewing.

Geometry:

* DH robots (``robot.links`` is a table): a cylinder along each joint axis (a box
  for prismatic joints) at the joint's frame, a rod along each link's ``d`` and
  ``a``, a frame triad at the tool, one colour per link. Rods are computed from the
  DH frames, so prismatic joints stretch their ``d`` rod.
* URDF robots: the URDF's own visuals through pinocchio (``pin.buildGeomFromUrdf``
  with ``GeometryType.VISUAL``): meshes (STL, OBJ, DAE) whose file exists, and
  box/cylinder/sphere primitives. Visuals whose mesh file cannot be found are
  dropped with a warning; a URDF without any visual gets rods between consecutive
  joint origins instead.

Units are metres; all poses are 4x4 homogeneous transforms in the world frame
(the frame of ``robot.base``).

Console output: ``Viewer(robot, serve=True)`` prints the viewer URL once to
stdout (the one intended console output of armtrack; it is also logged at INFO
level on this module's logger). Nothing else prints.
"""

from __future__ import annotations

import base64
import logging
import math
import os
import re
import select
import subprocess
import sys
import time
import warnings
import weakref
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .errors import ArmtrackError, InvalidArgument, MissingDependency
from .validation import as_array, as_scalar, as_transform, as_vector

if TYPE_CHECKING:
    from .robot import Robot

Array = NDArray[np.float64]

_log = logging.getLogger(__name__)

ROOT = "/meshcat/armtrack"
"""Scene path under which the viewer draws everything."""

#: distinct link colours (0xRRGGBB), cycled when a robot has more links
PALETTE: tuple[int, ...] = (
    0x1F77B4,
    0xFF7F0E,
    0x2CA02C,
    0xD62728,
    0x9467BD,
    0x8C564B,
    0xE377C2,
    0x17BECF,
    0xBCBD22,
    0x7F7F7F,
)

_BASE_COLOR = 0x555555
_JOINT_COLOR_MIX = 0.55  # joint cylinders: link colour darkened by this factor
_NAME_RE = re.compile(r"^[A-Za-z0-9_.\-]+$")
_SERVER_START_TIMEOUT = 30.0  # s
_SERVER_REPLY_TIMEOUT_MS = 10_000

_SERVER_CODE = r"""
import os, sys
import tornado.web
from meshcat.servers.zmqserver import ZMQWebSocketBridge

class _LoopbackApp(tornado.web.Application):
    # meshcat's bridge calls app.listen(port), which binds every interface;
    # force the loopback interface instead.
    def listen(self, port, address=None, **kwargs):
        return super().listen(port, address="127.0.0.1", **kwargs)

class _LoopbackBridge(ZMQWebSocketBridge):
    def make_app(self):
        app = super().make_app()
        app.__class__ = _LoopbackApp
        return app

bridge = _LoopbackBridge(host="127.0.0.1")
print("zmq_url=" + bridge.zmq_url)
print("web_url=" + bridge.web_url)
sys.stdout.flush()
sink = open(os.devnull, "w")
sys.stdout = sink
sys.stderr = sink
bridge.run()
"""


class ViewerServerError(ArmtrackError, RuntimeError):
    """The meshcat server could not be started or stopped answering."""


# --------------------------------------------------------------------- meshcat
def _meshcat() -> ModuleType:
    """Import meshcat on first use (and say what to install when it is missing)."""
    try:
        with warnings.catch_warnings():
            # meshcat 0.3.2 imports pyzmq's deprecated zmq.eventloop.ioloop
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
        import meshcat.animation
        import meshcat.commands
        import meshcat.geometry
        import umsgpack  # noqa: F401  (meshcat's encoder)
    except ImportError as err:  # pragma: no cover - meshcat is a dependency
        raise MissingDependency(
            "robots.viz needs meshcat: pip install 'meshcat>=0.3.2'",
            argument="meshcat",
        ) from err
    return meshcat


def _viewer_js() -> str:
    mc = _meshcat()
    js_path = os.path.join(
        os.path.dirname(mc.__file__), "viewer", "dist", "main.min.js"
    )
    try:
        with open(js_path, encoding="utf-8") as fh:
            return fh.read()
    except OSError as err:  # pragma: no cover - broken meshcat install
        raise MissingDependency(
            f"meshcat's viewer JavaScript is missing at {js_path!r}; reinstall meshcat",
            argument="meshcat",
        ) from err


def _pack(command: dict[str, Any]) -> bytes:
    import umsgpack

    return bytes(umsgpack.packb(command))


_HTML = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  var commands = [
{commands}
  ];
  for (var k = 0; k < commands.length; k++) {{
    var text = atob(commands[k]);
    var bytes = new Uint8Array(text.length);
    for (var i = 0; i < text.length; i++) {{ bytes[i] = text.charCodeAt(i); }}
    viewer.handle_command_bytearray(bytes);
  }}
}})();
</script>
</body>
</html>
"""


def scene_html(commands: Sequence[dict[str, Any]], *, title: str = "armtrack") -> str:
    """Return a self-contained meshcat HTML page replaying ``commands``.

    The viewer JavaScript shipped with meshcat is inlined and each lowered
    meshcat command (the dicts of :mod:`meshcat.commands` ``.lower()``) is
    embedded msgpack-encoded and base64-armoured, then replayed in order,
    synchronously, when the page loads. No server or network is needed.

    Args:
        commands: lowered meshcat commands; an empty sequence gives meshcat's
            empty scene (grid and axes).
        title: the page title.

    Returns:
        The HTML text.
    """
    encoded = ",\n".join(
        '    "' + base64.b64encode(_pack(cmd)).decode("ascii") + '"' for cmd in commands
    )
    safe_title = (
        str(title).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    )
    return _HTML.format(title=safe_title, js=_viewer_js(), commands=encoded)


# -------------------------------------------------------------------- geometry
def _rot_x90() -> Array:
    """Rotation taking meshcat's cylinder axis (+y) onto +z."""
    M = np.eye(4)
    M[1:3, 1:3] = [[0.0, -1.0], [1.0, 0.0]]
    return M


_RX90 = _rot_x90()


def _rod_matrix(p0: Array, p1: Array) -> Array:
    """Pose (with scale along y) of a unit meshcat cylinder spanning p0 -> p1."""
    d = p1 - p0
    length = float(np.linalg.norm(d))
    M = np.eye(4)
    M[:3, 3] = 0.5 * (p0 + p1)
    if length < 1e-12:
        M[:3, :3] = np.diag([1.0, 1e-9, 1.0])
        return M
    y = d / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    M[:3, 0] = x
    M[:3, 1] = y * length
    M[:3, 2] = z
    return M


def _shade(color: int, factor: float) -> int:
    r, g, b = (color >> 16) & 255, (color >> 8) & 255, color & 255
    return (int(r * factor) << 16) | (int(g * factor) << 8) | int(b * factor)


def _rgb_int(rgba: Sequence[float]) -> int:
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


@dataclass
class _Kin:
    """World poses needed to place the parts at one configuration."""

    frames: Array  # (n + 1, 4, 4): world pose of frame 0 (base) and frames 1..n
    tool: Array  # (4, 4)
    joints: Array  # (n, 4, 4) pinocchio joint placements oMi (URDF visuals)


@dataclass
class _Part:
    """One drawn object: its path, meshcat object and how to place it."""

    path: str
    obj: Any  # meshcat geometry Object
    place: Any  # callable(_Kin) -> (4, 4) world matrix (may carry scale)
    label: str = ""


@dataclass
class _Scene:
    objects: dict[str, dict[str, Any]] = field(default_factory=dict)
    transforms: dict[str, dict[str, Any]] = field(default_factory=dict)
    properties: dict[tuple[str, str], dict[str, Any]] = field(default_factory=dict)
    animation: dict[str, Any] | None = None


def _quat_xyzw(R: Array) -> Array:
    """Unit quaternion [x, y, z, w] of a rotation matrix (Shepperd's method)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        w, x = 0.25 * s, (R[2, 1] - R[1, 2]) / s
        y, z = (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        w, x = (R[2, 1] - R[1, 2]) / s, 0.25 * s
        y, z = (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        w, x = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s
        y, z = 0.25 * s, (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        w, x = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s
        y, z = (R[1, 2] + R[2, 1]) / s, 0.25 * s
    q = np.array([x, y, z, w])
    return q / np.linalg.norm(q)


def _decompose(M: Array) -> tuple[Array, Array, Array]:
    """Split M = [R S | t] into position, quaternion [x, y, z, w] and scale."""
    scale = np.linalg.norm(M[:3, :3], axis=0)
    R = M[:3, :3] / np.where(scale > 0, scale, 1.0)
    return M[:3, 3].copy(), _quat_xyzw(R), scale


def sigma_colors(
    values: Any, threshold: float | None = None, *, upper: float | None = None
) -> Array:
    """Map values (e.g. σ_min along a path) to RGB colours, red → yellow → green.

    Values at or below ``threshold`` are pure red (near singular); values at or
    above ``upper`` are pure green (far from singular); in between the colour
    runs linearly red → yellow → green.

    Args:
        values: (m,) finite values.
        threshold: the red end (default: the smallest value).
        upper: the green end (default: the largest value; at least
            ``2 * threshold`` when a positive threshold is given).

    Returns:
        (m, 3) RGB in [0, 1].

    Raises:
        InvalidArgument: values not a finite vector, or bad threshold/upper.
    """
    v = as_array(values, (None,), "values")
    lo = float(v.min()) if threshold is None else as_scalar(threshold, "threshold")
    if upper is None:
        hi = float(v.max()) if v.size else lo + 1.0
        if threshold is not None and lo > 0:
            hi = max(hi, 2.0 * lo)
    else:
        hi = as_scalar(upper, "upper")
    if hi <= lo:
        hi = lo + max(abs(lo), 1.0) * 1e-9 + 1e-12
    u = np.clip((v - lo) / (hi - lo), 0.0, 1.0)
    rgb = np.empty((v.size, 3))
    rgb[:, 0] = np.clip(2.0 * (1.0 - u), 0.0, 1.0)
    rgb[:, 1] = np.clip(2.0 * u, 0.0, 1.0)
    rgb[:, 2] = 0.0
    return rgb


# ---------------------------------------------------------------------- viewer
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
            robot (default: the URDF's directory and its parent).
        radius: rod radius [m] for DH/stick geometry (default from the robot's
            size: 2.5 % of its reach, within [0.008, 0.05]).
        title: the HTML page title (default the robot's name).

    Raises:
        InvalidArgument: ``robot`` is not a Robot, or bad radius.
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
    ) -> None:
        from .robot import Robot

        if not isinstance(robot, Robot):
            raise InvalidArgument(
                f"robot must be a robots.Robot, got {type(robot).__name__}",
                argument="robot",
            )
        self._mc = _meshcat()
        self.robot = robot
        self.n = robot.n
        self.title = title if title is not None else (robot.name or "armtrack")
        self._scene = _Scene()
        self._server: _Server | None = None
        self._finalizer: weakref.finalize | None = None
        self.q: Array = np.array(robot.default_q, dtype=float)
        self.reach = self._reach()
        if radius is None:
            self.radius = float(np.clip(0.025 * self.reach, 0.008, 0.05))
        else:
            self.radius = as_scalar(radius, "radius", positive=True)
        self._parts: list[_Part] = []
        self.geometry_source = self._build_parts(package_dirs)
        if serve:
            self._server = _Server.start()
            self._finalizer = weakref.finalize(self, self._server.stop)
            msg = f"armtrack viewer (meshcat) at {self._server.web_url}"
            _log.info(msg)
            print(msg, flush=True)
        for part in self._parts:
            self._emit(self._set_object(part.path, part.obj))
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
        left posed at the start until the animation runs.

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
        if not hasattr(traj, "duration") or not callable(getattr(traj, "sample", None)):
            raise InvalidArgument(
                "traj must have a duration [s] and a sample(t) -> (q, qd, qdd) "
                f"method, got {type(traj).__name__}",
                argument="traj",
            )
        duration = as_scalar(traj.duration, "traj.duration", nonnegative=True)
        fps = as_scalar(fps, "fps", positive=True)
        if isinstance(repetitions, bool) or not isinstance(
            repetitions, (int, np.integer)
        ):
            raise InvalidArgument(
                f"repetitions must be an integer >= 1, got {repetitions!r}",
                argument="repetitions",
            )
        if repetitions < 1:
            raise InvalidArgument(
                f"repetitions must be an integer >= 1, got {repetitions}",
                argument="repetitions",
            )
        count = int(math.floor(duration * fps + 1e-9)) + 1
        times = np.arange(count) / fps
        if duration - times[-1] > 1e-9:
            times = np.append(times, duration)
        Q = self._sample(traj, times)
        mc = self._mc
        tracks: dict[str, list[tuple[Array, Array, Array]]] = {
            p.path: [] for p in self._parts
        }
        for q in Q:
            kin = self._kin(q)
            for part in self._parts:
                tracks[part.path].append(_decompose(part.place(kin)))
        keys = [float(t * fps) for t in times]
        clips = {}
        for path, frames in tracks.items():
            pos = [list(map(float, f[0])) for f in frames]
            quats = [f[1] for f in frames]
            for k in range(1, len(quats)):  # keep quaternions on one hemisphere
                if float(quats[k] @ quats[k - 1]) < 0:
                    quats[k] = -quats[k]
            scl = [list(map(float, f[2])) for f in frames]
            clip = mc.animation.AnimationClip(fps=fps)
            clip.tracks = {
                "position": mc.animation.AnimationTrack(
                    "position", "vector3", keys, pos
                ),
                "quaternion": mc.animation.AnimationTrack(
                    "quaternion",
                    "quaternion",
                    keys,
                    [list(map(float, q)) for q in quats],
                ),
                "scale": mc.animation.AnimationTrack("scale", "vector3", keys, scl),
            }
            clips[self._path(path)] = clip
        anim = mc.animation.Animation(clips=clips, default_framerate=fps)
        self.show(Q[0])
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
        name = self._check_name(name)
        if (
            isinstance(color, bool)
            or not isinstance(color, (int, np.integer))
            or not 0 <= int(color) <= 0xFFFFFF
        ):
            raise InvalidArgument(
                f"color must be an integer 0xRRGGBB in [0, 0xFFFFFF], got {color!r}",
                argument="color",
            )
        color = int(color)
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
        name = self._check_name(name)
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
            InvalidArgument: path is not a path, is a directory, or its directory
                does not exist.
        """
        if not isinstance(path, (str, os.PathLike)):
            raise InvalidArgument(
                "path must be a file path (str or os.PathLike), got "
                f"{type(path).__name__}",
                argument="path",
            )
        text_path = os.fspath(path)
        folder = os.path.dirname(os.path.abspath(text_path))
        if not text_path or os.path.isdir(text_path):
            raise InvalidArgument(
                f"path must be a file path, got the directory {text_path!r}",
                argument="path",
            )
        if not os.path.isdir(folder):
            raise InvalidArgument(
                f"path: directory {folder!r} does not exist (create it first); "
                f"got path {text_path!r}",
                argument="path",
            )
        html = self.html()
        with open(text_path, "w", encoding="utf-8") as fh:
            fh.write(html)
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
        """Stop the live server (if any). Idempotent; offline viewers keep working."""
        if self._finalizer is not None:
            self._finalizer()
            self._finalizer = None

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        where = self.url or "offline"
        return f"Viewer(robot={self.robot.name!r}, parts={len(self._parts)}, {where})"

    # ------------------------------------------------------------ internals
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

    @staticmethod
    def _check_name(name: Any) -> str:
        if not isinstance(name, str) or not _NAME_RE.match(name):
            raise InvalidArgument(
                "name must be a non-empty string of letters, digits, '_', '.', '-', "
                f"got {name!r}",
                argument="name",
            )
        return name

    def _sample(self, traj: Any, times: Array) -> Array:
        n = self.n
        try:
            Q = np.asarray(traj.sample(times)[0], dtype=float)
        except Exception:  # noqa: BLE001 - fall back to scalar sampling
            Q = None
        if Q is None or Q.shape != (times.size, n):
            rows = []
            for t in times:
                rows.append(np.asarray(traj.sample(float(t))[0], dtype=float))
            try:
                Q = np.array(rows, dtype=float)
            except ValueError as err:
                raise InvalidArgument(
                    f"traj.sample(t) must return q of shape ({n},), got ragged samples",
                    argument="traj",
                ) from err
        if Q.shape != (times.size, n):
            raise InvalidArgument(
                f"traj.sample(t) must return q of shape ({n},) (or ({times.size}, {n}) "
                f"for {times.size} times), got shape {Q.shape}",
                argument="traj",
            )
        if not np.isfinite(Q).all():
            bad = int(np.flatnonzero(~np.isfinite(Q).all(axis=1))[0])
            raise InvalidArgument(
                f"traj.sample(t) returned a non-finite q at t = {times[bad]:.6g} s",
                argument="traj",
            )
        return Q

    def _kin(self, q: Array) -> _Kin:
        r = self.robot
        frames = np.empty((r.n + 1, 4, 4))
        frames[0] = r.base
        frames[1:] = r.fk_all(q)
        tool = r.fk(q)
        joints = np.array(
            [r.data.oMi[j].homogeneous for j in range(1, r.model.njoints)]
        )
        return _Kin(frames=frames, tool=tool, joints=joints)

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

    # ------------------------------------------------------------- geometry
    def _build_parts(self, package_dirs: Sequence[str] | None) -> str:
        r = self.robot
        g = self._mc.geometry
        rad = self.radius
        base = g.Mesh(
            g.Cylinder(rad, radius=3.0 * rad), g.MeshLambertMaterial(color=_BASE_COLOR)
        )
        below = np.eye(4)
        below[2, 3] = -0.5 * rad
        self._parts.append(
            _Part(f"{ROOT}/robot/base", base, lambda k: k.frames[0] @ below @ _RX90)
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
            _BASE_COLOR,
        )
        self._parts.append(
            _Part(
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
        self._parts.append(_Part(path, obj, lambda k: _rod_matrix(*ends(k))))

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
            joint_color = _shade(color, _JOINT_COLOR_MIX)
            at = i - 1 if kind == "standard" else i
            axis_local = _RX90 if kind != "stick" else self._urdf_axis_rotation(i)
            if r.joint_types[i - 1] == "prismatic":
                geom = g.Box([2.6 * rad, 4.0 * rad, 2.6 * rad])
            else:
                geom = g.Cylinder(4.0 * rad, radius=1.5 * rad)
            obj = g.Mesh(geom, g.MeshLambertMaterial(color=joint_color))
            self._parts.append(
                _Part(
                    f"{ROOT}/robot/joint{i}",
                    obj,
                    lambda k, at=at, A=axis_local: k.frames[at] @ A,
                    label=f"joint {i}",
                )
            )
            if kind == "standard":
                self._add_rod(f"{ROOT}/robot/link{i}_d", _ends_d_std(i), color)
                self._add_rod(f"{ROOT}/robot/link{i}_a", _ends_a_std(i), color)
            elif kind == "modified":
                self._add_rod(f"{ROOT}/robot/link{i}_a", _ends_a_mod(i), color)
                self._add_rod(f"{ROOT}/robot/link{i}_d", _ends_d_mod(i), color)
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
        M = _rod_matrix(-0.5 * axis, 0.5 * axis)
        M[:3, 3] = 0.0
        return M

    def _urdf_parts(self, package_dirs: Sequence[str] | None) -> bool:
        """Add the URDF's visuals; return False when there are none to draw."""
        r = self.robot
        path = r.urdf_path
        if path is None or not os.path.isfile(path):
            return False
        import pinocchio as pin

        folder = os.path.dirname(os.path.abspath(path))
        dirs = (
            [folder, os.path.dirname(folder)]
            if package_dirs is None
            else list(package_dirs)
        )
        dirs += list(getattr(r, "package_dirs", None) or [])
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
                color = _rgb_int(rgba)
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
            self._parts.append(
                _Part(f"{ROOT}/robot/visuals/{k:03d}_{safe}", obj, place)
            )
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
            return g.Mesh(g.Cylinder(height, radius=float(geom.radius))), _RX90.copy()
        if mesh_path:
            warnings.warn(
                f"robots.viz: cannot draw mesh {mesh_path!r} "
                "(need .stl, .obj or .dae); "
                "skipped",
                stacklevel=4,
            )
        return None, local


def _ends_d_std(i: int) -> Any:
    def ends(k: _Kin) -> tuple[Array, Array]:
        O0, O1 = k.frames[i - 1, :3, 3], k.frames[i, :3, 3]
        z = k.frames[i - 1, :3, 2]
        return O0, O0 + float((O1 - O0) @ z) * z

    return ends


def _ends_a_std(i: int) -> Any:
    def ends(k: _Kin) -> tuple[Array, Array]:
        O0, O1 = k.frames[i - 1, :3, 3], k.frames[i, :3, 3]
        z = k.frames[i - 1, :3, 2]
        return O0 + float((O1 - O0) @ z) * z, O1

    return ends


def _ends_a_mod(i: int) -> Any:
    def ends(k: _Kin) -> tuple[Array, Array]:
        O0, O1 = k.frames[i - 1, :3, 3], k.frames[i, :3, 3]
        x = k.frames[i - 1, :3, 0]
        return O0, O0 + float((O1 - O0) @ x) * x

    return ends


def _ends_d_mod(i: int) -> Any:
    def ends(k: _Kin) -> tuple[Array, Array]:
        O0, O1 = k.frames[i - 1, :3, 3], k.frames[i, :3, 3]
        x = k.frames[i - 1, :3, 0]
        return O0 + float((O1 - O0) @ x) * x, O1

    return ends


def _resolve_mesh(uri: str, urdf_dir: str, dirs: Sequence[str]) -> str | None:
    """Return an existing absolute file for a URDF mesh URI, or None."""
    if uri.startswith("file://"):
        uri = uri[len("file://") :]
    if uri.startswith("package://"):
        rest = uri[len("package://") :]
        pkg_and_path = rest.split("/", 1)
        candidates = []
        for d in dirs:
            candidates.append(os.path.join(d, rest))
            if len(pkg_and_path) == 2:
                candidates.append(os.path.join(d, pkg_and_path[1]))
    elif os.path.isabs(uri):
        candidates = [uri]
    else:
        candidates = [os.path.join(urdf_dir, uri)]
    for c in candidates:
        if os.path.isfile(c):
            return os.path.abspath(c)
    return None


def _urdf_with_resolvable_meshes(path: str, dirs: Sequence[str]) -> str | None:
    """Return the URDF text with mesh URIs made absolute and unresolved visuals dropped.

    Pinocchio aborts the whole geometry model on one missing mesh, so visuals
    whose mesh cannot be found are removed (with a warning). Returns None when
    the URDF has no visual left.
    """
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return None
    urdf_dir = os.path.dirname(os.path.abspath(path))
    kept = 0
    for link in root.iter("link"):
        for vis in list(link.findall("visual")):
            mesh = vis.find("geometry/mesh")
            if mesh is not None:
                uri = mesh.get("filename", "")
                found = _resolve_mesh(uri, urdf_dir, dirs)
                if found is None:
                    warnings.warn(
                        f"robots.viz: mesh {uri!r} of link {link.get('name')!r} "
                        "not found "
                        f"(searched {list(dirs)}); that visual is not drawn",
                        stacklevel=4,
                    )
                    link.remove(vis)
                    continue
                mesh.set("filename", found)
            kept += 1
    if kept == 0:
        return None
    return ET.tostring(root, encoding="unicode")


# ---------------------------------------------------------------------- server
class _Server:
    """A meshcat ZMQ/WebSocket bridge in a subprocess, bound to 127.0.0.1."""

    def __init__(self, proc: subprocess.Popen[bytes], zmq_url: str, web_url: str):
        import zmq

        self.proc = proc
        self.zmq_url = zmq_url
        self.web_url = web_url
        self._zmq = zmq
        self._ctx = zmq.Context.instance()
        self._sock = self._connect()

    def _connect(self) -> Any:
        zmq = self._zmq
        sock = self._ctx.socket(zmq.REQ)
        sock.setsockopt(zmq.LINGER, 0)
        sock.setsockopt(zmq.RCVTIMEO, _SERVER_REPLY_TIMEOUT_MS)
        sock.setsockopt(zmq.SNDTIMEO, _SERVER_REPLY_TIMEOUT_MS)
        sock.connect(self.zmq_url)
        return sock

    @classmethod
    def start(cls) -> _Server:
        mc = _meshcat()
        env = dict(os.environ)
        site = os.path.dirname(os.path.dirname(mc.__file__))
        env["PYTHONPATH"] = site + os.pathsep + env.get("PYTHONPATH", "")
        proc = subprocess.Popen(
            [sys.executable, "-u", "-c", _SERVER_CODE],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            stdin=subprocess.DEVNULL,
            env=env,
            start_new_session=True,
        )
        assert proc.stdout is not None
        found: dict[str, str] = {}
        deadline = time.monotonic() + _SERVER_START_TIMEOUT
        buf = b""
        fd = proc.stdout.fileno()
        while len(found) < 2:
            left = deadline - time.monotonic()
            if left <= 0 or proc.poll() is not None:
                cls._kill(proc)
                raise ViewerServerError(
                    "serve: the meshcat server did not start "
                    + ("(timeout)" if left <= 0 else f"(exit code {proc.returncode})"),
                    argument="serve",
                )
            ready, _, _ = select.select([fd], [], [], min(left, 0.2))
            if not ready:
                continue
            chunk = os.read(fd, 4096)
            if not chunk:
                continue
            buf += chunk
            *lines, buf = buf.split(b"\n")
            for line in lines:
                text = line.decode("utf-8", "replace").strip()
                key, _, value = text.partition("=")
                if key in ("zmq_url", "web_url"):
                    found[key] = value
        proc.stdout.close()
        return cls(proc, found["zmq_url"], found["web_url"])

    def send(self, cmd: dict[str, Any]) -> None:
        zmq = self._zmq
        try:
            self._sock.send_multipart(
                [cmd["type"].encode("utf-8"), cmd["path"].encode("utf-8"), _pack(cmd)]
            )
            self._sock.recv()
        except zmq.ZMQError as err:
            self._sock.close(linger=0)
            self._sock = self._connect()
            raise ViewerServerError(
                f"the meshcat server at {self.zmq_url} did not answer a "
                f"{cmd['type']} command: {err}",
                argument="serve",
            ) from err

    @staticmethod
    def _kill(proc: subprocess.Popen[bytes]) -> None:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=5)

    def stop(self) -> None:
        try:
            self._sock.close(linger=0)
        finally:
            self._kill(self.proc)


__all__ = [
    "PALETTE",
    "ROOT",
    "Viewer",
    "ViewerServerError",
    "scene_html",
    "sigma_colors",
]
