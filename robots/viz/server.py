"""A meshcat server in a child process, bound to 127.0.0.1 only.

The child is started isolated (``python -I``: neither the working directory nor
``PYTHONPATH`` nor the user site is on its ``sys.path``) with an explicit, minimal
environment, so a ``tornado.py`` in the working directory cannot run in it.
"""

from __future__ import annotations

import os
import select
import subprocess
import sys
import time
from typing import Any

from ..errors import ArmtrackError
from .html import _meshcat, _pack

_SERVER_START_TIMEOUT = 30.0  # s
_SERVER_REPLY_TIMEOUT_MS = 10_000

_SERVER_CODE = r"""
import os, sys
sys.path.append(sys.argv[1])  # meshcat's site directory (isolated mode: -I)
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


def _child_env() -> dict[str, str]:
    """The server child's environment: only what a Python process needs to run."""
    keep = ("PATH", "LANG", "LC_ALL", "TMPDIR", "SYSTEMROOT")
    return {k: os.environ[k] for k in keep if k in os.environ}


class ViewerServerError(ArmtrackError, RuntimeError):
    """The meshcat server could not be started or stopped answering."""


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
        site = os.path.dirname(os.path.dirname(mc.__file__))
        proc = subprocess.Popen(
            [sys.executable, "-I", "-u", "-c", _SERVER_CODE, site],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            stdin=subprocess.DEVNULL,
            env=_child_env(),
            cwd=site,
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
