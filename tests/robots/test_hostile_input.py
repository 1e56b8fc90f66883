"""Huge, non-finite and hostile inputs to DH tables and description files (issue 15).

Each case either returns the correct answer (checked against an independent
oracle) or raises an ArmtrackError naming the argument, at the point of the
mistake — never NaN, OverflowError, a crash or minutes of work.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from robots import ArmtrackError, DHLink, from_dh, from_file, models, perturb
from robots import dh_checks as dh_module
from robots.dh import dh_standard
from robots.robot import MAX_JOINTS, MAX_NAME_LENGTH
from robots.safe_yaml import MAX_BYTES, MAX_NODES, expanded_size

INF = math.inf
HUGE_INT = 10**400  # beyond the float range


# ------------------------------------------------------------------ DH rows
@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"qlim": (INF, INF)}, "qlim"),
        ({"qlim": (-INF, INF)}, "qlim"),
        ({"qlim": (-1.0, INF)}, "qlim"),
        ({"qlim": (-INF, INF), "joint": "prismatic"}, "qlim"),
        ({"qlim": (0.0, INF), "joint": "prismatic"}, "qlim"),
        ({"qlim": (math.nan, 1.0)}, "qlim"),
        ({"qlim": (-1e5, 1e5)}, "qlim"),  # revolute: |q| <= MAX_ANGLE rad
        ({"a": 1e308}, "a"),
        ({"d": -1e300}, "d"),
        ({"alpha": 1e200}, "alpha"),
        ({"offset": 1e10, "joint": "prismatic"}, "offset"),
        ({"mass": 1e300}, "mass"),
        ({"inertia": [1e308] * 3}, "inertia"),
        ({"inertia": [[1e300, 0, 0], [0, 1, 0], [0, 0, 1]]}, "inertia"),
        ({"com": (1e300, 0, 0)}, "com"),
        ({"com": (0, 0)}, "com"),
        ({"gear_ratio": 1e200}, "gear_ratio"),
        ({"motor_inertia": 1e300}, "motor_inertia"),
        ({"vlim": 1e300}, "vlim"),
        ({"tau_lim": INF}, "tau_lim"),
        ({"a": HUGE_INT}, "a"),
        ({"mass": HUGE_INT}, "mass"),
        ({"qlim": (0, HUGE_INT)}, "qlim"),
        ({"com": (HUGE_INT, 0, 0)}, "com"),
        ({"inertia": [HUGE_INT, 1, 1]}, "inertia"),
        ({"vlim": HUGE_INT}, "vlim"),
        ({"gear_ratio": HUGE_INT}, "gear_ratio"),
    ],
)
def test_dh_rows_out_of_bounds_are_refused_naming_the_field(kwargs, field):
    args = {"a": 0.5, "alpha": 0.0, "d": 0.0, **kwargs}
    with pytest.raises(ArmtrackError, match=field) as info:
        DHLink(**args)
    assert info.value.argument == field


def test_unlimited_joints_are_written_as_none():
    link = DHLink(0.5, 0.0, 0.0)
    robot = from_dh([link, DHLink(0.0, 0.0, 0.0, joint="prismatic")])
    assert link.qlim is None and link.theta == 0.0
    np.testing.assert_array_equal(robot.qlim, [[-INF, INF], [-INF, INF]])


def _extreme_row(joint):
    b = dh_module
    return DHLink(
        b.MAX_LENGTH,
        b.MAX_ANGLE,
        -b.MAX_LENGTH,
        b.MAX_ANGLE,
        joint,
        offset=b.MAX_ANGLE if joint == "revolute" else b.MAX_LENGTH,
        mass=b.MAX_MASS,
        com=(b.MAX_LENGTH, -b.MAX_LENGTH, b.MAX_LENGTH),
        inertia=[b.MAX_INERTIA] * 3,
        motor_inertia=b.MAX_INERTIA,
        gear_ratio=b.MAX_GEAR_RATIO,
        vlim=b.MAX_LIMIT,
    )


@pytest.mark.parametrize("joints", ["RRRRRR", "PPRRPR", "PPPPPP"])
def test_rows_at_the_bounds_give_finite_dynamics(joints):
    # the bounds are tight enough: the most extreme accepted table has finite D,
    # C, g and tau at finite states of moderate size
    kinds = {"R": "revolute", "P": "prismatic"}
    robot = from_dh([_extreme_row(kinds[c]) for c in joints])
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(-3, 3, robot.n)
        qd, qdd = rng.normal(size=robot.n), rng.normal(size=robot.n)
        for value in (
            robot.mass_matrix(q),
            robot.coriolis(q, qd),
            robot.gravity(q),
            robot.inverse_dynamics(q, qd, qdd),
            robot.fk(q),
        ):
            assert np.isfinite(value).all()


@pytest.mark.parametrize(
    "factor",
    [1e300, 1e7, 1e-7, 1e-300, HUGE_INT],
    ids=["1e300", "1e7", "1e-7", "1e-300", "int"],
)
def test_perturb_refuses_factors_that_would_overflow(factor):
    with pytest.raises(ArmtrackError, match="mass") as info:
        perturb(models.ur5(), factor)
    assert info.value.argument == "mass"


def test_perturb_at_the_largest_factor_stays_finite_and_exact():
    robot = models.ur5()
    q = robot.random_q(1)
    heavy = perturb(robot, 1e6)
    np.testing.assert_allclose(
        heavy.mass_matrix(q), 1e6 * robot.mass_matrix(q), rtol=1e-12
    )


@pytest.mark.parametrize("name", ["remote_2link", "five_bar"])
def test_perturb_bounds_the_lagrangian_models_too(name):
    with pytest.raises(ArmtrackError, match="mass"):
        perturb(models.CATALOG[name](), 1e300)


# ------------------------------------------------------------- huge ints
@pytest.mark.parametrize(
    "call",
    [
        lambda r: r.fk([HUGE_INT] * 6),
        lambda r: r.fk_all([0, 0, HUGE_INT, 0, 0, 0]),
        lambda r: r.jacobian([HUGE_INT] * 6),
        lambda r: r.mass_matrix([HUGE_INT] * 6),
        lambda r: r.gravity([0, 0, 0, 0, 0, HUGE_INT]),
        lambda r: r.inverse_dynamics([0] * 6, [HUGE_INT] * 6, [0] * 6),
        lambda r: r.forward_dynamics([0] * 6, [0] * 6, [HUGE_INT] * 6),
        lambda r: r.coriolis([0] * 6, [HUGE_INT] * 6),
    ],
)
def test_python_ints_beyond_float_range_are_armtrack_errors(call):
    with pytest.raises(ArmtrackError, match="too large for a float"):
        call(models.ur5())


# ------------------------------------------------------------ chain size
def test_chains_longer_than_max_joints_are_refused_before_pinocchio():
    rows = [DHLink(0.01, 0.0, 0.0)] * (MAX_JOINTS + 1)
    with pytest.raises(ArmtrackError, match="MAX_JOINTS") as info:
        from_dh(rows)
    assert info.value.argument == "links"


def test_a_chain_of_max_joints_matches_the_product_of_dh_transforms():
    rows = [DHLink(0.01, 0.1 * (i % 3), 0.002, 0.05) for i in range(MAX_JOINTS)]
    robot = from_dh(rows)
    q = np.random.default_rng(2).uniform(-1, 1, MAX_JOINTS)
    T = np.eye(4)
    for L, qi in zip(rows, q, strict=True):
        T = T @ dh_standard(L.a, L.alpha, L.d, L.theta + qi)
    np.testing.assert_allclose(robot.fk(q), T, atol=1e-10)


def test_robot_names_are_bounded():
    with pytest.raises(ArmtrackError, match="at most 200 characters") as info:
        from_dh([DHLink(1, 0, 0)], name="x" * 10**6)
    assert info.value.argument == "name"
    assert len(str(info.value)) < 300
    assert from_dh([DHLink(1, 0, 0)], name="y" * MAX_NAME_LENGTH).name.startswith("y")


# ----------------------------------------------------- default_q, task_rows
TWO = [DHLink(1.0, 0, 0, qlim=(-1.0, 1.0)), DHLink(1.0, 0, 0)]


@pytest.mark.parametrize(
    ("kwargs", "argument", "match"),
    [
        ({"default_q": [0.0]}, "default_q", "length 2"),
        ({"default_q": [0.0, 0.0, 0.0]}, "default_q", "length 2"),
        ({"default_q": [math.nan, 0.0]}, "default_q", "finite"),
        ({"default_q": [0.0, INF]}, "default_q", "finite"),
        ({"default_q": [1.5, 0.0]}, "default_q", r"joint 1 \(index 0\)"),
        ({"default_q": "zero"}, "default_q", "vector"),
        ({"task_rows": [-1]}, "task_rows", "0..5"),
        ({"task_rows": [0, 6]}, "task_rows", "0..5"),
        ({"task_rows": [0, 0]}, "task_rows", "distinct"),
        ({"task_rows": []}, "task_rows", "non-empty"),
        ({"task_rows": [True]}, "task_rows", "integers"),
        ({"task_rows": [0.5]}, "task_rows", "integers"),
        ({"task_rows": "01"}, "task_rows", "sequence"),
        ({"task_rows": 3}, "task_rows", "sequence"),
    ],
)
def test_default_q_and_task_rows_are_validated(kwargs, argument, match):
    with pytest.raises(ArmtrackError, match=match) as info:
        from_dh(TWO, **kwargs)
    assert info.value.argument == argument


def test_valid_default_q_and_task_rows_are_kept():
    robot = from_dh(TWO, default_q=[0.5, 3.0], task_rows=[1, 0])
    np.testing.assert_array_equal(robot.default_q, [0.5, 3.0])
    assert robot.task_rows == (1, 0)
    # the task rows select the Jacobian rows the singularity measures use
    q = np.array([0.3, 0.4])
    s = np.linalg.svd(robot.jacobian(q)[[1, 0]], compute_uv=False)
    assert robot.singularity(q).sigma_min == pytest.approx(s[-1], rel=1e-12)


# ------------------------------------------------------ description files
ROW = "  - {a: 1.0, alpha: 0, d: 0}\n"


def _file(tmp_path, text, name="r.yaml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _bomb(levels=8, width=9):
    lines = ["l0: &l0 [" + ", ".join(["x"] * width) + "]"]
    for i in range(1, levels + 1):
        lines.append(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * width) + "]")
    return "\n".join(lines) + "\nlinks:\n" + ROW


def test_an_alias_bomb_is_refused_before_it_is_expanded(tmp_path):
    text = _bomb()
    assert len(text) < 1000
    with pytest.raises(ArmtrackError, match=f"more than {MAX_NODES} nodes"):
        from_file(_file(tmp_path, text))


def test_expanded_size_counts_every_alias_use():
    import yaml

    node = yaml.compose("a: &x [1, 2, 3]\nb: [*x, *x]\n")
    # mapping + 2 keys + list(3 scalars) + list of 2 aliases of the 4-node list
    assert expanded_size(node, 10**6) == 1 + 2 + 4 + (1 + 2 * 4)
    bomb = yaml.compose(_bomb(levels=3, width=4))
    assert expanded_size(bomb, 10**9) == _expanded_oracle(
        yaml.safe_load(_bomb(levels=3, width=4))
    )


def _expanded_oracle(data):
    """Nodes of the loaded (fully expanded) Python structure, counted naively."""
    if isinstance(data, dict):
        return 1 + sum(
            _expanded_oracle(k) + _expanded_oracle(v) for k, v in data.items()
        )
    if isinstance(data, list):
        return 1 + sum(_expanded_oracle(x) for x in data)
    return 1


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("a: &a [1, *a]\nlinks:\n" + ROW, "recursive alias"),
        ("x: " + "[" * 40 + "]" * 40 + "\nlinks:\n" + ROW, "deeper than 32"),
        ("name: " + "n" * 5000 + "\nlinks:\n" + ROW, "at most 200 characters"),
        ("name: [1, 2]\nlinks:\n" + ROW, "name must be a string"),
        ("links:\n  - {a: 1:30, alpha: 0, d: 0}\n", r"links\[0\]\.a: .*'1:30'"),
        ("links:\n  - {a: 1" + "0" * 400 + ", alpha: 0, d: 0}\n", "too large"),
        ("links:\n" + ROW + "default_q: [0, 0]\n", "default_q must be a vector"),
        ("links:\n" + ROW + "default_q: [.nan]\n", "default_q must be finite"),
        ("links:\n" + ROW + "task_rows: [-1]\n", "task_rows entries must be 0..5"),
        ("links:\n" + ROW * (MAX_JOINTS + 1), "at most MAX_JOINTS = 128"),
        ("k" * 300 + ": 1\nlinks:\n" + ROW, r"unknown key.*\(3\d\d characters\)"),
    ],
)
def test_hostile_description_files_are_refused_with_short_messages(
    tmp_path, text, match
):
    with pytest.raises(ArmtrackError, match=match) as info:
        from_file(_file(tmp_path, text))
    assert len(str(info.value)) < 600


def test_a_file_over_the_size_bound_is_refused_unread(tmp_path):
    path = _file(tmp_path, "links:\n" + ROW + "#" * (MAX_BYTES + 10) + "\n")
    with pytest.raises(ArmtrackError, match=f"at most {MAX_BYTES} bytes"):
        from_file(path)


def test_yaml_1_2_numbers_and_an_omitted_theta(tmp_path):
    robot = from_file(
        _file(
            tmp_path,
            "links:\n  - {a: 1e3, alpha: 0, d: 012}\n  - {a: .5e0, alpha: 0, d: 0}\n",
        )
    )
    assert robot.links[0].a == 1000.0 and robot.links[0].d == 12.0
    assert robot.links[0].theta == 0.0
    q = np.array([0.3, -0.2])
    T = dh_standard(1000.0, 0, 12.0, 0.3) @ dh_standard(0.5, 0, 0, -0.2)
    np.testing.assert_allclose(robot.fk(q), T, atol=1e-9)


@pytest.mark.parametrize(
    ("row", "match"),
    [
        ("{a: 1, alpha: 0, d: 0, qlim: [100, 90]}", "min 100 deg > max 90 deg"),
        (
            "{a: 1, alpha: 0, d: 0, qlim: [-90, .inf]}",
            r"\|value\| <= .* deg, got inf deg",
        ),
        ("{a: 1, alpha: 1e9, d: 0}", "got 1e\\+09 deg"),
        ("{a: 1, alpha: 0, d: 0, vlim: 1e20}", "got 1e\\+20 deg"),
        ("{a: 1, alpha: 0, d: 0, theta: x}", "must be a number in deg"),
    ],
)
def test_degree_files_quote_degrees_in_errors(tmp_path, row, match):
    path = _file(tmp_path, f"angle_unit: deg\nlinks:\n  - {row}\n")
    with pytest.raises(ArmtrackError, match=match) as info:
        from_file(path)
    assert "rad" not in str(info.value).split(":")[-1]


def test_degree_files_convert_qlim_exactly(tmp_path):
    path = _file(
        tmp_path,
        "angle_unit: deg\nlinks:\n  - {a: 1, alpha: 90, d: 0, qlim: [-90, 45]}\n",
    )
    robot = from_file(path)
    np.testing.assert_allclose(robot.qlim[0], [-np.pi / 2, np.pi / 4], rtol=1e-15)
    assert robot.links[0].alpha == pytest.approx(np.pi / 2, rel=1e-15)


def test_a_robot_from_a_file_pickles(tmp_path):
    robot = from_file(_file(tmp_path, "links:\n" + ROW + ROW))
    clone = pickle.loads(pickle.dumps(robot))
    q = np.array([0.1, 0.2])
    np.testing.assert_array_equal(clone.fk(q), robot.fk(q))
