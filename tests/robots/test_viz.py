"""robots.viz: scene geometry against the kinematics, HTML, live server on loopback."""

from __future__ import annotations

import base64
import os
import re
import socket
import sys
import time
import urllib.request
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import robots
from robots import ArmtrackError
from robots.viz import ROOT, Viewer, scene_html, sigma_colors
from tests.support.processes import assert_prints_ok
from tests.support.references import SmoothMove
from tests.support.viz import STL, mesh_urdf, transforms

POSE_TOL = 1e-9  # scene transforms are FK evaluated in float64, sent as float64


class ScalarOnly(SmoothMove):
    """A reference that only accepts scalar times."""

    def sample(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if np.ndim(t) != 0:
            raise TypeError("scalar t only")
        return super().sample(t)


def objects(v: Viewer) -> dict[str, dict[str, Any]]:
    return {c["path"]: c["object"] for c in v.commands() if c["type"] == "set_object"}


def listening_inodes(pid: int | str = "self") -> set[str]:
    """Socket inodes owned by process ``pid``."""
    inodes = set()
    fd_dir = f"/proc/{pid}/fd"
    for fd in os.listdir(fd_dir):
        try:
            target = os.readlink(os.path.join(fd_dir, fd))
        except OSError:
            continue
        m = re.match(r"socket:\[(\d+)\]", target)
        if m:
            inodes.add(m.group(1))
    return inodes


def tcp_listeners(table: str) -> list[tuple[str, int, str]]:
    """(hex local address, port, inode) of LISTEN sockets in /proc/net/<table>."""
    rows = []
    with open(f"/proc/net/{table}") as fh:
        next(fh)
        for line in fh:
            f = line.split()
            addr, port = f[1].split(":")
            if f[3] == "0A":  # TCP_LISTEN
                rows.append((addr, int(port, 16), f[9]))
    return rows


# ------------------------------------------------------------------ laziness
def test_import_robots_and_robots_viz_do_not_import_meshcat() -> None:
    code = (
        "import sys, robots, robots.viz\n"
        "assert 'meshcat' not in sys.modules, 'meshcat imported too early'\n"
        "robots.viz.Viewer(robots.models.planar_2r())\n"
        "assert 'meshcat' in sys.modules\n"
        "print('ok')\n"
    )
    assert_prints_ok(code)


# -------------------------------------------------------------- DH geometry
def test_ur5_scene_has_joint_cylinders_and_rods_for_each_nonzero_a_and_d() -> None:
    v = Viewer(robots.models.ur5())
    names = {p.rsplit("/", 1)[1] for p in v.part_paths}
    # UR5: a = (0, -0.425, -0.39225, 0, 0, 0), d = (0.089159, 0, 0, 0.10915, ...)
    expected_rods = {"link1_d", "link2_a", "link3_a", "link4_d", "link5_d", "link6_d"}
    assert {f"joint{i}" for i in range(1, 7)} <= names
    assert {n for n in names if n.startswith("link")} == expected_rods
    assert {"base", "tool_frame"} <= names
    assert v.geometry_source == "dh"


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_standard_dh_rods_and_joint_axes_follow_the_dh_frames(seed: int) -> None:
    robot = robots.models.ur5()
    q = robot.random_q(seed)
    v = Viewer(robot)
    v.show(q)
    M = transforms(v)
    F = np.concatenate([robot.base[None], robot.fk_all(q)])
    for i, L in enumerate(robot.links, start=1):
        J = M[f"{ROOT}/robot/joint{i}"]
        # cylinder axis (+y of the meshcat cylinder) along z of frame i-1, at its origin
        np.testing.assert_allclose(J[:3, 1], F[i - 1][:3, 2], atol=POSE_TOL)
        np.testing.assert_allclose(J[:3, 3], F[i - 1][:3, 3], atol=POSE_TOL)
        if abs(L.a) > 0:
            R = M[f"{ROOT}/robot/link{i}_a"]
            assert np.linalg.norm(R[:3, 1]) == pytest.approx(abs(L.a), abs=POSE_TOL)
            start = F[i - 1][:3, 3] + L.d * F[i - 1][:3, 2]
            np.testing.assert_allclose(R[:3, 3], 0.5 * (start + F[i][:3, 3]), atol=1e-9)
        if abs(L.d) > 0:
            R = M[f"{ROOT}/robot/link{i}_d"]
            assert np.linalg.norm(R[:3, 1]) == pytest.approx(abs(L.d), abs=POSE_TOL)
    np.testing.assert_allclose(
        M[f"{ROOT}/robot/tool_frame"], robot.fk(q), atol=POSE_TOL
    )


def test_prismatic_rods_stretch_with_the_joint_value() -> None:
    robot = robots.models.cartesian_ppp()
    v = Viewer(robot)
    for q in ([0.3, 0.5, 0.7], [1.1, 0.2, 0.4]):
        v.show(q)
        M = transforms(v)
        for i, L in enumerate(robot.links, start=1):
            length = np.linalg.norm(M[f"{ROOT}/robot/link{i}_d"][:3, 1])
            assert length == pytest.approx(abs(q[i - 1] + L.offset), abs=POSE_TOL)
        boxes = objects(v)[f"{ROOT}/robot/joint1"]["geometries"][0]["type"]
        assert boxes == "BoxGeometry"


def test_modified_dh_joint_axes_sit_on_frame_i() -> None:
    robot = robots.models.panda()
    q = robot.random_q(3)
    v = Viewer(robot)
    v.show(q)
    M = transforms(v)
    F = robot.fk_all(q)
    for i in range(1, robot.n + 1):
        J = M[f"{ROOT}/robot/joint{i}"]
        np.testing.assert_allclose(J[:3, 1], F[i - 1][:3, 2], atol=POSE_TOL)
        np.testing.assert_allclose(J[:3, 3], F[i - 1][:3, 3], atol=POSE_TOL)


def test_links_have_distinct_colours() -> None:
    v = Viewer(robots.models.ur5())
    obj = objects(v)
    colours = [
        obj[f"{ROOT}/robot/{name}"]["materials"][0]["color"]
        for name in ("link1_d", "link2_a", "link3_a", "link4_d", "link5_d", "link6_d")
    ]
    assert len(set(colours)) == 6


# ------------------------------------------------------------ URDF geometry
def test_urdf_primitive_visuals_are_placed_like_pinocchio(tmp_path: Path) -> None:
    path = tmp_path / "ur5.urdf"
    robots.models.ur5().to_urdf(str(path))
    robot = robots.from_urdf(str(path))
    v = Viewer(robot)
    assert v.geometry_source == "urdf"
    gm = pin.buildGeomFromUrdf(robot.model, str(path), pin.GeometryType.VISUAL)
    gd = gm.createData()
    visuals = [p for p in v.part_paths if "/visuals/" in p]
    assert len(visuals) == len(gm.geometryObjects) == path.read_text().count("<visual")
    q = robot.random_q(5)
    v.show(q)
    pin.forwardKinematics(robot.model, robot.data, q)
    pin.updateGeometryPlacements(robot.model, robot.data, gm, gd)
    M = transforms(v)
    obj = objects(v)
    for k, p in enumerate(sorted(visuals)):
        oMg = gd.oMg[k].homogeneous
        geom = obj[p]["geometries"][0]
        assert geom["type"] == "CylinderGeometry"
        # meshcat cylinders run along y; URDF cylinders along z
        np.testing.assert_allclose(M[p][:3, 1], oMg[:3, 2], atol=POSE_TOL)
        np.testing.assert_allclose(M[p][:3, 3], oMg[:3, 3], atol=POSE_TOL)
        half = gm.geometryObjects[k].geometry.halfLength
        assert geom["height"] == pytest.approx(2 * half)


def test_urdf_mesh_files_become_meshcat_meshes_and_missing_ones_warn(
    tmp_path: Path,
) -> None:
    (tmp_path / "tri.stl").write_text(STL)
    path = mesh_urdf(tmp_path, ["tri.stl", "missing.stl"], styled=True)
    robot = robots.from_urdf(str(path))
    with pytest.warns(UserWarning, match="missing.stl"):
        v = Viewer(robot)
    assert v.geometry_source == "urdf"
    meshes = [o for p, o in objects(v).items() if "/visuals/" in p]
    assert len(meshes) == 1
    geom = meshes[0]["geometries"][0]
    assert geom["type"] == "_meshfile" and geom["format"] == "stl"
    assert meshes[0]["materials"][0]["color"] == 0xFF0000
    M = next(m for p, m in transforms(v).items() if "/visuals/" in p)
    np.testing.assert_allclose(np.linalg.norm(M[:3, :3], axis=0), [2, 2, 2])


def test_urdf_without_visuals_gets_stick_geometry(tmp_path: Path) -> None:
    (tmp_path / "tri.stl").write_text(STL)
    path = mesh_urdf(tmp_path, [], styled=True)
    robot = robots.from_urdf(str(path))
    v = Viewer(robot)
    assert v.geometry_source == "stick"
    v.show([0.3])
    M = transforms(v)
    rod = M[f"{ROOT}/robot/link1"]
    assert np.linalg.norm(rod[:3, 1]) == pytest.approx(0.2)
    # joint 1 turns about y: the cylinder axis is the joint axis
    np.testing.assert_allclose(
        np.abs(M[f"{ROOT}/robot/joint1"][:3, 1]), [0, 1, 0], atol=POSE_TOL
    )


# --------------------------------------------------------------- animation
def test_play_samples_every_frame_and_ends_on_the_final_pose() -> None:
    robot = robots.models.ur5()
    q0, q1 = robot.random_q(0), robot.random_q(1)
    traj = SmoothMove(q0, q1, 1.03)
    v = Viewer(robot)
    frames = v.play(traj, fps=20)
    assert frames == 21 + 1  # t = 0, 0.05, ..., 1.0 (21 frames) and the end 1.03
    anim = next(c for c in v.commands() if c["type"] == "set_animation")
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    tool = clips[f"{ROOT}/robot/tool_frame"]
    assert tool["fps"] == 20
    tracks = {t["name"]: t["keys"] for t in tool["tracks"]}
    assert [k["time"] for k in tracks[".position"]][:3] == pytest.approx([0, 1, 2])
    assert tracks[".position"][-1]["time"] == pytest.approx(1.03 * 20)
    np.testing.assert_allclose(tracks[".position"][0]["value"], robot.fk(q0)[:3, 3])
    np.testing.assert_allclose(tracks[".position"][-1]["value"], robot.fk(q1)[:3, 3])
    # the quaternion reproduces the tool rotation (three.js order x, y, z, w)
    x, y, z, w = tracks[".quaternion"][-1]["value"]
    R = pin.Quaternion(w, x, y, z).toRotationMatrix()
    np.testing.assert_allclose(R, robot.fk(q1)[:3, :3], atol=1e-9)
    assert set(clips) == set(v.part_paths)
    # before the animation runs the robot stands at the start
    np.testing.assert_allclose(transforms(v)[f"{ROOT}/robot/tool_frame"], robot.fk(q0))


def test_play_accepts_references_that_sample_scalars_only() -> None:
    robot = robots.models.planar_2r()
    v = Viewer(robot)
    assert v.play(ScalarOnly([0, 0], [1, 1], 0.5), fps=10) == 6


@pytest.mark.parametrize(
    ("traj", "fps", "match"),
    [
        (object(), 30, "traj must have a duration"),
        (SmoothMove([0, 0], [1, 1], -1.0), 30, "traj.duration"),
        (SmoothMove([0, 0], [1, 1], 1.0), 0, "fps"),
        (SmoothMove([0, 0, 0], [1, 1, 1], 1.0), 30, r"traj.sample\(t\) must return q"),
        (SmoothMove([0, np.nan], [1, 1], 1.0), 30, "non-finite"),
    ],
)
def test_play_rejects_bad_input(traj: Any, fps: float, match: str) -> None:
    v = Viewer(robots.models.planar_2r())
    with pytest.raises(ArmtrackError, match=match):
        v.play(traj, fps=fps)


# ------------------------------------------------------------ paths, targets
def test_sigma_colours_run_from_red_at_threshold_to_green() -> None:
    rgb = sigma_colors([0.0, 0.01, 0.03, 0.05, 0.2], threshold=0.01, upper=0.05)
    np.testing.assert_allclose(rgb[0], [1, 0, 0])
    np.testing.assert_allclose(rgb[1], [1, 0, 0])
    np.testing.assert_allclose(rgb[2], [1, 1, 0])  # halfway: yellow
    np.testing.assert_allclose(rgb[3], [0, 1, 0])
    np.testing.assert_allclose(rgb[4], [0, 1, 0])


def test_draw_path_colours_vertices_by_value() -> None:
    v = Viewer(robots.models.ur5())
    pts = np.column_stack([np.linspace(0, 1, 5), np.zeros(5), np.ones(5)])
    rgb = v.draw_path(pts, values=[0.0, 0.1, 0.2, 0.3, 0.4], threshold=0.1, name="tcp")
    obj = objects(v)[f"{ROOT}/paths/tcp/line"]
    assert obj["object"]["type"] == "Line"
    attrs = obj["geometries"][0]["data"]["attributes"]
    pos = np.frombuffer(attrs["position"]["array"].data, dtype=np.float32).reshape(
        -1, 3
    )
    col = np.frombuffer(attrs["color"]["array"].data, dtype=np.float32).reshape(-1, 3)
    np.testing.assert_allclose(pos, pts, atol=1e-6)
    np.testing.assert_allclose(col, rgb, atol=1e-6)
    np.testing.assert_allclose(rgb[:2], [[1, 0, 0], [1, 0, 0]])
    np.testing.assert_allclose(rgb[-1], [0, 1, 0])


def test_add_target_places_a_frame_marker() -> None:
    robot = robots.models.ur5()
    v = Viewer(robot)
    T = robot.fk(robot.random_q(2))
    v.add_target(T, "pick")
    np.testing.assert_allclose(transforms(v)[f"{ROOT}/targets/pick"], T)
    assert f"{ROOT}/targets/pick/triad" in objects(v)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda v: v.show([0.0] * 5), "q must be a vector of length 6"),
        (lambda v: v.show([0, 0, np.nan, 0, 0, 0]), "q must be finite"),
        (lambda v: v.draw_path(np.zeros((4, 2))), r"points must be .*\(m, 3\)"),
        (lambda v: v.draw_path(np.zeros((1, 3))), "m >= 2"),
        (lambda v: v.draw_path(np.zeros((4, 3)), values=[1, 2]), "values must be"),
        (lambda v: v.draw_path(np.zeros((4, 3)), name="a/b"), "name must be"),
        (lambda v: v.add_target(np.ones((4, 4)), "x"), "T must be a rigid transform"),
        (lambda v: v.save_html("/nonexistent-dir-armtrack/x.html"), "does not exist"),
        (lambda v: v.save_html(42), "path must be a file path"),
    ],
)
def test_bad_input_raises_armtrack_errors_naming_the_argument(
    call: Any, match: str
) -> None:
    v = Viewer(robots.models.ur5())
    with pytest.raises(ArmtrackError, match=match):
        call(v)


