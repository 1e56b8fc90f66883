"""The bad-input battery's shared harness (issue 8, API.md "Bad input"; issue 15).

The battery is split per package (``tests/robots/test_bad_input_robots.py``,
``tests/planner/test_bad_input_planner.py``,
``tests/controllers/test_bad_input_controllers.py``,
``tests/armtrack/test_bad_input_cli.py``); each file holds one :class:`Battery`, a
table of ``(id, call, expected, match)`` (the robots, configurations and trajectory
the cases call with are in ``tests/bad_input_arms.py``). ``call(tmp)`` gets a fresh
temporary directory (for the file cases) and must raise ``expected`` — a
``robots.ArmtrackError`` subclass, hence a ``ValueError`` — with a message matching
``match``, which names the offending argument. CLI cases use the marker
:data:`EXIT2`: ``armtrack.cli.main([...])`` must *return* 2 and print one
``armtrack: error: ...`` line matching ``match`` on stderr. Every case must fail
fast (``FAIL_FAST_S``).

Count the whole battery with
``pytest --collect-only -q tests -k test_bad_input_is_rejected``.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from robots import ArmtrackError

FAIL_FAST_S = 15.0  # a hang guard [s]: the bombs it catches ran 70-400 s; the first
# use of the five-bar model derives its equations with sympy (~3 s on a loaded core)
EXIT2 = "exit-2"  # marker: a CLI case, main() must return 2
NAN = float("nan")
INF = float("inf")
HUGE_INT = 10**309  # a Python int that overflows a float


class _BytesPath:
    """An os.PathLike whose path is bytes (must be decoded, not str()-ed)."""

    def __fspath__(self) -> bytes:
        return b"/nonexistent-dir/out"


#: Output paths every writer must refuse with a named error: (id, path(tmp), match).
BAD_OUTPUT_PATHS = [
    ("dir-slash", lambda t: str(t / "newdir") + "/", "directory or empty path"),
    ("existing-dir", lambda t: str(t), "directory or empty path"),
    ("empty", lambda t: "", "directory or empty path"),
    ("nul", lambda t: str(t / "a\0b.out"), "without NUL"),
    ("long-name", lambda t: str(t / ("x" * 300)), "at most 255 bytes"),
    ("missing-dir", lambda t: str(t / "no" / "x.out"), "does not exist"),
    ("bytes-missing-dir", lambda t: b"/nonexistent-dir/x.out", "does not exist"),
    ("bytes-pathlike-missing-dir", lambda t: _BytesPath(), "does not exist"),
    ("int", lambda t: 5, "must be a file path"),
    ("dev-full", lambda t: "/dev/full", "cannot write '/dev/full': No space"),
]


class Battery:
    """One package's table of bad-input cases."""

    def __init__(self, prefix: str) -> None:
        self.prefix = prefix
        self.cases: list[tuple[str, Callable, type | str, str]] = []

    def case(self, id_: str, call: Callable, expected: type | str, match: str) -> None:
        """Add one case: ``call(tmp)`` must raise ``expected`` matching ``match``."""
        self.cases.append((id_, call, expected, match))

    def params(self) -> list:
        """The cases as ``pytest.param(call, expected, match, id=...)``."""
        return [pytest.param(c, e, m, id=i) for i, c, e, m in self.cases]

    def writer_cases(
        self,
        writer: str,
        write: Callable,
        expected: type,
        skip: tuple[str, ...] = (),
    ) -> None:
        """Add one case per :data:`BAD_OUTPUT_PATHS` entry for ``write(path)``."""
        for name, path, match in BAD_OUTPUT_PATHS:
            if name not in skip:
                self.case(
                    f"{writer}-path-{name}",
                    lambda t, p=path: write(p(t)),
                    expected,
                    "path.*" + match,
                )

    def tests(self, minimum: int) -> tuple[Callable, Callable]:
        """The two tests of a battery file; bind them to module-level names.

        Call it after the last ``case``:
        ``test_bad_input_is_rejected..., test_battery_is_large... = B.tests(n)``.
        """

        @pytest.mark.parametrize(("call", "expected", "match"), self.params())
        def test_bad_input_is_rejected_with_a_named_armtrack_error(
            tmp_path, call, expected, match
        ):
            check_rejected(call, expected, match, tmp_path)

        def test_battery_is_large_and_ids_are_unique():
            self.check_table(minimum)

        return (
            test_bad_input_is_rejected_with_a_named_armtrack_error,
            test_battery_is_large_and_ids_are_unique,
        )

    def check_table(self, minimum: int) -> None:
        """Ids are unique and the table holds at least ``minimum`` cases."""
        ids = [c[0] for c in self.cases]
        dup = sorted({i for i in ids if ids.count(i) > 1})
        assert not dup, dup
        assert len(ids) >= minimum, len(ids)


def check_rejected(
    call: Callable, expected: type | str, match: str, tmp_path: Path
) -> None:
    """Run one case and assert it is rejected fast with a named ArmtrackError."""
    __tracebackhide__ = True
    start = time.perf_counter()
    if expected == EXIT2:
        rc, err = call(tmp_path)
        elapsed = time.perf_counter() - start
        assert rc == 2, f"main returned {rc}, stderr {err!r}"
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("armtrack: error: "), err
        assert re.search(match, lines[0]), (match, lines[0])
    else:
        assert issubclass(expected, ArmtrackError) and issubclass(expected, ValueError)
        with pytest.raises(expected, match=match) as info:
            call(tmp_path)
        elapsed = time.perf_counter() - start
        assert isinstance(info.value, ArmtrackError)
        assert isinstance(info.value, ValueError)
        assert str(info.value).strip(), "the message must not be empty"
    assert elapsed < FAIL_FAST_S, f"took {elapsed:.2f} s to reject bad input"


def write(tmp: Path, name: str, text: str | bytes) -> Path:
    """Write ``text`` (or bytes) to ``tmp / name`` and return the path."""
    p = tmp / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text, encoding="utf-8")
    return p


def yaml_file(tmp: Path, text: str) -> Path:
    """Write a robot description ``robot.yaml`` into ``tmp``."""
    return write(tmp, "robot.yaml", text)


class NoSample:
    """A reference without ``sample``."""

    duration = 1.0


class BadShapeRef:
    """A reference whose samples have 5 columns (for a 2-joint robot)."""

    duration = 0.5

    def sample(self, t):
        t = np.atleast_1d(t)
        return (np.zeros((t.size, 5)),) * 3


URDF_OK = """<?xml version="1.0"?>
<robot name="two">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1"/><origin xyz="0.25 0 0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><mass value="1"/><origin xyz="0.25 0 0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
</robot>
"""

YAML_OK = """name: two
links:
  - {a: 0.5, alpha: 0, d: 0, theta: 0, mass: 1}
  - {a: 0.5, alpha: 0, d: 0, theta: 0, mass: 1}
"""
