"""The saved meshcat scene works in a real browser (headless Chromium over CDP).

The HTML written by ``Viewer.save_html`` is opened from disk (file://, no server,
no network) in headless Chromium driven through the DevTools protocol. We assert
that the page raises no JavaScript error, that the robot is drawn (the screenshot
differs clearly from meshcat's empty scene) and that the embedded animation
moves it. A missing browser is a failure, not a skip: `.ci/run` installs Debian's
``chromium``; locally run ``apt-get install -y chromium``.
"""

from __future__ import annotations

import base64
import io
import json
import os
import shutil
import signal
import subprocess
import time
import urllib.request
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

import robots
from robots.viz import Viewer, scene_html

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
    "--disable-extensions",
    "--disable-default-apps",
    "--mute-audio",
    # WebGL without a GPU: software rasterisation through SwiftShader
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--window-size=800,600",
]
HARD_TIMEOUT = 60.0  # s, for the whole browser session
WIDTH, HEIGHT = 800, 600
#: a pixel "differs" from the empty scene when some channel moves by more than this
PIXEL_DELTA = 40
#: the robot must change at least this fraction of the pixels (UR5 covers ~3-6 %)
MIN_CHANGED_FRACTION = 0.01


def chromium_path() -> str:
    """Return the Chromium executable, failing (never skipping) when it is absent."""
    for candidate in ("chromium", "chromium-browser", "/usr/bin/chromium"):
        found = shutil.which(candidate)
        if found:
            return found
    where = "CI (CI=true)" if os.environ.get("CI") == "true" else "this machine"
    pytest.fail(
        f"headless Chromium is required for the browser tests but is missing on "
        f"{where}; install it with `apt-get update && apt-get install -y chromium` "
        "(.ci/run does this in CI)",
        pytrace=False,
    )


