r"""The :class:`Trajectory`: a joint motion ``q(t)`` sampled exactly at any time.

Representation: a piecewise polynomial in time. Breakpoints ``0 = t_0 < ... < t_K =
duration`` and per-interval coefficients ``c[k, d, j]`` (ascending powers of the
local time ``τ = t − t_k``) give ``q_j(t) = Σ_d c[k, d, j] τ^d``; velocity and
acceleration are the exact derivatives. A ruckig segment is cubic in time (constant
jerk per phase); a TOPP segment is the composition of a cubic path spline ``q(s)``
with ``s(t)`` quadratic in time on each grid interval (constant ``s̈``), i.e. a
degree-6 polynomial. Sampling is a ``searchsorted`` plus Horner's rule — no
lookup table, no numerical differentiation.

Start and end states are stored separately and returned *exactly* at ``t <= 0`` and
``t >= duration`` (sampling clamps to ``[0, duration]``).

Files: :meth:`Trajectory.save` writes a ``.npz`` of plain float arrays plus one JSON
string of metadata; :meth:`Trajectory.load` reads it with ``allow_pickle=False``
after checking the members' declared sizes (:mod:`planner.trajectory_file`).
Labels, the σ profile and the construction checks are in
:mod:`planner.trajectory_parts`.

Magnitudes: a trajectory whose position, velocity, acceleration or jerk could
exceed :data:`robots.validation.MAX_MAGNITUDE` on an interval (bounded by
``Σ_d |c_d| h^d`` for interval length ``h``) is refused at construction, so
sampling never overflows to inf/NaN.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.validation import as_scalar

from . import trajectory_file
from .trajectory_file import MAX_FILE_BYTES, TrajectoryFileError
from .trajectory_parts import (
    MAX_METADATA_DEPTH,
    Event,
    Segment,
    SigmaProfile,
    as_event,
    as_metadata,
    as_segment,
    check_continuous,
    check_magnitude,
    deriv,
    float_array,
    horner,
    join,
)

__all__ = [
    "MAX_FILE_BYTES",
    "MAX_METADATA_DEPTH",
    "Event",
    "Segment",
    "SigmaProfile",
    "Trajectory",
    "TrajectoryFileError",
]

Array = NDArray[np.float64]


class Trajectory:
    """A joint trajectory ``q(t)``, ``t ∈ [0, duration]`` (seconds, radians/metres).

    Build one with :func:`planner.ptp`, :func:`planner.through`, :func:`planner.lin`,
    :func:`planner.circ`, :func:`planner.pick_and_place`, or directly from a
    piecewise polynomial.

    Args:
        breaks: (K+1,) strictly increasing times [s], ``breaks[0] == 0``.
        coeffs: (K, D+1, n) ascending-power coefficients in local time
            ``τ = t − breaks[k]``.
        segments: labelled spans (``Segment`` or ``(label, start, end)`` tuples).
        events: named instants (``Event`` or ``(name, time)`` tuples).
        sigma: optional σ_min profile along Cartesian motion.
        metadata: JSON-serialisable dict (e.g. the tool deviation of ``"damp"``).
        start_state: optional exact ``(q, qd, qdd)`` at t = 0 (default: the
            polynomial's value there).
        end_state: optional exact ``(q, qd, qdd)`` at t = duration.
        waypoint_times: optional (m,) nondecreasing times [s] in ``[0,
            duration]`` at which the motion passes its waypoints (set by
            :func:`planner.through`; None for motions without waypoints).

    Raises:
        InvalidArgument: bad shapes, non-finite values, non-increasing breaks.
    """

    __slots__ = (
        "_breaks",
        "_coeffs",
        "_dcoeffs",
        "_ddcoeffs",
        "_builder",
        "n",
        "duration",
        "segments",
        "events",
        "sigma",
        "metadata",
        "_start",
        "_end",
        "waypoint_times",
    )

    def __init__(
        self,
        breaks: Any,
        coeffs: Any,
        *,
        segments: Sequence[Any] = (),
        events: Sequence[Any] = (),
        sigma: SigmaProfile | None = None,
        metadata: dict[str, Any] | None = None,
        start_state: tuple[Any, Any, Any] | None = None,
        end_state: tuple[Any, Any, Any] | None = None,
        waypoint_times: Any = None,
    ) -> None:
        b = float_array(breaks, "breaks")
        c = float_array(coeffs, "coeffs")
        if b.ndim != 1 or b.size < 2:
            raise InvalidArgument(
                f"breaks must be an array of shape (K+1,) with K >= 1, got shape "
                f"{b.shape}",
                argument="breaks",
            )
        if c.ndim != 3 or c.shape[0] != b.size - 1 or c.shape[1] < 1:
            raise InvalidArgument(
                f"coeffs must be an array of shape (K, D+1, n) with K = "
                f"{b.size - 1}, got shape {c.shape}",
                argument="coeffs",
            )
        if not (np.isfinite(b).all() and np.isfinite(c).all()):
            raise InvalidArgument(
                "breaks and coeffs must be finite (no NaN or inf)", argument="coeffs"
            )
        if b[0] != 0.0 or not (np.diff(b) > 0).all():
            raise InvalidArgument(
                "breaks must start at 0 and increase strictly", argument="breaks"
            )
        check_magnitude(b, c)
        if sigma is not None and not isinstance(sigma, SigmaProfile):
            raise InvalidArgument(
                f"sigma must be a SigmaProfile or None, got {type(sigma).__name__}",
                argument="sigma",
            )
        self._set(b, c)
        self.n = int(c.shape[2])
        self.duration = float(b[-1])
        self.segments = [as_segment(x) for x in segments]
        self.events = [as_event(x) for x in events]
        self.sigma = sigma
        self.metadata = as_metadata(metadata)
        self._builder = None
        self._start = self._state(start_state, 0.0, "start_state")
        self._end = self._state(end_state, self.duration, "end_state")
        self.waypoint_times = self._times(waypoint_times)

    # ----------------------------------------------------------- construction
    @classmethod
    def _lazy(
        cls,
        n: int,
        duration: float,
        builder: Callable[[], tuple[Array, Array]],
        start: tuple[Array, Array, Array],
        end: tuple[Array, Array, Array],
        segments: Sequence[Any] = (),
    ) -> Trajectory:
        """Return a trajectory whose polynomial pieces are built on first use."""
        self = cls.__new__(cls)
        self._breaks = None
        self._coeffs = self._dcoeffs = self._ddcoeffs = None
        self._builder = builder
        self.n = n
        self.duration = duration
        self.segments = list(segments)
        self.events = []
        self.sigma = None
        self.metadata = {}
        self._start = start
        self._end = end
        self.waypoint_times = None
        return self

    def _times(self, times: Any) -> Array | None:
        if times is None:
            return None
        w = np.array(times, dtype=float).reshape(-1)
        if not (
            np.isfinite(w).all()
            and (np.diff(w) >= 0).all()
            and (w >= 0).all()
            and (w <= self.duration * (1 + 1e-12)).all()
        ):
            raise InvalidArgument(
                f"waypoint_times must be nondecreasing finite times in [0, "
                f"{self.duration:g}]",
                argument="waypoint_times",
            )
        w = np.minimum(w, self.duration)  # rounding of summed segment durations
        w.flags.writeable = False
        return w

    def _set(self, b: Array, c: Array) -> None:
        self._breaks = b
        self._coeffs = c
        self._dcoeffs = deriv(c)
        self._ddcoeffs = deriv(self._dcoeffs)

    def _ensure(self) -> None:
        if self._breaks is None:
            b, c = self._builder()  # type: ignore[misc]
            self._set(np.asarray(b, float), np.asarray(c, float))
            self._builder = None

    def _state(self, state: Any, t: float, name: str) -> tuple[Array, Array, Array]:
        if state is None:
            q, qd, qdd = self._eval(np.array([t]))
            return q[0], qd[0], qdd[0]
        if not isinstance(state, (tuple, list)) or len(state) != 3:
            raise InvalidArgument(
                f"{name} must be a tuple (q, qd, qdd) of vectors of length {self.n}",
                argument=name,
            )
        out = []
        for x, nm in zip(state, ("q", "qd", "qdd"), strict=False):
            v = np.array(x, dtype=float).reshape(-1)
            if v.shape != (self.n,) or not np.isfinite(v).all():
                raise InvalidArgument(
                    f"{name}.{nm} must be a finite vector of length {self.n}",
                    argument=name,
                )
            out.append(v)
        return out[0], out[1], out[2]

    # ---------------------------------------------------------------- access
    @property
    def breaks(self) -> Array:
        """(K+1,) breakpoints [s]."""
        self._ensure()
        return self._breaks  # type: ignore[return-value]

    @property
    def coeffs(self) -> Array:
        """(K, D+1, n) ascending-power coefficients in local time."""
        self._ensure()
        return self._coeffs  # type: ignore[return-value]

    @property
    def start_state(self) -> tuple[Array, Array, Array]:
        """Exact ``(q, qd, qdd)`` at t = 0, each (n,)."""
        return tuple(v.copy() for v in self._start)  # type: ignore[return-value]

    @property
    def end_state(self) -> tuple[Array, Array, Array]:
        """Exact ``(q, qd, qdd)`` at t = duration, each (n,)."""
        return tuple(v.copy() for v in self._end)  # type: ignore[return-value]

    def segment(self, label: str) -> Segment:
        """Return the first segment called ``label``.

        Raises:
            InvalidArgument: no segment has that label (the message lists them).
        """
        for seg in self.segments:
            if seg.label == label:
                return seg
        names = [s.label for s in self.segments]
        raise InvalidArgument(
            f"label must be one of {names}, got {label!r}", argument="label"
        )

    def _eval(self, t: Array) -> tuple[Array, Array, Array]:
        self._ensure()
        b = self._breaks
        idx = np.searchsorted(b, t, side="right") - 1  # type: ignore[arg-type]
        np.clip(idx, 0, b.size - 2, out=idx)  # type: ignore[union-attr]
        tau = t - b[idx]  # type: ignore[index]
        return (
            horner(self._coeffs, idx, tau),  # type: ignore[arg-type]
            horner(self._dcoeffs, idx, tau),  # type: ignore[arg-type]
            horner(self._ddcoeffs, idx, tau),  # type: ignore[arg-type]
        )

    def sample(self, t: Any) -> tuple[Array, Array, Array]:
        """Return ``(q, qd, qdd)`` at time(s) ``t`` [s].

        Times outside ``[0, duration]`` are clamped: before the start the start
        state, after the end the end state (zero velocity and acceleration when the
        motion ends at rest). ``t = 0`` and ``t = duration`` return the stored
        boundary states exactly.

        Args:
            t: a scalar or an (m,) array of times [s].

        Returns:
            ``q, qd, qdd``: (n,) each for scalar ``t``, (m, n) each for an array.

        Raises:
            InvalidArgument: ``t`` is not a finite scalar or 1-D array.
        """
        if isinstance(t, (float, int)) and not isinstance(t, bool):
            tf = float(t) if isinstance(t, float) else as_scalar(t, "t")
            if not math.isfinite(tf):
                raise InvalidArgument(f"t must be finite, got {tf}", argument="t")
            if tf <= 0.0:
                return self.start_state
            if tf >= self.duration:
                return self.end_state
            q, qd, qdd = self._eval(np.array([tf]))
            return q[0], qd[0], qdd[0]
        try:
            ta = np.asarray(t, dtype=float)
        except (TypeError, ValueError) as err:
            raise InvalidArgument(
                f"t must be a number or a 1-D array of times, got {type(t).__name__}",
                argument="t",
            ) from err
        if ta.ndim == 0:
            return self.sample(float(ta))
        if ta.ndim != 1 or not np.isfinite(ta).all():
            raise InvalidArgument(
                f"t must be a finite scalar or an array of shape (m,), got shape "
                f"{ta.shape}",
                argument="t",
            )
        q, qd, qdd = self._eval(ta)
        lo = ta <= 0.0
        hi = ta >= self.duration
        if lo.any():
            q[lo], qd[lo], qdd[lo] = self._start
        if hi.any():
            q[hi], qd[hi], qdd[hi] = self._end
        return q, qd, qdd

    def jerk(self, t: Any) -> Array:
        """Return the jerk ``q⃛`` at time(s) ``t`` [rad/s³], (n,) or (m, n).

        Raises:
            InvalidArgument: ``t`` is not a finite scalar or 1-D array.
        """
        if isinstance(t, (bool, str, bytes)):
            raise InvalidArgument(
                f"t must be a number or a 1-D array of times, got {t!r}", argument="t"
            )
        ta = np.atleast_1d(float_array(t, "t"))
        if ta.ndim != 1 or not np.isfinite(ta).all():
            raise InvalidArgument(
                f"t must be a finite scalar or an array of shape (m,), got {t!r:.80}",
                argument="t",
            )
        self._ensure()
        c3 = deriv(self._ddcoeffs)  # type: ignore[arg-type]
        b = self._breaks
        idx = np.clip(np.searchsorted(b, ta, side="right") - 1, 0, b.size - 2)
        tau = np.clip(ta, 0.0, self.duration) - b[idx]
        out = horner(c3, idx, tau)
        return out[0] if np.ndim(t) == 0 else out

    def __getstate__(self) -> dict[str, Any]:
        """Return the pickle state: the built pieces, never the lazy builder.

        Lazily built trajectories are built first, so every trajectory pickles.
        """
        self._ensure()
        skip = ("_builder",)
        return {
            k: getattr(self, k)
            for k in type(self).__slots__
            if k not in skip and hasattr(self, k)
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore from :meth:`__getstate__`."""
        self._builder = None
        for k, v in state.items():
            setattr(self, k, v)

    def __repr__(self) -> str:
        labels = [s.label for s in self.segments]
        return (
            f"Trajectory(n={self.n}, duration={self.duration:.6g} s, "
            f"segments={labels}, events={[e.name for e in self.events]})"
        )

    # ---------------------------------------------------------- composition
    def shifted_labels(self, offset: float) -> tuple[list[Segment], list[Event]]:
        """Return segments and events with times shifted by ``offset`` [s]."""
        return (
            [Segment(s.label, s.start + offset, s.end + offset) for s in self.segments],
            [Event(e.name, e.time + offset) for e in self.events],
        )

    @staticmethod
    def concatenate(
        trajectories: Sequence[Trajectory],
        *,
        atol: float = 1e-6,
    ) -> Trajectory:
        """Join trajectories end to start into one.

        Segments, events and σ_min profiles are kept, shifted in time; metadata
        dicts are merged (later ones win) and the per-part metadata are kept in
        ``metadata["parts"]``.

        Args:
            trajectories: two or more trajectories with the same ``n``.
            atol: allowed mismatch of position [rad or m], velocity and acceleration
                between the end of one and the start of the next; a finite
                number >= 0.

        Raises:
            InvalidArgument: fewer than one trajectory, different ``n``, a bad
                ``atol`` (NaN would accept any jump), or a discontinuity (the
                message names the pair and the quantity).
        """
        atol = as_scalar(atol, "atol", nonnegative=True)
        trajs = list(trajectories)
        if not trajs or not all(isinstance(x, Trajectory) for x in trajs):
            raise InvalidArgument(
                "trajectories must be a non-empty sequence of Trajectory",
                argument="trajectories",
            )
        check_continuous(
            [(tr.n, tr._start, tr._end) for tr in trajs], atol, "trajectories"
        )
        if len(trajs) == 1:
            return trajs[0]
        breaks, coeffs, segments, events, sigma, metadata = join(trajs)
        return Trajectory(
            breaks,
            coeffs,
            segments=segments,
            events=events,
            sigma=sigma,
            metadata=metadata,
            start_state=trajs[0]._start,
            end_state=trajs[-1]._end,
        )

    def __add__(self, other: Trajectory) -> Trajectory:
        """Return ``Trajectory.concatenate([self, other])``."""
        if not isinstance(other, Trajectory):
            return NotImplemented
        return Trajectory.concatenate([self, other])

    # ------------------------------------------------------------------- files
    def save(self, path: str | Path) -> None:
        """Write the trajectory to ``path`` (``.npz``: float arrays + JSON metadata).

        The file is written exactly at ``path`` (no suffix is added); see
        :mod:`planner.trajectory_file`.

        Raises:
            InvalidArgument: the metadata is not JSON-serialisable, ``path`` is
                not a writable file path (its directory must exist), or the
                write fails (full disk, permissions).
        """
        trajectory_file.save(self, path)

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """Read a trajectory written by :meth:`save` (``allow_pickle=False``).

        Raises:
            TrajectoryFileError: the file is missing, not an ``.npz``, pickled,
                corrupted, of another format, larger than
                :data:`~planner.trajectory_file.MAX_FILE_BYTES` once inflated, or
                with metadata nested too deep.
        """
        return trajectory_file.load(cls, path)

    def with_labels(
        self,
        *,
        segments: Sequence[Any] | None = None,
        events: Sequence[Any] | None = None,
        metadata: dict[str, Any] | None = None,
        waypoint_times: Any = None,
    ) -> Trajectory:
        """Return a copy with segments/events/metadata/waypoint_times replaced."""
        return Trajectory(
            self.breaks,
            self.coeffs,
            segments=self.segments if segments is None else segments,
            events=self.events if events is None else events,
            sigma=self.sigma,
            metadata=self.metadata if metadata is None else metadata,
            start_state=self._start,
            end_state=self._end,
            waypoint_times=(
                self.waypoint_times if waypoint_times is None else waypoint_times
            ),
        )
