"""assert_tracking: passes within bounds, tables the worst joints otherwise."""

from types import SimpleNamespace

import numpy as np
import pytest

from controllers import testing
from robots import ArmtrackError


def fake_result(amplitudes, duration=1.0, dt=1e-3, spike=None):
    t = np.arange(int(round(duration / dt)) + 1) * dt
    E = np.sin(2 * np.pi * 5 * t)[:, None] * np.asarray(amplitudes, float)
    if spike is not None:
        j, k, v = spike
        E[k, j] = v
    return SimpleNamespace(t=t, error=E, tool_rms_error=None)


def test_passes_when_every_joint_is_within_bounds():
    # a sine of amplitude A has RMS A / sqrt(2) and max A
    res = fake_result([1e-3, 2e-3])
    testing.assert_tracking(res, rms=2e-3 / np.sqrt(2) * 1.01, max=2.01e-3)


def test_failure_message_tables_the_worst_joint_first_with_its_time():
    res = fake_result([1e-4, 5e-3, 2e-3], spike=(2, 700, 0.05))
    with pytest.raises(AssertionError) as info:
        testing.assert_tracking(res, max=3e-3)
    msg = str(info.value)
    assert "joints 2, 3 (indices 1, 2)" in msg
    rows = [line.split() for line in msg.splitlines()[3:]]
    assert [int(r[0]) for r in rows] == [3, 2, 1]  # by max error / bound, from 1
    assert float(rows[0][5]) == pytest.approx(0.7)  # time of the spike
    assert rows[0][-1] == "FAIL" and rows[2][-1] == "ok"


def test_rms_bound_is_per_joint():
    res = fake_result([1e-3, 4e-3])
    with pytest.raises(AssertionError, match=r"joint 2 \(index 1\)"):
        testing.assert_tracking(res, rms=2e-3)
    testing.assert_tracking(res, rms=[1e-3, 3e-3])  # 4e-3 / sqrt(2) = 2.83e-3


def test_joints_and_after_select_what_is_checked():
    res = fake_result([1e-4, 1.0], spike=(0, 10, 1.0))
    testing.assert_tracking(res, max=2e-4, joints=[0], after=0.05)
    with pytest.raises(AssertionError):
        testing.assert_tracking(res, max=2e-4, joints=[0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({}, "at least one bound"),
        ({"rms": -1.0}, "rms must be a number > 0"),
        ({"max": [1.0, 2.0, 3.0]}, "max must be a number > 0 or a vector of 2"),
        ({"rms": 1.0, "joints": [5]}, r"joints must be joint indices in \[0, 2\)"),
        ({"rms": 1.0, "after": 5.0}, "after must be a time within the record"),
    ],
)
def test_bad_assertion_arguments_raise(kwargs, match):
    with pytest.raises(ArmtrackError, match=match):
        testing.assert_tracking(fake_result([1e-3, 1e-3]), **kwargs)


def test_failure_hides_the_assertion_frame_and_numbers_joints_from_one():
    # pytest drops frames whose locals set __tracebackhide__ (no source dump)
    res = fake_result([1e-3, 5e-3])
    with pytest.raises(AssertionError) as info:
        testing.assert_tracking(res, max=2e-3)
    frames = [tb.tb_frame for tb in _walk(info.value.__traceback__)]
    own = [f for f in frames if f.f_code is testing.assert_tracking.__code__]
    assert own and own[0].f_locals.get("__tracebackhide__") is True
    assert (
        str(info.value)
        .splitlines()[0]
        .startswith("tracking error out of bounds on joint 2 (index 1)")
    )


def test_tool_only_failure_names_the_tool_not_an_empty_joint_list():
    res = fake_result([1e-3, 1e-3])
    res.tool_rms_error = 0.02
    with pytest.raises(AssertionError, match=r"^tool RMS error 2\.000e-02 m > bound"):
        testing.assert_tracking(res, tool_rms=0.01)
    testing.assert_tracking(res, tool_rms=0.03)


def _walk(tb):
    while tb is not None:
        yield tb
        tb = tb.tb_next
