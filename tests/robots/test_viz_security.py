"""robots.viz against hostile surroundings: the server child, mesh paths, writers."""

from __future__ import annotations

import base64
import urllib.request
from pathlib import Path

import pytest

import robots
from robots import ArmtrackError
from robots.viz import Viewer
from tests.support.viz import STL, mesh_urdf

SECRET = STL.replace("solid tri", "solid SECRET_MARKER_7f3a")


def _embedded(v: Viewer) -> bytes:
    """Everything the saved page embeds, decoded from its base64 commands."""
    html = v.html()
    out = b""
    for chunk in html.split('"'):
        if len(chunk) > 40 and set(chunk) <= set(
            "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/="
        ):
            out += base64.b64decode(chunk)
    return out


def test_server_child_does_not_import_modules_from_the_working_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    marker = tmp_path / "ran"
    (tmp_path / "tornado.py").write_text(
        f"open({str(marker)!r}, 'w').write('x')\nraise SystemExit(3)\n"
    )
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    with Viewer(robots.models.planar_2r(), serve=True) as v:
        assert v.url is not None
        with urllib.request.urlopen(v.url, timeout=10) as resp:
            assert resp.status == 200
        v.show([0.1, 0.2])
    assert not marker.exists()


def test_show_and_save_after_close_work_offline_and_url_is_none(
    tmp_path: Path,
) -> None:
    v = Viewer(robots.models.planar_2r(), serve=True)
    assert v.url is not None
    v.close()
    assert v.url is None and v.zmq_url is None and v.server_pid is None
    v.show([0.3, -0.2])
    v.close()  # idempotent
    out = v.save_html(tmp_path / "after.html")
    assert Path(out).read_text().count("MeshCat") >= 1


@pytest.mark.parametrize("form", ["relative", "absolute", "file_uri"])
def test_meshes_outside_the_urdf_folder_are_not_embedded(
    tmp_path: Path, form: str
) -> None:
    secret = tmp_path / "secret" / "private.stl"
    secret.parent.mkdir()
    secret.write_text(SECRET)
    folder = tmp_path / "robot"
    folder.mkdir()
    (folder / "tri.stl").write_text(STL)
    uri = {
        "relative": "../secret/private.stl",
        "absolute": str(secret),
        "file_uri": f"file://{secret}",
    }[form]
    path = mesh_urdf(folder, ["tri.stl", uri])
    robot = robots.from_urdf(str(path))
    with pytest.warns(UserWarning, match="outside the URDF's folder"):
        v = Viewer(robot)
    data = _embedded(v)
    assert b"SECRET_MARKER_7f3a" not in data
    assert b"solid tri" in data  # the mesh inside the folder is embedded


def test_a_symlink_inside_the_folder_pointing_outside_is_not_followed(
    tmp_path: Path,
) -> None:
    secret = tmp_path / "secret.stl"
    secret.write_text(SECRET)
    folder = tmp_path / "robot"
    folder.mkdir()
    (folder / "link.stl").symlink_to(secret)
    (folder / "tri.stl").write_text(STL)
    robot = robots.from_urdf(str(mesh_urdf(folder, ["tri.stl", "link.stl"])))
    with pytest.warns(UserWarning, match="outside"):
        v = Viewer(robot)
    assert b"SECRET_MARKER_7f3a" not in _embedded(v)


def test_meshes_in_given_package_dirs_are_embedded(tmp_path: Path) -> None:
    pkg = tmp_path / "pkgs" / "arm_description" / "meshes"
    pkg.mkdir(parents=True)
    (pkg / "part.stl").write_text(SECRET)
    folder = tmp_path / "robot"
    path = mesh_urdf(folder, ["package://arm_description/meshes/part.stl"])
    robot = robots.from_urdf(str(path))
    with pytest.warns(UserWarning, match="not found"):
        Viewer(robot)  # no package_dirs: the package cannot be resolved
    v = Viewer(robot, package_dirs=[str(tmp_path / "pkgs")])
    assert b"SECRET_MARKER_7f3a" in _embedded(v)


def test_ros_layout_package_uri_resolves_in_its_own_package(tmp_path: Path) -> None:
    root = tmp_path / "arm_description"
    (root / "meshes").mkdir(parents=True)
    (root / "meshes" / "part.stl").write_text(STL)
    path = mesh_urdf(root / "urdf", ["package://arm_description/meshes/part.stl"])
    v = Viewer(robots.from_urdf(str(path)))
    assert v.geometry_source == "urdf"
    assert b"solid tri" in _embedded(v)


@pytest.mark.parametrize(
    "target",
    ["/dev/full", "nul\0byte.html", "x" * 300 + ".html", "/proc/armtrack.html"],
)
def test_save_html_failures_are_named_errors(tmp_path: Path, target: str) -> None:
    v = Viewer(robots.models.planar_2r())
    path = target if target.startswith("/") else str(tmp_path / target)
    with pytest.raises(ArmtrackError, match="path"):
        v.save_html(path)


def test_save_html_to_a_bytes_path_writes_that_file(tmp_path: Path) -> None:
    v = Viewer(robots.models.planar_2r())
    out = v.save_html(bytes(tmp_path / "out.html"))
    assert [p.name for p in tmp_path.iterdir()] == ["out.html"]
    assert out == str(tmp_path / "out.html")
