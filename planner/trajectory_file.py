"""Trajectory files: :func:`save` and :func:`load` of a ``.npz`` without pickle.

A file holds plain float arrays (``breaks``, ``coeffs``, ``start``, ``end`` and
optionally ``sigma``, ``waypoint_times``) plus one JSON string ``meta`` (format tag,
segments, events, metadata). :func:`load` first checks the zip members' names and
declared (uncompressed) sizes against :data:`MAX_FILE_BYTES` — a decompression
bomb is refused before any byte is inflated — then reads with
``allow_pickle=False``; metadata nested deeper than
:data:`~planner.trajectory_parts.MAX_METADATA_DEPTH` is refused.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from robots.errors import InvalidArgument
from robots.validation import as_output_path, writing

from .trajectory_parts import SigmaProfile

_FORMAT = "armtrack.trajectory/1"
_MEMBERS = frozenset(
    {
        "breaks.npy",
        "coeffs.npy",
        "start.npy",
        "end.npy",
        "meta.npy",
        "sigma.npy",
        "waypoint_times.npy",
    }
)

#: Largest total declared (uncompressed) size of a trajectory file's members that
#: :meth:`Trajectory.load` reads [bytes] (≈ 4 million intervals of a degree-6,
#: 6-joint trajectory).
MAX_FILE_BYTES = 1 << 30


class TrajectoryFileError(InvalidArgument):
    """A trajectory file is missing, corrupted, pickled, or of an unknown format."""


def save(traj: Any, path: str | Path) -> None:
    """Write ``traj`` to ``path`` (``.npz``: float arrays + JSON metadata).

    The file is written exactly at ``path`` (no suffix is added).

    Raises:
        InvalidArgument: the metadata is not JSON-serialisable, ``path`` is
            not a writable file path (its directory must exist), or the
            write fails (full disk, permissions).
    """
    meta = {
        "format": _FORMAT,
        "segments": [[s.label, s.start, s.end] for s in traj.segments],
        "events": [[e.name, e.time] for e in traj.events],
        "metadata": traj.metadata,
    }
    try:
        text = json.dumps(meta)
    except (TypeError, ValueError) as err:
        raise InvalidArgument(
            f"metadata must be JSON-serialisable to save a trajectory: {err}",
            argument="metadata",
        ) from err
    arrays: dict[str, Any] = {
        "breaks": traj.breaks,
        "coeffs": traj.coeffs,
        "start": np.stack(traj._start),
        "end": np.stack(traj._end),
        "meta": np.array(text),
    }
    if traj.sigma is not None:
        arrays["sigma"] = np.stack([traj.sigma.t, traj.sigma.s, traj.sigma.sigma_min])
    if traj.waypoint_times is not None:
        arrays["waypoint_times"] = traj.waypoint_times
    target = as_output_path(path, "path")
    with writing(target, "path"), open(target, "wb") as fh:
        np.savez(fh, **arrays)


def load(cls: Any, path: str | Path) -> Any:
    """Read a ``cls`` trajectory written by :func:`save` (``allow_pickle=False``).

    Raises:
        TrajectoryFileError: the file is missing, not an ``.npz``, pickled,
            corrupted, of another format, larger than :data:`MAX_FILE_BYTES`
            once inflated, or with metadata nested deeper than
            :data:`MAX_METADATA_DEPTH`.
    """
    check_members(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            breaks = np.array(data["breaks"], dtype=float)
            coeffs = np.array(data["coeffs"], dtype=float)
            start = np.array(data["start"], dtype=float)
            end = np.array(data["end"], dtype=float)
            meta = json.loads(str(data["meta"]))
            sig = (
                np.array(data["sigma"], dtype=float) if "sigma" in data.files else None
            )
            wpt = (
                np.array(data["waypoint_times"], dtype=float)
                if "waypoint_times" in data.files
                else None
            )
    except (
        OSError,
        ValueError,
        KeyError,
        EOFError,
        zipfile.BadZipFile,
        TypeError,
        RecursionError,
    ) as err:
        raise TrajectoryFileError(
            f"path must name an armtrack trajectory .npz file (saved by "
            f"Trajectory.save, readable without pickle); {str(path)!r} is not: "
            f"{err}",
            argument="path",
        ) from err
    if not isinstance(meta, dict) or meta.get("format") != _FORMAT:
        raise TrajectoryFileError(
            f"path must name an armtrack trajectory file of format {_FORMAT!r}",
            argument="path",
        )
    try:
        sigma = None if sig is None else SigmaProfile(sig[0], sig[1], sig[2])
        return cls(
            breaks,
            coeffs,
            segments=[tuple(s) for s in meta["segments"]],
            events=[tuple(e) for e in meta["events"]],
            sigma=sigma,
            metadata=meta["metadata"],
            start_state=(start[0], start[1], start[2]),
            end_state=(end[0], end[1], end[2]),
            waypoint_times=wpt,
        )
    except (InvalidArgument, KeyError, IndexError, TypeError, ValueError) as err:
        raise TrajectoryFileError(
            f"path must name a valid armtrack trajectory file; {str(path)!r} "
            f"has inconsistent contents: {err}",
            argument="path",
        ) from err


def check_members(path: Any) -> None:
    """Refuse a file whose zip members would inflate beyond MAX_FILE_BYTES."""
    if not isinstance(path, (str, bytes, os.PathLike)):
        raise TrajectoryFileError(
            f"path must name an armtrack trajectory .npz file (str or os.PathLike), "
            f"got {type(path).__name__}",
            argument="path",
        )
    try:
        with zipfile.ZipFile(path) as z:
            infos = z.infolist()
    except (OSError, zipfile.BadZipFile, ValueError, TypeError) as err:
        raise TrajectoryFileError(
            f"path must name an armtrack trajectory .npz file (saved by "
            f"Trajectory.save); {str(path)[:200]!r} is not: {err}",
            argument="path",
        ) from err
    names = {i.filename for i in infos}
    total = sum(i.file_size for i in infos)
    if not names <= _MEMBERS or total > MAX_FILE_BYTES:
        raise TrajectoryFileError(
            f"path must name an armtrack trajectory .npz file of at most "
            f"{MAX_FILE_BYTES} bytes inflated with members {sorted(_MEMBERS)}; "
            f"{str(path)[:200]!r} declares {total} bytes in "
            f"{sorted(names)[:10]}",
            argument="path",
        )
