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

from .geometry import PALETTE, ROOT, sigma_colors
from .html import scene_html
from .server import ViewerServerError
from .viewer import Viewer

__all__ = [
    "PALETTE",
    "ROOT",
    "Viewer",
    "ViewerServerError",
    "scene_html",
    "sigma_colors",
]
