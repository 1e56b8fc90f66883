"""Bad input to the armtrack CLI: this package's part of the bad-input battery.

The harness and the conventions are in ``tests/bad_input_support.py``.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

from armtrack import cli
from tests.bad_input_support import (
    EXIT2,
    URDF_OK,
    Battery,
    write,
    yaml_file,
)

BATTERY = Battery("cli")
case = BATTERY.case


# ------------------------------------------------------------------ fixtures
def _run_cli(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    out = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        rc = cli.main(argv)
    return rc, err.getvalue()


# ------------------------------------------------------------------ the table
# ---- CLI (main returns 2, one error line) --------------------------------
def _csv(tmp: Path, text: str) -> str:
    return str(write(tmp, "wp.csv", text))


case(
    "cli-info-unknown-robot",
    lambda t: _run_cli(["info", "robby"]),
    EXIT2,
    "robot 'robby' is neither a catalog name",
)
case(
    "cli-info-bad-yaml",
    lambda t: _run_cli(["info", str(yaml_file(t, "links: [ {a: 1,\n"))]),
    EXIT2,
    "not valid YAML",
)
case(
    "cli-info-bad-urdf",
    lambda t: _run_cli(["info", str(write(t, "bad.urdf", "<robot><link"))]),
    EXIT2,
    "path: URDF does not parse",
)
case(
    "cli-derive-urdf",
    lambda t: _run_cli(["derive", str(write(t, "ok.urdf", URDF_OK))]),
    EXIT2,
    "derive needs a DH robot",
)
case(
    "cli-ik-nan-target",
    lambda t: _run_cli(["ik", "ur5", "--xyz", "nan", "0", "0.5"]),
    EXIT2,
    "target must be finite",
)
case(
    "cli-ik-q0-length",
    lambda t: _run_cli(["ik", "ur5", "--xyz", "0.3", "0.1", "0.4", "--q0", "0", "0"]),
    EXIT2,
    "q0 must be a vector of length 6",
)
case(
    "cli-plan-missing-csv",
    lambda t: _run_cli(
        ["plan", "ur5", "--waypoints", str(t / "no.csv"), "--out", str(t / "o.npz")]
    ),
    EXIT2,
    "--waypoints: no such file",
)
case(
    "cli-plan-csv-width",
    lambda t: _run_cli(
        [
            "plan",
            "planar_2r",
            "--waypoints",
            _csv(t, "0,0,0\n1,1,1\n"),
            "--out",
            str(t / "o.npz"),
        ]
    ),
    EXIT2,
    r"waypoints must be an array of shape \(m, 2\)",
)
case(
    "cli-plan-csv-text",
    lambda t: _run_cli(
        [
            "plan",
            "planar_2r",
            "--waypoints",
            _csv(t, "a,b\nc,d\n"),
            "--out",
            str(t / "o.npz"),
        ]
    ),
    EXIT2,
    "--waypoints: .* must be a CSV of numbers",
)
case(
    "cli-plan-outside-qlim",
    lambda t: _run_cli(
        [
            "plan",
            "planar_2r",
            "--waypoints",
            _csv(t, "0,0\n9,0\n"),
            "--out",
            str(t / "o.npz"),
        ]
    ),
    EXIT2,
    r"waypoints\[1\]",
)
case(
    "cli-plan-nan-csv",
    lambda t: _run_cli(
        [
            "plan",
            "planar_2r",
            "--waypoints",
            _csv(t, "0,0\nnan,0\n"),
            "--out",
            str(t / "o.npz"),
        ]
    ),
    EXIT2,
    "waypoints must be finite",
)


(
    test_bad_input_is_rejected_with_a_named_armtrack_error,
    test_battery_is_large_and_ids_are_unique,
) = BATTERY.tests(minimum=10)


def test_unreachable_ik_in_cli_is_exit_1_not_an_error():
    rc, err = _run_cli(["ik", "ur5", "--xyz", "3", "0", "0"])
    assert rc == 1, err
    assert err == ""
