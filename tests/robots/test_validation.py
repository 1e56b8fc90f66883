"""Bad input to the robots core raises ArmtrackError naming the argument."""

from __future__ import annotations

import numpy as np
import pytest

from robots import ArmtrackError, DHLink, from_dh, models


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(joint="spherical"), "joint must be 'revolute' or 'prismatic'"),
        (dict(a=float("nan")), "DHLink.a .*finite"),
        (dict(alpha="x"), "DHLink.alpha .*real number"),
        (dict(mass=-1.0), "DHLink.mass must be >= 0"),
        (dict(mass=float("nan")), "DHLink.mass .*finite"),
        (
            dict(inertia=[[1, 2, 0], [0, 1, 0], [0, 0, 1]]),
            "DHLink.inertia must be symmetric",
        ),
        (dict(inertia=np.diag([1.0, -1.0, 1.0])), "positive semi-definite"),
        (dict(inertia=np.ones((2, 2))), "3x3 matrix"),
        (dict(com=(0, 0)), "DHLink.com must be 3 finite numbers"),
        (dict(qlim=(1.0, -1.0)), "DHLink.qlim must have min <= max"),
        (dict(qlim=(0.0, float("nan"))), "DHLink.qlim"),
        (dict(vlim=0.0), "DHLink.vlim must be > 0"),
        (dict(tau_lim=-5.0), "DHLink.tau_lim must be > 0"),
        (dict(gear_ratio=0.0), "DHLink.gear_ratio must be > 0"),
        (dict(motor_inertia=-1e-4), "DHLink.motor_inertia must be >= 0"),
    ],
)
def test_bad_dh_link_raises(kwargs, match):
    base = dict(a=0.1, alpha=0.0, d=0.0, theta=0.0)
    base.update(kwargs)
    with pytest.raises(ArmtrackError, match=match):
        DHLink(**base)


def test_bad_tables_and_options_raise():
    with pytest.raises(ArmtrackError, match="at least one DHLink"):
        from_dh([])
    with pytest.raises(ArmtrackError, match=r"links\[1\] must be a DHLink"):
        from_dh([DHLink(0.1, 0, 0, 0), (0.1, 0, 0, 0)])
    with pytest.raises(
        ArmtrackError, match="convention must be 'standard' or 'modified'"
    ):
        from_dh([DHLink(0.1, 0, 0, 0)], convention="craig")
    with pytest.raises(ArmtrackError, match="gravity must be a vector of length 3"):
        from_dh([DHLink(0.1, 0, 0, 0)], gravity=(0, -9.81))
    with pytest.raises(ArmtrackError, match="base must be a rigid transform"):
        from_dh([DHLink(0.1, 0, 0, 0)], base=2 * np.eye(4))
    with pytest.raises(ArmtrackError, match="tool must be an array of shape"):
        from_dh([DHLink(0.1, 0, 0, 0)], tool=np.eye(3))


@pytest.mark.parametrize(
    "method, args, match",
    [
        ("fk", ([0.0] * 5,), "q must be a vector of length 6"),
        ("fk", ([0.0, 0, 0, float("nan"), 0, 0],), "q must be finite.*index 3"),
        ("jacobian", ([0.0, 0, 0, float("inf"), 0, 0],), "q must be finite"),
        ("jacobian", ("abcdef",), "q must be a vector of length 6"),
        ("mass_matrix", (np.zeros((6, 1)),), "q must be a vector of length 6"),
        ("coriolis", (np.zeros(6), np.zeros(7)), "qd must be a vector of length 6"),
        ("gravity", (None,), "q must be"),
        (
            "inverse_dynamics",
            (np.zeros(6), np.zeros(6), [np.nan] * 6),
            "qdd must be finite",
        ),
        (
            "forward_dynamics",
            (np.zeros(6), np.zeros(6), np.zeros(3)),
            "tau must be a vector",
        ),
        ("christoffel", ([["a"] * 6],), "q must be"),
        ("singularity", (np.zeros(2),), "q must be a vector of length 6"),
    ],
)
def test_robot_methods_reject_bad_vectors(method, args, match):
    robot = models.ur5()
    with pytest.raises(ArmtrackError, match=match):
        getattr(robot, method)(*args)


