"""Robot description files: every catalog robot round-trips; bad files name row/field."""

from __future__ import annotations

import numpy as np
import pytest

from robots import ArmtrackError, models
from robots.description import from_file, resolve_robot, to_file
from tests.support.arms import SERIAL_MODELS, random_states


def _same_robot(a, b):
    assert a.n == b.n and a.joint_types == b.joint_types
    np.testing.assert_allclose(a.qlim, b.qlim)
    np.testing.assert_allclose(a.vlim, b.vlim)
    np.testing.assert_allclose(a.tau_lim, b.tau_lim)
    np.testing.assert_allclose(a.alim, b.alim)
    for q, qd in random_states(a, count=3, seed=0):
        np.testing.assert_allclose(a.fk(q), b.fk(q), atol=1e-12)
        np.testing.assert_allclose(a.mass_matrix(q), b.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(a.coriolis(q, qd), b.coriolis(q, qd), atol=1e-12)
        np.testing.assert_allclose(a.gravity(q), b.gravity(q), atol=1e-12)


@pytest.mark.parametrize("name", SERIAL_MODELS)
def test_round_trip_through_a_file(name, tmp_path):
    robot = models.CATALOG[name]()
    path = to_file(robot, tmp_path / "r.yaml")
    _same_robot(from_file(path), robot)


def test_degrees_are_converted(tmp_path):
    path = tmp_path / "deg.yaml"
    path.write_text(
        "name: d\nangle_unit: deg\nlinks:\n"
        "  - {a: 1.0, alpha: 90, d: 0, theta: 30, qlim: [-90, 90], vlim: 180}\n"
    )
    robot = from_file(path)
    np.testing.assert_allclose(robot.links[0].alpha, np.pi / 2)
    np.testing.assert_allclose(robot.links[0].theta, np.pi / 6)
    np.testing.assert_allclose(robot.qlim[0], [-np.pi / 2, np.pi / 2])
    np.testing.assert_allclose(robot.vlim[0], np.pi)


@pytest.mark.parametrize(
    "text, match",
    [
        ("links: [\n", "not valid YAML"),
        ("- 1\n- 2\n", "top level must be a mapping"),
        ("name: x\nlinkz: []\n", r"unknown key\(s\) \['linkz'\]"),
        ("name: x\nlinks: []\n", "links must be a non-empty list"),
        (
            "links:\n  - {a: 0, alpha: 0}\n",
            r"links\[0\]: missing field\(s\) \['d'\]",
        ),
        (
            "links:\n  - {a: 0, alpha: 0, d: 0, theta: 0, mas: 1}\n",
            r"links\[0\]: unknown field",
        ),
        (
            "links:\n  - {a: 0, alpha: 0, d: 0, theta: 0}\n  - {a: 0, alpha: 0, d: 0, theta: 0, mass: -2}\n",
            r"links\[1\]\.mass: DHLink.mass must be >= 0",
        ),
        (
            "links:\n  - {a: 0, alpha: 0, d: 0, theta: 0, joint: ball}\n",
            r"links\[0\]\.joint: .*'revolute' or 'prismatic'",
        ),
        (
            "links:\n  - {a: 0, alpha: 0, d: 0, theta: 0, inertia: [[1, 2, 0], [0, 1, 0], [0, 0, 1]]}\n",
            r"links\[0\]\.inertia: .*symmetric",
        ),
        (
            "links:\n  - {a: 0, alpha: x, d: 0, theta: 0}\n",
            r"links\[0\]\.alpha: DHLink.alpha must be a real number",
        ),
        (
            "angle_unit: grad\nlinks:\n  - {a: 0, alpha: 0, d: 0, theta: 0}\n",
            "angle_unit must be",
        ),
        (
            "links:\n  - {a: 0, alpha: 0, d: 0, theta: 0}\ngravity: [0, 0]\n",
            "gravity must be a vector of length 3",
        ),
        ("!!python/object/apply:os.system ['echo hi']\n", "not valid YAML"),
    ],
)
def test_malformed_files_raise_naming_file_row_and_field(text, match, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ArmtrackError, match=match) as info:
        from_file(path)
    assert str(path) in str(info.value)


def test_resolve_robot_by_name_file_or_error(tmp_path):
    assert resolve_robot("ur5").name == "ur5"
    path = to_file(models.planar_2r(), tmp_path / "p.yaml")
    assert resolve_robot(str(path)).n == 2
    urdf = tmp_path / "p.urdf"
    models.planar_2r().to_urdf(str(urdf))
    with pytest.warns(UserWarning, match="derived"):  # URDFs carry no alim/jlim
        assert resolve_robot(str(urdf)).n == 2
    with pytest.raises(ArmtrackError, match="neither a catalog name"):
        resolve_robot("nonexistent_bot")
    with pytest.raises(ArmtrackError, match="no such description file"):
        from_file(tmp_path / "missing.yaml")