def test_viewer_rejects_non_robots() -> None:
    with pytest.raises(ArmtrackError, match="robot must be a robots.Robot"):
        Viewer("ur5")  # type: ignore[arg-type]


def test_save_html_to_a_directory_is_rejected(tmp_path: Path) -> None:
    v = Viewer(robots.models.planar_2r())
    with pytest.raises(ArmtrackError, match="directory"):
        v.save_html(tmp_path)


# --------------------------------------------------------------------- HTML
def test_saved_html_is_self_contained_and_embeds_the_scene(tmp_path: Path) -> None:
    import umsgpack

    robot = robots.models.ur5()
    v = Viewer(robot)
    v.play(SmoothMove(robot.random_q(0), robot.random_q(1), 0.5), fps=10)
    out = v.save_html(tmp_path / "scene.html")
    assert out == str(tmp_path / "scene.html")
    html = Path(out).read_text(encoding="utf-8")
    js = Path(sys.modules["meshcat"].__file__).parent / "viewer/dist/main.min.js"
    assert js.read_text(encoding="utf-8") in html  # viewer inlined
    assert "<script src" not in html and "http://" not in html.split("</script>")[-1]
    blobs = re.findall(r'^\s*"([A-Za-z0-9+/=]{16,})",?$', html, flags=re.M)
    decoded = [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]
    expected = v.commands()
    assert [(d["type"], d["path"]) for d in decoded] == [
        (c["type"], c["path"]) for c in expected
    ]
    assert decoded[-1]["type"] == "set_animation"
    # an empty scene is just meshcat's grid: no commands
    assert not re.findall(r'^\s*"[A-Za-z0-9+/=]{16,}"', scene_html([]), flags=re.M)


