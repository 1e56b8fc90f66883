"""The compiled input checks of Robot's dynamics (robots/_native.c) against Python.

Oracle: the Python forms in robots/validation.py (``_are_small_vectors``,
``_are_vectors``:
``dtype is float64``, ``ndim == 1`` and ``math.hypot`` of the entries), and
Robot's dynamics with the Python forms swapped in.
"""

from __future__ import annotations

import numpy as np
import pytest

import robots.robot as robot_module
import robots.validation as validation
from robots import models
from robots.errors import ArmtrackError
from robots.validation import MAX_MAGNITUDE

try:
    from robots import _native
except ImportError:  # (tests/test_compiled_modules.py fails and says why)
    _native = None
pytestmark = pytest.mark.skipif(_native is None, reason="robots._native not built")


def _inputs():
    rng = np.random.default_rng(4)
    for _ in range(300):
        n = int(rng.integers(1, 9))
        x = rng.normal(size=n) * 10.0 ** rng.uniform(-3, 52)
        if rng.random() < 0.2:
            x[int(rng.integers(n))] = rng.choice([np.nan, np.inf, -np.inf])
        yield x
    big = MAX_MAGNITUDE
    for x in (
        np.array([big * 0.99]),
        np.array([big]),
        np.array([big * 0.8, big * 0.8]),  # each below, the norm above
        np.zeros(0),
        np.zeros(3)[::2],
        np.repeat(np.arange(4.0), 2)[::2],  # strided
        np.zeros((3, 1)),
        np.zeros((1, 3)),
        np.array(2.0),
        np.zeros(3, dtype=np.float32),
        np.zeros(3, dtype=">f8"),  # byte-swapped: pinocchio would misread it
        np.arange(3),
        np.zeros(3, dtype=complex),
        np.zeros(3, dtype=bool),
        [0.0, 1.0],
        1.0,
        None,
    ):
        yield x


def test_constant_is_the_validation_bound():
    assert _native.MAX_MAGNITUDE == MAX_MAGNITUDE


def test_checks_equal_the_python_forms():
    nat = _native
    xs = list(_inputs())
    seen = set()
    for a in xs:
        expected = validation._are_small_vectors(a)
        seen.add(expected)
        assert nat.small(a) is expected, a
        assert nat.vectors(a) is validation._are_vectors(a), a
    assert seen == {True, False}
    rng = np.random.default_rng(5)
    for _ in range(300):  # several arguments at once
        a, b, c = (xs[int(i)] for i in rng.integers(len(xs), size=3))
        assert nat.small(a, b) is validation._are_small_vectors(a, b)
        assert nat.vectors(a, b, c) is validation._are_vectors(a, b, c)


def _outcomes(robot, cases):
    out = []
    for name, args in cases:
        try:
            out.append(getattr(robot, name)(*args))
        except ArmtrackError as err:
            out.append((type(err), getattr(err, "argument", None)))
    return out


def test_dynamics_with_the_python_checks(monkeypatch):
    robot = models.ur5()
    rng = np.random.default_rng(6)
    q, qd, qdd = (rng.normal(size=6) for _ in range(3))
    bad = q.copy()
    bad[2] = np.nan
    cases = [
        ("mass_matrix", (q,)),
        ("coriolis", (q, qd)),
        ("gravity", (q,)),
        ("inverse_dynamics", (q, qd, qdd)),
        ("forward_dynamics", (q, qd, qdd)),
        ("gravity", (bad,)),
        ("inverse_dynamics", (q, bad, qdd)),
        ("forward_dynamics", (q, qd, qdd * 1e60)),
        ("gravity", (q.tolist(),)),
        ("coriolis", (q, qd.astype(np.float32))),
        ("mass_matrix", (q[:5],)),
    ]
    compiled = _outcomes(robot, cases)
    monkeypatch.setattr(robot_module, "_small", validation._are_small_vectors)
    monkeypatch.setattr(robot_module, "_vectors", validation._are_vectors)
    python = _outcomes(robot, cases)
    for a, b in zip(compiled, python, strict=True):
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b)
        else:
            assert a == b
    assert sum(isinstance(a, tuple) for a in compiled) == 4  # the bad inputs
