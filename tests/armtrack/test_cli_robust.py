"""The CLI on bad and unusual input: one line on stderr, an exit code, no traceback."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import robots
from armtrack.cli import MAX_MESSAGE, main
from planner import Trajectory, through
from robots import models


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    try:
        code = main(list(args))
    except SystemExit as stop:  # argparse's --help/--version/usage errors
        code = int(stop.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def _one_error_line(err: str) -> str:
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(capsys, "--version")
    assert code == 0 and out.strip() == f"armtrack {robots.__version__}"


def _waypoints(tmp_path: Path, text: str) -> str:
    path = tmp_path / "wp.csv"
    path.write_text(text)
    return str(path)


def test_plan_csv_output_holds_the_trajectory_samples(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    wp = _waypoints(tmp_path, "q1,q2\n0,0\n0.5,0.3\n-0.2,0.4\n")
    out = tmp_path / "traj.csv"
    code, _, err = _run(
        capsys,
        "plan",
        "planar_2r",
        "--waypoints",
        wp,
        "--out",
        str(out),
        "--rate",
        "200",
    )
    assert code == 0, err
    header = out.read_text().splitlines()[0].split(",")
    assert header == ["t", "q1", "q2", "qd1", "qd2", "qdd1", "qdd2"]
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    # an independent plan of the same waypoints sampled at the written times
    ref = through(models.planar_2r(), np.array([[0, 0], [0.5, 0.3], [-0.2, 0.4]]))
    assert data[-1, 0] == pytest.approx(ref.duration, abs=1e-12)
    assert np.all(np.diff(data[:, 0]) > 0)
    assert np.allclose(np.diff(data[:-1, 0]), 1 / 200)
    q, qd, qdd = ref.sample(data[:, 0])
    np.testing.assert_allclose(data[:, 1:3], q, atol=1e-12)
    np.testing.assert_allclose(data[:, 3:5], qd, atol=1e-12)
    np.testing.assert_allclose(data[:, 5:7], qdd, atol=1e-9)


def test_plan_json_output_and_npz_reload(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    wp = _waypoints(tmp_path, "0,0\n0.5,0.3\n")
    js, npz = tmp_path / "t.json", tmp_path / "t.npz"
    assert (
        _run(capsys, "plan", "planar_2r", "--waypoints", wp, "--out", str(js))[0] == 0
    )
    assert (
        _run(capsys, "plan", "planar_2r", "--waypoints", wp, "--out", str(npz))[0] == 0
    )
    doc = json.loads(js.read_text())
    traj = Trajectory.load(npz)
    assert doc["duration"] == pytest.approx(traj.duration, abs=1e-12)
    q, _, _ = traj.sample(np.array(doc["t"]))
    np.testing.assert_allclose(np.array(doc["q"]), q, atol=1e-12)


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (
            ["plan", "ur5", "--waypoints", "{wp_empty}", "--out", "{tmp}/x.npz"],
            "holds no waypoints",
        ),
        (
            ["plan", "ur5", "--waypoints", "{wp_header_only}", "--out", "{tmp}/x.npz"],
            "holds no waypoints",
        ),
        (
            ["plan", "planar_2r", "--waypoints", "{wp}", "--out", "{tmp}/x.txt"],
            "--out must end in .npz",
        ),
        (
            [
                "plan",
                "planar_2r",
                "--waypoints",
                "{wp}",
                "--out",
                "{tmp}/x.csv",
                "--rate",
                "0",
            ],
            "--rate must be within",
        ),
        (
            ["plan", "planar_2r", "--waypoints", "{wp}", "--out", "{tmp}/nodir/x.npz"],
            "does not exist",
        ),
        (["demo", "--out", ""], "--out must name a directory"),
        (["demo", "--out", "{tmp}/file.md"], "is an existing file"),
        (["demo", "--out", "/proc/armtrack-x"], "cannot create the directory"),
        (["info", "x" * 5000], "error"),
        (["derive", "{urdf}"], "derive needs a DH robot or a Lagrangian model"),
    ],
)
def test_errors_are_one_short_line_without_traceback(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], fragment: str
) -> None:
    (tmp_path / "file.md").write_text("keep me")
    urdf = tmp_path / "r.urdf"
    models.planar_2r().to_urdf(str(urdf))
    subs = {
        "{tmp}": str(tmp_path),
        "{wp_empty}": _waypoints(tmp_path, ""),
        "{urdf}": str(urdf),
    }
    (tmp_path / "h.csv").write_text("a,b,c,d,e,f\n")
    subs["{wp_header_only}"] = str(tmp_path / "h.csv")
    (tmp_path / "ok.csv").write_text("0,0\n0.5,0.3\n")
    subs["{wp}"] = str(tmp_path / "ok.csv")
    argv = []
    for a in args:
        for k, v in subs.items():
            a = a.replace(k, v)
        argv.append(a)
    code, _, err = _run(capsys, *argv)
    assert code == 2
    line = _one_error_line(err)
    assert fragment in line
    assert len(line) <= MAX_MESSAGE
    assert (tmp_path / "file.md").read_text() == "keep me"


def test_derive_prints_readable_equations_for_dh_and_lagrangian_models(
    capsys: pytest.CaptureFixture[str],
) -> None:
    import sympy as sp

    code, out, _ = _run(capsys, "derive", "planar_2r")
    assert code == 0 and "EquationsOfMotion(" not in out
    # D[2,2] of the planar 2R is I2 + m2 lc2² (Spong 7.3), numerically here
    r = models.planar_2r()
    d22 = float(sp.sympify(out.split("D[2,2] = ")[1].splitlines()[0]))
    assert d22 == pytest.approx(r.mass_matrix(np.zeros(2))[1, 1], rel=1e-12)
    for name in ("remote_2link", "five_bar"):
        code, out, err = _run(capsys, "derive", name)
        assert code == 0, err
        model = getattr(models, name)()
        defaults = dict(model.params)  # the model's parameter values by name
        expr = sp.sympify(out.split("D[1,2] = ")[1].splitlines()[0])
        q = np.array([0.3, -0.4])
        values = {s: defaults[s.name] for s in expr.free_symbols if s.name in defaults}
        coords = sorted(expr.free_symbols - set(values), key=lambda s: s.name)
        values.update({s: q[k] for k, s in enumerate(coords)})
        expected = model.mass_matrix(q)[0, 1]
        assert float(expr.subs(values)) == pytest.approx(expected, rel=1e-12)


def test_info_of_a_dynamics_only_model_prints_d_and_g(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, err = _run(capsys, "info", "remote_2link")
    assert code == 0, err
    model = models.remote_2link()
    row = [float(v) for v in out.split("=\n")[1].splitlines()[0].split()]
    np.testing.assert_allclose(row, model.mass_matrix(np.zeros(2))[0], rtol=1e-3)


def test_unexpected_failures_are_one_line_with_exit_code_3(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import armtrack.cli as cli

    def boom(_: object) -> int:
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(cli, "cmd_info", boom)
    code, _, err = _run(capsys, "info", "ur5")
    assert code == 3
    assert _one_error_line(err) == "armtrack: internal error (RuntimeError): boom"
