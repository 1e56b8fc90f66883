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

from .metrics import error_stats, joint_table

Array = NDArray[np.float64]

__all__ = ["assert_tracking"]


def _bound(x: Any, n: int, name: str) -> Array | None:
    if x is None:
        return None
    if isinstance(x, (bool, str, bytes)):
        raise InvalidArgument(
            f"{name} must be a number > 0 or a vector of {n} numbers > 0, got {x!r}",
            argument=name,
        )
    try:
        v = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as err:
        raise InvalidArgument(
            f"{name} must be a number > 0 or a vector of {n} numbers > 0, got {x!r}",
            argument=name,
        ) from err
    if v.ndim == 0:
        v = np.full(n, float(v))
    if v.shape != (n,) or np.isnan(v).any() or (v <= 0).any():
        raise InvalidArgument(
            f"{name} must be a number > 0 or a vector of {n} numbers > 0, got {x!r}",
            argument=name,
        )
    return v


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
    the joints, worst first (by error / bound), with their RMS, maximum and the
    time of the maximum.

    Args:
        result: a :class:`~controllers.SimResult` (anything with ``t`` (m,)
            and ``error`` (m, n)).
        rms: RMS bound [rad or m], a number or (n,) per joint; None = unchecked.
        max: max-abs bound [rad or m], number or (n,); None = unchecked.
        joints: indices of the joints to check (default all).
        after: only samples with ``t >= after`` [s] count (skip a transient).
        tool_rms: optional bound on ``result.tool_rms_error`` [m].

    Raises:
        AssertionError: a bound is exceeded.
        InvalidArgument: no bound given, a bound <= 0, bad joints or after.
    """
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
    if joints is None:
        idx = list(range(n))
    else:
        try:
            idx = [int(j) for j in np.atleast_1d(joints)]
        except (TypeError, ValueError) as err:
            raise InvalidArgument(
                f"joints must be joint indices in [0, {n}), got {joints!r}",
                argument="joints",
            ) from err
        if not idx or any(j < 0 or j >= n for j in idx):
            raise InvalidArgument(
                f"joints must be joint indices in [0, {n}), got {joints!r}",
                argument="joints",
            )
    after = float(after)
    keep = t >= after - 1e-12
    if not np.isfinite(after) or not keep.any():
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
    tool_fail = (
        tool_rms is not None
        and result.tool_rms_error is not None
        and result.tool_rms_error > tool_rms
    )
    if failed or tool_fail:
        msg = [
            f"tracking error out of bounds on joints {failed}"
            + (f" (samples with t >= {after:g} s)" if after > 0 else ""),
            joint_table(stats, idx, rms_bound=rb, max_bound=mb),
        ]
        if tool_fail:
            msg.append(
                f"tool RMS error {result.tool_rms_error:.3e} m > bound {tool_rms:.3e} m"
            )
        raise AssertionError("\n".join(msg))
