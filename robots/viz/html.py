"""Self-contained meshcat HTML: meshcat's viewer JavaScript inlined, commands embedded.

The lazy meshcat import of :mod:`robots.viz` lives here (``import robots`` and
``import robots.viz`` never load meshcat).
"""

from __future__ import annotations

import base64
import os
import warnings
from collections.abc import Sequence
from types import ModuleType
from typing import Any

from ..errors import MissingDependency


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