def test_armtrack_error_is_a_value_error():
    with pytest.raises(ValueError):
        models.ur5().fk([1, 2])


def test_catalog_parameters_are_validated():
    with pytest.raises(ArmtrackError, match="l1 must be > 0"):
        models.planar_2r(l1=-1.0)
    with pytest.raises(ArmtrackError, match="m2 must be a real number"):
        models.cartesian_ppp(m2="heavy")
    with pytest.raises(ArmtrackError, match="a2 must be finite"):
        models.elbow_6dof(a2=float("inf"))


def test_integer_and_list_inputs_are_accepted():
    robot = models.planar_2r()
    np.testing.assert_allclose(robot.fk([0, 0]), robot.fk(np.zeros(2)))
    np.testing.assert_allclose(robot.fk((1, 2)), robot.fk(np.array([1.0, 2.0])))


@pytest.mark.parametrize(
    ("q", "what"),
    [
        (np.ones(6, dtype=bool), "booleans"),
        ([True, False, True, False, True, False], "booleans"),
        (np.array(["0.1"] * 6), "strings"),
        (np.array(["2020-01-01"] * 6, dtype="datetime64[D]"), "dates"),
        (np.arange(6).astype("timedelta64[s]"), "time differences"),
    ],
)
@pytest.mark.parametrize("call", ["fk", "jacobian", "mass_matrix", "gravity"])
def test_non_numeric_joint_vectors_are_refused_not_cast(q, what, call):
    robot = models.ur5()
    with pytest.raises(ArmtrackError, match=f"q must be .* real numbers, got {what}"):
        getattr(robot, call)(q)


def test_integer_and_float32_joint_vectors_are_numbers():
    robot = models.ur5()
    np.testing.assert_allclose(robot.fk(np.arange(6)), robot.fk(np.arange(6.0)))
    q32 = np.linspace(-1, 1, 6).astype(np.float32)
    np.testing.assert_allclose(robot.fk(q32), robot.fk(q32.astype(float)))


@pytest.mark.parametrize(
    "x, minimum",
    [(True, 0), (np.bool_(True), 0), (3.0, 1), ("3", 1), (None, 1), (0, 1), (1, 2)],
)
def test_as_count_refuses_non_integers_and_small_values(x, minimum):
    from robots.validation import as_count

    with pytest.raises(ArmtrackError, match=rf"reps must be an integer >= {minimum}"):
        as_count(x, "reps", minimum=minimum)


def test_as_count_returns_python_ints():
    from robots.validation import as_count

    for x in (1, np.int64(7), np.uint8(2), 10**30):
        out = as_count(x, "reps")
        assert type(out) is int and out == int(x)


@pytest.mark.parametrize("n", [True, 2.0, 0])
def test_design_computed_torque_n_must_be_a_count(n):
    from controllers.tuning import design_computed_torque

    with pytest.raises(ArmtrackError, match="n must be an integer >= 1"):
        design_computed_torque(10.0, 1.0, n=n)


@pytest.mark.parametrize("x", [[1.0, [2.0]], [[1.0, 2.0], [3.0]], [1.0, (2.0, 3.0)]])
def test_ragged_sequences_are_invalid_arguments(x):
    # numpy raises a bare ValueError for them; the validators name the argument
    from robots.errors import InvalidArgument
    from robots.validation import as_array, as_vector

    with pytest.raises(InvalidArgument, match="q must be a vector of length 2") as e:
        as_vector(x, 2, "q")
    assert e.value.argument == "q"
    with pytest.raises(InvalidArgument, match="P must be an array"):
        as_array(x, (None, None), "P")
    with pytest.raises(InvalidArgument, match="q must be"):
        models.ur5().gravity(x)
