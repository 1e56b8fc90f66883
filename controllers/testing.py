"""Tracking assertions for users' CI: :func:`assert_tracking`.

Example (pytest)::

    from controllers import simulate, ComputedTorque, testing
    res = simulate(robot, ComputedTorque(robot, 100, 20), traj)
    testing.assert_tracking(res, rms=1e-3, max=5e-3)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.validation import as_scalar

from .metrics import error_stats, joint_table

Array = NDArray[np.float64]

__all__ = ["assert_tracking"]


def _bound(x: Any, n: int, name: str) -> Array | None:
    if x is None:
        return None
    form = f"{name} must be a number > 0 or a vector of {n} numbers > 0"
    if isinstance(x, (bool, str, bytes)):
        raise InvalidArgument(f"{form}, got {x!r}", argument=name)
    try:
        v = np.asarray(x, dtype=float)
    except (TypeError, ValueError, OverflowError) as err:
        raise InvalidArgument(f"{form}, got {repr(x)[:80]}", argument=name) from err
    if v.ndim == 0:
        v = np.full(n, float(v))
    if v.shape != (n,) or np.isnan(v).any() or (v <= 0).any():
        raise InvalidArgument(f"{form}, got {repr(x)[:80]}", argument=name)
    return v


def _joints(joints: Any, n: int) -> list[int]:
    if joints is None:
        return list(range(n))
    form = f"joints must be joint indices in [0, {n}) (joint k is index k - 1)"
    try:
        arr = np.atleast_1d(np.asarray(joints))
        if arr.dtype.kind not in "iu" or arr.ndim != 1:
            raise TypeError
        idx = [int(j) for j in arr]
    except (TypeError, ValueError) as err:
        raise InvalidArgument(f"{form}, got {joints!r}", argument="joints") from err
    if not idx or any(j < 0 or j >= n for j in idx):
        raise InvalidArgument(f"{form}, got {joints!r}", argument="joints")
    return idx


def _tool_bound(tool_rms: Any, result: Any) -> float | None:
    if tool_rms is None:
        return None
    bound = as_scalar(tool_rms, "tool_rms", positive=True)
    if getattr(result, "tool_rms_error", None) is None:
        raise InvalidArgument(
            "tool_rms needs a result with a tool error (a plant with forward "
            "kinematics); this result has tool_rms_error = None",
            argument="tool_rms",
        )
    return bound


def _numbered(idx: list[int]) -> str:
    """``"joints 2, 3 (indices 1, 2)"``: numbered from 1, with the indices."""
    nums = ", ".join(str(j + 1) for j in idx)
    ind = ", ".join(str(j) for j in idx)
    word = "joint" if len(idx) == 1 else "joints"
    return f"{word} {nums} ({'index' if len(idx) == 1 else 'indices'} {ind})"


def assert_tracking(
    result: Any,
    rms: Any = None,
    max: Any = None,  # noqa: A002 - the documented keyword
    joints: Any = None,
    *,
    after: float = 0.0,
    tool_rms: float | None = None,
) -> None:
    """Assert that every selected joint tracks within the given error bounds.

    Each selected joint's RMS error (over time) must be ``<= rms`` and its max
    absolute error ``<= max``. On failure the ``AssertionError`` message tables
    the joints (numbered from 1), worst first (by error / bound), with their RMS,
    maximum and the time of the maximum. Under pytest this function's frame is
    hidden from the traceback (``__tracebackhide__``).

    Args:
        result: a :class:`~controllers.SimResult` (anything with ``t`` (m,)
            and ``error`` (m, n)).
        rms: RMS bound [rad or m], a number or (n,) per joint; None = unchecked.
        max: max-abs bound [rad or m], number or (n,); None = unchecked.
        joints: 0-based indices of the joints to check (default all; joint k
            of the messages is index k - 1).
        after: only samples with ``t >= after`` [s] count (skip a transient).
        tool_rms: optional bound > 0 on ``result.tool_rms_error`` [m] (the
            result must have one). Not limited by ``after``.

    Raises:
        AssertionError: a bound is exceeded.
        InvalidArgument: no bound given, a bound <= 0 or NaN, bad joints or
            after, or ``tool_rms`` on a result without a tool error.
    """
    __tracebackhide__ = True
    t = np.asarray(result.t, dtype=float)
    E = np.asarray(result.error, dtype=float)
    n = E.shape[1]
    if rms is None and max is None and tool_rms is None:
        raise InvalidArgument(
            "assert_tracking needs at least one bound: rms=, max= or tool_rms=",
            argument="rms",
        )
    rb = _bound(rms, n, "rms")
    mb = _bound(max, n, "max")
    tb = _tool_bound(tool_rms, result)
    idx = _joints(joints, n)
    after = as_scalar(after, "after")
    keep = t >= after - 1e-12
    if not keep.any():
        raise InvalidArgument(
            f"after must be a time within the record [0, {t[-1]:g}] s, got {after}",
            argument="after",
        )
    stats = error_stats(E[keep], t[keep])
    failed = [
        j
        for j in idx
        if (rb is not None and stats.rms_joint[j] > rb[j])
        or (mb is not None and stats.max_joint[j] > mb[j])
    ]
    tool_fail = tb is not None and result.tool_rms_error > tb
    if failed or tool_fail:
        msg = []
        if failed:
            msg.append(
                f"tracking error out of bounds on {_numbered(failed)}"
                + (f" (samples with t >= {after:g} s)" if after > 0 else "")
            )
        if tool_fail:
            msg.append(
                f"tool RMS error {result.tool_rms_error:.3e} m > bound {tb:.3e} m"
            )
        if rb is not None or mb is not None:
            msg.append(joint_table(stats, idx, rms_bound=rb, max_bound=mb))
        raise AssertionError("\n".join(msg))