class Browser:
    """Minimal DevTools-protocol driver for one headless Chromium page."""

    def __init__(self, user_data_dir: Path) -> None:
        import websocket

        self.deadline = time.monotonic() + HARD_TIMEOUT
        self.proc = subprocess.Popen(
            [
                chromium_path(),
                *CHROMIUM_FLAGS,
                f"--user-data-dir={user_data_dir}",
                "--remote-debugging-address=127.0.0.1",
                "--remote-debugging-port=0",
                "about:blank",
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        try:
            port = self._devtools_port(user_data_dir)
            page_ws = self._page_ws_url(port)
            self.ws = websocket.create_connection(
                page_ws, timeout=20, suppress_origin=True
            )
        except BaseException:
            self.close()
            raise
        self.next_id = 0
        self.events: list[dict[str, Any]] = []
        self.call("Runtime.enable")
        self.call("Log.enable")
        self.call("Page.enable")
        self.call(
            "Emulation.setDeviceMetricsOverride",
            width=WIDTH,
            height=HEIGHT,
            deviceScaleFactor=1,
            mobile=False,
        )

    def _left(self) -> float:
        left = self.deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError(f"browser session exceeded {HARD_TIMEOUT} s")
        return left

    def _devtools_port(self, user_data_dir: Path) -> int:
        marker = user_data_dir / "DevToolsActivePort"
        while True:
            if self.proc.poll() is not None:
                raise RuntimeError(
                    f"chromium exited early with code {self.proc.returncode}"
                )
            if marker.exists():
                text = marker.read_text().split()
                if text:
                    return int(text[0])
            self._left()
            time.sleep(0.05)

    def _page_ws_url(self, port: int) -> str:
        url = f"http://127.0.0.1:{port}/json/list"
        while True:
            self._left()
            try:
                with urllib.request.urlopen(url, timeout=5) as resp:
                    targets = json.load(resp)
            except OSError:
                time.sleep(0.1)
                continue
            pages = [t for t in targets if t.get("type") == "page"]
            if pages:
                return str(pages[0]["webSocketDebuggerUrl"])
            time.sleep(0.1)

    def call(self, method: str, **params: Any) -> dict[str, Any]:
        self.next_id += 1
        my_id = self.next_id
        self.ws.send(json.dumps({"id": my_id, "method": method, "params": params}))
        while True:
            self.ws.settimeout(min(20.0, self._left()))
            msg = json.loads(self.ws.recv())
            if msg.get("id") == my_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return dict(msg.get("result", {}))
            if "method" in msg:
                self.events.append(msg)

    def wait_event(self, method: str) -> dict[str, Any]:
        for ev in self.events:
            if ev["method"] == method:
                self.events.remove(ev)
                return ev
        while True:
            self.ws.settimeout(min(20.0, self._left()))
            msg = json.loads(self.ws.recv())
            if msg.get("method") == method:
                return dict(msg)
            if "method" in msg:
                self.events.append(msg)

    def evaluate(self, expression: str) -> Any:
        res = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in res:
            raise RuntimeError(f"evaluate({expression!r}): {res['exceptionDetails']}")
        return res["result"].get("value")

    def open(self, path: Path) -> None:
        self.call("Page.navigate", url=path.resolve().as_uri())
        self.wait_event("Page.loadEventFired")

    def wait_until(self, expression: str) -> None:
        while not self.evaluate(expression):
            self._left()
            time.sleep(0.05)

    def screenshot(self) -> np.ndarray:
        # two animation frames so the latest scene state is rendered
        self.evaluate(
            "new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))"
        )
        res = self.call("Page.captureScreenshot", format="png")
        img = Image.open(io.BytesIO(base64.b64decode(res["data"]))).convert("RGB")
        return np.asarray(img, dtype=np.int16)

    def js_errors(self) -> list[str]:
        # drain whatever arrived, then collect errors of every kind
        self.call("Runtime.evaluate", expression="0")
        errors = []
        for ev in self.events:
            p = ev.get("params", {})
            if ev["method"] == "Runtime.exceptionThrown":
                d = p.get("exceptionDetails", {})
                errors.append(str(d.get("exception", {}).get("description") or d))
            elif ev["method"] == "Runtime.consoleAPICalled" and p.get("type") in (
                "error",
                "assert",
            ):
                errors.append(
                    " ".join(str(a.get("value", a)) for a in p.get("args", []))
                )
            elif ev["method"] == "Log.entryAdded" and p.get("entry", {}).get(
                "level"
            ) == ("error"):
                errors.append(str(p["entry"].get("text")))
        return errors

    def close(self) -> None:
        ws = getattr(self, "ws", None)
        if ws is not None:
            ws.close()
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(timeout=10)


def ur5_trajectory(robot: robots.Robot) -> Any:
    """A UR5 time-optimal point-to-point move (planner.ptp), as the issue asks."""
    from planner import ptp

    q0 = np.array([0.0, -1.2, 1.4, -1.8, -1.57, 0.0])
    q1 = np.array([1.6, -0.6, 0.5, -1.2, -1.57, 0.8])
    return ptp(robot, q0, q1)


@pytest.fixture(scope="module")
def browser(tmp_path_factory: pytest.TempPathFactory) -> Any:
    b = Browser(tmp_path_factory.mktemp("chromium-profile"))
    try:
        yield b
    finally:
        b.close()


@pytest.fixture(scope="module")
def pages(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    out = tmp_path_factory.mktemp("scenes")
    robot = robots.models.ur5()
    traj = ur5_trajectory(robot)
    v = Viewer(robot)
    frames = v.play(traj, fps=30)
    q = traj.sample(np.linspace(0.0, traj.duration, 60))[0]
    tool_path = np.array([robot.fk(qi)[:3, 3] for qi in q])
    sigma = np.array([robot.singularity(qi).sigma_min for qi in q])
    v.draw_path(tool_path, sigma, threshold=0.05)
    v.add_target(robot.fk(q[-1]), "place")
    scene = Path(v.save_html(out / "ur5.html"))
    empty = out / "empty.html"
    empty.write_text(scene_html([]), encoding="utf-8")
    return {
        "scene": scene,
        "empty": empty,
        "frames": frames,
        "duration": float(traj.duration),
        "parts": len(v.part_paths),
    }


def changed_fraction(a: np.ndarray, b: np.ndarray) -> float:
    return float((np.abs(a - b).max(axis=2) > PIXEL_DELTA).mean())


def test_saved_ur5_scene_draws_the_robot_without_javascript_errors(
    browser: Browser, pages: dict[str, Any]
) -> None:
    browser.open(pages["empty"])
    browser.wait_until("typeof viewer === 'object' && viewer.renderer !== undefined")
    empty = browser.screenshot()
    assert browser.js_errors() == []

    browser.events.clear()
    browser.open(pages["scene"])
    meshes = (
        "(() => { let n = 0; viewer.scene.traverse(o => { if (o.isMesh) n++; });"
        " return n; })()"
    )
    browser.wait_until(
        f"typeof viewer === 'object' && {meshes} >= {pages['parts'] - 1}"
    )
    scene = browser.screenshot()
    errors = browser.js_errors()
    assert errors == [], f"the page logged JavaScript errors: {errors}"
    assert scene.shape == empty.shape == (HEIGHT, WIDTH, 3)
    fraction = changed_fraction(scene, empty)
    assert fraction > MIN_CHANGED_FRACTION, (
        f"only {fraction:.2%} of the pixels differ from the empty scene; "
        "the robot is not drawn"
    )
    # the WebGL canvas really rendered (not a blank page)
    assert scene.std() > 10.0


def test_embedded_animation_moves_the_robot_in_the_browser(
    browser: Browser, pages: dict[str, Any]
) -> None:
    browser.events.clear()
    browser.open(pages["scene"])
    browser.wait_until(
        "typeof viewer === 'object' && viewer.animator.actions.length > 0"
    )
    n_actions = browser.evaluate("viewer.animator.actions.length")
    assert n_actions >= pages["parts"] - 1
    clip = browser.evaluate("viewer.animator.actions[0]._clip.duration")
    assert clip == pytest.approx(pages["duration"], rel=1e-6, abs=1e-6)
    browser.evaluate("viewer.animator.pause(); viewer.animator.seek(0); 0")
    start = browser.screenshot()
    browser.evaluate(f"viewer.animator.seek({pages['duration']}); 0")
    end = browser.screenshot()
    errors = browser.js_errors()
    assert errors == [], f"the page logged JavaScript errors: {errors}"
    moved = changed_fraction(start, end)
    assert moved > 0.005, f"start and end frames differ in only {moved:.2%} of pixels"


def test_harness_reports_javascript_errors(browser: Browser, tmp_path: Path) -> None:
    page = tmp_path / "broken.html"
    page.write_text(
        "<!DOCTYPE html><html><body><script>console.error('logged-oops');"
        "throw new Error('thrown-boom');</script></body></html>",
        encoding="utf-8",
    )
    browser.events.clear()
    browser.open(page)
    errors = " | ".join(browser.js_errors())
    assert "thrown-boom" in errors
    assert "logged-oops" in errors
