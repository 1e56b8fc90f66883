"""The pieces of a :class:`~planner.trajectory.Trajectory`: labels, σ profile, checks.

Polynomial helpers act on coefficient arrays ``c[k, d, j]`` (interval k, ascending
power d of the local time, joint j): :func:`deriv` differentiates, :func:`horner`
evaluates, :func:`pad` raises the degree. :func:`check_magnitude` bounds each piece
and its first three derivatives by ``Σ_d |c_d| h^d`` (h the interval length)
against :data:`robots.validation.MAX_MAGNITUDE`, so sampling cannot overflow.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.validation import MAX_MAGNITUDE

Array = NDArray[np.float64]

#: Deepest nesting of lists/dicts accepted in ``Trajectory.metadata``.
MAX_METADATA_DEPTH = 64


@dataclass(frozen=True)
class Segment:
    """A labelled time span of a trajectory.

    Attributes:
        label: e.g. ``"approach"``, ``"transfer"``.
        start: start time [s].
        end: end time [s].
    """

    label: str
    start: float
    end: float


@dataclass(frozen=True)
class Event:
    """A named instant of a trajectory (e.g. ``"grasp"``, ``"release"``).

    Attributes:
        name: event name.
        time: time [s].
    """

    name: str
    time: float


@dataclass(frozen=True)
class SigmaProfile:
    """σ_min of the tool Jacobian along a Cartesian motion.

    Attributes:
        t: (m,) times [s].
        s: (m,) Cartesian path parameter in [0, 1] (per Cartesian segment).
        sigma_min: (m,) smallest singular value of the task Jacobian.
    """

    t: Array
    s: Array
    sigma_min: Array


def deriv(c: Array) -> Array:
    """Coefficients (K, D, n) of the τ-derivative of (K, D+1, n) coefficients."""
    D = c.shape[1] - 1
    if D == 0:
        return np.zeros_like(c)
    return c[:, 1:] * np.arange(1, D + 1, dtype=float)[None, :, None]


def horner(c: Array, idx: Array, tau: Array) -> Array:
    """Evaluate pieces ``idx`` (m,) at local times ``tau`` (m,): (m, n)."""
    out = c[idx, -1].copy()
    for d in range(c.shape[1] - 2, -1, -1):
        out *= tau[:, None]
        out += c[idx, d]
    return out


def pad(c: Array, degree: int) -> Array:
    """Return (K, degree+1, n) coefficients: ``c`` with zero higher powers."""
    if c.shape[1] == degree + 1:
        return c
    out = np.zeros((c.shape[0], degree + 1, c.shape[2]))
    out[:, : c.shape[1]] = c
    return out


def as_segment(x: Any) -> Segment:
    """A :class:`Segment` from itself or a ``(label, start, end)`` tuple."""
    if isinstance(x, Segment):
        return x
    try:
        label, start, end = x
        return Segment(str(label), float(start), float(end))
    except (TypeError, ValueError) as err:
        raise InvalidArgument(
            f"segments must be Segment or (label, start, end) tuples, got {x!r}",
            argument="segments",
        ) from err


def as_event(x: Any) -> Event:
    """An :class:`Event` from itself or a ``(name, time)`` tuple."""
    if isinstance(x, Event):
        return x
    try:
        name, time = x
        return Event(str(name), float(time))
    except (TypeError, ValueError) as err:
        raise InvalidArgument(
            f"events must be Event or (name, time) tuples, got {x!r}",
            argument="events",
        ) from err


def float_array(x: Any, name: str) -> Array:
    """``np.asarray(x, float)`` with its failures (str, objects, 1e309) named."""
    if isinstance(x, (str, bytes)):
        raise InvalidArgument(
            f"{name} must be an array of numbers, got {x!r:.80}", argument=name
        )
    try:
        return np.asarray(x, dtype=float)
    except (TypeError, ValueError, OverflowError) as err:
        raise InvalidArgument(
            f"{name} must be an array of numbers, got {type(x).__name__}",
            argument=name,
        ) from err


def check_magnitude(b: Array, c: Array) -> None:
    """Refuse pieces whose value or first three derivatives could overflow."""
    h = np.diff(b)[:, None, None] ** np.arange(c.shape[1])[None, :, None]
    d = c
    for what in ("position", "velocity", "acceleration", "jerk"):
        with np.errstate(over="ignore", invalid="ignore"):
            bound = float((np.abs(d) * h[:, : d.shape[1]]).sum(axis=1).max())
        if not bound <= MAX_MAGNITUDE:
            raise InvalidArgument(
                f"coeffs: the {what} reaches up to {bound:.3g} on an interval "
                f"(must stay <= {MAX_MAGNITUDE:g}); the polynomial overflows",
                argument="coeffs",
            )
        d = deriv(d)


def as_metadata(metadata: Any) -> dict[str, Any]:
    """Check ``metadata``: None or a mapping with string keys, nested <= the bound."""
    if metadata is None:
        return {}
    if not isinstance(metadata, dict):
        raise InvalidArgument(
            f"metadata must be a dict (JSON-serialisable) or None, got "
            f"{type(metadata).__name__}",
            argument="metadata",
        )
    stack: list[tuple[Any, int]] = [(metadata, 1)]
    while stack:
        obj, depth = stack.pop()
        if depth > MAX_METADATA_DEPTH:
            raise InvalidArgument(
                f"metadata must be nested at most {MAX_METADATA_DEPTH} levels deep",
                argument="metadata",
            )
        if isinstance(obj, dict):
            stack.extend((v, depth + 1) for v in obj.values())
        elif isinstance(obj, (list, tuple)):
            stack.extend((v, depth + 1) for v in obj)
    return dict(metadata)


def check_continuous(
    parts: list[tuple[int, tuple[Array, ...], tuple[Array, ...]]],
    atol: float,
    name: str,
) -> None:
    """Check that consecutive ``(n, start_state, end_state)`` parts join.

    Raises:
        InvalidArgument: a different joint count, or an end ``q``, ``qd`` or
            ``qdd`` that differs from the next start by more than ``atol``
            (names the pair, 0-based, and the quantity).
    """
    n = parts[0][0]
    for k in range(1, len(parts)):
        if parts[k][0] != n:
            raise InvalidArgument(
                f"{name} must all have n = {n}; trajectory {k} has n = {parts[k][0]}",
                argument=name,
            )
        ends = zip(("q", "qd", "qdd"), parts[k - 1][2], parts[k][1], strict=True)
        for what, a, b in ends:
            gap = float(np.abs(a - b).max())
            if gap > atol:
                raise InvalidArgument(
                    f"{name} must be continuous: the end {what} of trajectory "
                    f"{k - 1} differs from the start {what} of trajectory {k} by "
                    f"{gap:.3g} (> atol = {atol:g})",
                    argument=name,
                    index=k,
                )


def join(trajs: Sequence[Any]) -> tuple:
    """The pieces of the trajectories joined end to start, times shifted.

    Returns ``(breaks, coeffs, segments, events, sigma, metadata)`` for the
    :class:`~planner.trajectory.Trajectory` constructor: the pieces padded to
    the highest degree, the labels and σ_min profiles shifted by the durations
    before them, the metadata merged (later ones win) with the per-part dicts
    in ``metadata["parts"]``. The continuity is the caller's (checked before).
    """
    degree = max(tr.coeffs.shape[1] for tr in trajs) - 1
    breaks = [np.zeros(1)]
    coeffs = []
    segments: list[Segment] = []
    events: list[Event] = []
    sig_t, sig_s, sig_v = [], [], []
    metadata: dict[str, Any] = {}
    parts = []
    offset = 0.0
    for tr in trajs:
        breaks.append(tr.breaks[1:] + offset)
        coeffs.append(pad(tr.coeffs, degree))
        segs, evs = tr.shifted_labels(offset)
        segments += segs
        events += evs
        if tr.sigma is not None:
            sig_t.append(tr.sigma.t + offset)
            sig_s.append(tr.sigma.s)
            sig_v.append(tr.sigma.sigma_min)
        parts.append(tr.metadata)
        metadata.update({k: v for k, v in tr.metadata.items() if k != "parts"})
        offset += tr.duration
    metadata["parts"] = parts
    sigma = None
    if sig_t:
        sigma = SigmaProfile(
            np.concatenate(sig_t), np.concatenate(sig_s), np.concatenate(sig_v)
        )
    return (
        np.concatenate(breaks),
        np.concatenate(coeffs),
        segments,
        events,
        sigma,
        metadata,
    )
