"""Tracking-error metrics over a simulation (or any (m, n) error record).

All errors are ``e = q_ref - q`` in the joint units (rad or m); RMS and maximum
absolute values are taken over time (and over joints for the scalar figures).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.validation import as_array

Array = NDArray[np.float64]

__all__ = ["ErrorStats", "error_stats", "joint_table"]


@dataclass(frozen=True)
class ErrorStats:
    """RMS and max-abs figures of an (m, n) error record.

    Attributes:
        rms: RMS over all samples and joints.
        max: max |e| over all samples and joints.
        rms_joint: (n,) RMS per joint over time.
        max_joint: (n,) max |e| per joint over time.
        t_max_joint: (n,) time [s] at which each joint's |e| peaks.
    """

    rms: float
    max: float
    rms_joint: Array
    max_joint: Array
    t_max_joint: Array


def error_stats(error: Any, t: Any) -> ErrorStats:
    """Return RMS and maximum figures of an error record.

    Args:
        error: (m, n) errors, rows at the times ``t``.
        t: (m,) sample times [s].

    Returns:
        The :class:`ErrorStats`.

    Raises:
        InvalidArgument: shapes that do not match, NaN/inf.
    """
    E = as_array(error, (None, None), "error")
    T = as_array(t, (E.shape[0],), "t")
    A = np.abs(E)
    imax = A.argmax(axis=0)
    return ErrorStats(
        rms=float(np.sqrt(np.mean(E * E))),
        max=float(A.max()),
        rms_joint=np.sqrt(np.mean(E * E, axis=0)),
        max_joint=A.max(axis=0),
        t_max_joint=T[imax],
    )


def joint_table(
    stats: ErrorStats,
    joints: Any = None,
    *,
    rms_bound: Array | None = None,
    max_bound: Array | None = None,
    limit: int | None = None,
) -> str:
    """Return a text table of per-joint errors, worst joint (by max/bound) first.

    Joints are numbered from 1 in the table (index j is joint j + 1).

    Args:
        stats: the figures from :func:`error_stats`.
        joints: 0-based joint indices to include (default all).
        rms_bound: (n,) RMS bounds to show next to the figures, or None.
        max_bound: (n,) max-abs bounds, or None.
        limit: show at most this many rows.

    Returns:
        A multi-line string.
    """
    n = stats.rms_joint.shape[0]
    idx = list(range(n)) if joints is None else [int(j) for j in joints]

    def badness(j: int) -> float:
        r = stats.rms_joint[j] / rms_bound[j] if rms_bound is not None else 0.0
        m = stats.max_joint[j] / max_bound[j] if max_bound is not None else 0.0
        if rms_bound is None and max_bound is None:
            return float(stats.max_joint[j])
        return float(max(r, m))

    idx.sort(key=badness, reverse=True)
    if limit is not None:
        idx = idx[:limit]
    head = f"{'joint':>5} {'rms':>11} {'rms bound':>11} {'max':>11} "
    head += f"{'max bound':>11} {'t of max [s]':>12}  status"
    lines = [head, "-" * len(head)]
    for j in idx:
        rb = "-" if rms_bound is None else f"{rms_bound[j]:.3e}"
        mb = "-" if max_bound is None else f"{max_bound[j]:.3e}"
        bad = (rms_bound is not None and stats.rms_joint[j] > rms_bound[j]) or (
            max_bound is not None and stats.max_joint[j] > max_bound[j]
        )
        lines.append(
            f"{j + 1:>5} {stats.rms_joint[j]:>11.3e} {rb:>11} "
            f"{stats.max_joint[j]:>11.3e} {mb:>11} {stats.t_max_joint[j]:>12.4f}  "
            f"{'FAIL' if bad else 'ok'}"
        )
    return "\n".join(lines)