# ------------------------------------------------------------------ sockets
def test_offline_viewer_opens_no_listening_socket(tmp_path: Path) -> None:
    listening = {inode for *_, inode in tcp_listeners("tcp") + tcp_listeners("tcp6")}
    before = listening_inodes() & listening
    v = Viewer(robots.models.ur5())
    v.play(SmoothMove(np.zeros(6), np.ones(6), 0.3))
    v.save_html(tmp_path / "x.html")
    listening = {inode for *_, inode in tcp_listeners("tcp") + tcp_listeners("tcp6")}
    assert listening_inodes() & listening == before
    assert v.url is None


def _other_ipv4() -> str | None:
    """A non-loopback IPv4 address of this machine, if it has one."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.connect(("192.0.2.1", 9))  # TEST-NET-1; UDP connect sends nothing
            addr = str(s.getsockname()[0])
        except OSError:
            return None
    return None if addr.startswith("127.") else addr


def test_live_server_binds_loopback_only_and_stops_on_close(
    capsys: pytest.CaptureFixture[str],
) -> None:
    robot = robots.models.ur5()
    with Viewer(robot, serve=True) as v:
        out = capsys.readouterr().out
        assert v.url is not None and v.url in out
        assert v.url.startswith("http://127.0.0.1:")
        pid = v.server_pid
        assert pid is not None
        owned = listening_inodes(pid)
        v4 = [(a, p) for a, p, ino in tcp_listeners("tcp") if ino in owned]
        v6 = [(a, p) for a, p, ino in tcp_listeners("tcp6") if ino in owned]
        assert len(v4) >= 2, f"expected web and zmq listeners, got {v4}"
        assert {a for a, _ in v4} == {"0100007F"}, f"not loopback-only: {v4}"
        assert v6 == []
        web_port = int(v.url.rsplit(":", 1)[1].split("/")[0])
        zmq_port = int(v.zmq_url.rsplit(":", 1)[1])
        assert {web_port, zmq_port} <= {p for _, p in v4}
        with urllib.request.urlopen(v.url, timeout=10) as resp:
            assert resp.status == 200
            assert b"MeshCat" in resp.read()
        other = _other_ipv4()
        if other is not None:
            with pytest.raises(OSError):
                socket.create_connection((other, web_port), timeout=2).close()
        v.show(robot.random_q(0))  # commands reach the server and are acknowledged
        v.play(SmoothMove(np.zeros(6), np.ones(6), 0.2), fps=10)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and os.path.exists(f"/proc/{pid}/stat"):
        with open(f"/proc/{pid}/stat") as fh:
            if fh.read().split()[2] == "Z":
                break
        time.sleep(0.05)
    ports = {p for _, p, _ in tcp_listeners("tcp")}
    assert web_port not in ports and zmq_port not in ports
