"""Boundary validation shared by robots, planner and controllers (public module).

They are deliberately cheap on the happy path (a few hundred nanoseconds for a
float64 vector of the right length) because they guard hot calls such as
``Robot.mass_matrix``.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import InvalidArgument

_ndarray = np.ndarray
_f64 = np.dtype(np.float64)
_hypot = math.hypot

#: Largest accepted norm of a joint-space vector (SI units). Anything larger is
#: unphysical and would overflow the dynamics (D grows with q² for prismatic joints).
MAX_MAGNITUDE = 1e50

#: Longest file name (one path component) accepted for an output file [bytes]
#: (NAME_MAX of Linux, macOS and Windows file systems).
_NAME_MAX = 255


_F64 = np.dtype(np.float64)


def _are_vectors(*arrays: Any) -> bool:
    """True when every argument is a 1-D float64 array in native byte order."""
    for a in arrays:
        if type(a) is not np.ndarray or a.dtype is not _F64 or a.ndim != 1:
            return False
    return True


def _are_small_vectors(*arrays: Any) -> bool:
    """``_are_vectors`` and the norm of all the entries is finite, < MAX_MAGNITUDE."""
    norm = 0.0
    for a in arrays:
        if type(a) is not np.ndarray or a.dtype is not _F64 or a.ndim != 1:
            return False
        norm = math.hypot(norm, *a.tolist())  # (never overflows)
    return norm < MAX_MAGNITUDE


# are_vectors(*arrays) / are_small_vectors(*arrays) -> bool: the cheap tests of
# the hot paths (anything they reject goes to as_vector), compiled in
# robots/_native.c (one call each); the Python forms above without a compiler.
try:
    from ._native import small as are_small_vectors
    from ._native import vectors as are_vectors
except ImportError:  # pragma: no cover - a build without a C compiler
    are_small_vectors, are_vectors = _are_small_vectors, _are_vectors


def _describe(x: Any) -> str:
    if isinstance(x, np.ndarray):
        return f"array of shape {x.shape} and dtype {x.dtype}"
    text = repr(x)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{type(x).__name__} {text}"


def as_vector(
    x: Any, n: int, name: str, *, max_norm: float = MAX_MAGNITUDE
) -> NDArray[np.float64]:
    """Return ``x`` as a finite float64 vector of shape ``(n,)``.

    Args:
        x: array-like of length ``n``.
        n: expected length.
        name: argument name used in the error message.
        max_norm: bound on the vector's norm (default ``MAX_MAGNITUDE``); ``inf``
            checks finiteness only.

    Returns:
        The vector (``x`` itself when it already is a float64 ndarray of shape (n,)).

    Raises:
        InvalidArgument: wrong shape, non-numeric, NaN or inf, or a norm of
            ``max_norm`` (default 1e50) or more.
    """
    if type(x) is _ndarray and x.dtype is _f64 and x.shape == (n,):
        v = x
    else:
        v = as_real_array(x, name, f"a vector of length {n}")
        if v.ndim == 0 and n == 1:
            v = v.reshape(1)
        if v.shape != (n,):
            raise InvalidArgument(
                f"{name} must be a vector of length {n}, got {_describe(x)}",
                argument=name,
            )
        v = np.ascontiguousarray(v)
    # hypot never overflows: it is finite and below MAX_MAGNITUDE exactly when
    # every entry is finite and no larger than MAX_MAGNITUDE / sqrt(n)
    if not _hypot(*v.tolist()) < max_norm:
        _raise_not_finite(v, name, max_norm)
    return v


def _raise_not_finite(v: NDArray[np.float64], name: str, max_norm: float) -> None:
    finite = np.isfinite(v)
    if not finite.all():
        bad = int(np.flatnonzero(~finite)[0])
        raise InvalidArgument(
            f"{name} must be finite, got {v[bad]!r} at index {bad}",
            argument=name,
            index=bad,
        )
    big = np.abs(v) >= max_norm / math.sqrt(max(v.size, 1))
    if big.any():
        bad = int(np.flatnonzero(big)[0])
        raise InvalidArgument(
            f"{name} must have entries of magnitude below {max_norm:.0e} "
            f"(SI units), got {v[bad]!r} at index {bad}",
            argument=name,
            index=bad,
        )


#: numpy dtype kinds that are not numbers (numpy would silently cast them).
_NOT_NUMBERS = {
    "b": "booleans",
    "S": "strings",
    "U": "strings",
    "M": "dates",
    "m": "time differences",
    "V": "raw bytes",
}


def _dtype_kind(x: Any) -> str:
    """Numpy's dtype kind of ``x`` ('f', 'i', 'b', 'U', ...), 'O' if unknown."""
    if isinstance(x, np.ndarray):
        return str(x.dtype.kind)
    try:
        return str(np.asarray(x).dtype.kind)
    except (TypeError, ValueError, OverflowError):
        return "O"


def as_real_array(x: Any, name: str, form: str) -> NDArray[np.float64]:
    """Return ``x`` as a float64 array of any shape (values not checked).

    Args:
        x: numbers (a scalar, nested sequences, an array).
        name: the argument's name for the error message.
        form: what the argument should be, for the message (e.g. ``"a vector
            of length 3"``).

    Raises:
        InvalidArgument: None, strings, bytes, booleans, dates, complex values,
            ragged sequences or anything else that is not real numbers.
    """
    if isinstance(x, (str, bytes)) or x is None:
        raise InvalidArgument(
            f"{name} must be {form}, got {_describe(x)}", argument=name
        )
    kind = _dtype_kind(x)  # ('O' for ragged sequences: the conversion raises)
    if kind == "c":
        raise InvalidArgument(
            f"{name} must be {form} of real numbers, got complex values", argument=name
        )
    if kind in _NOT_NUMBERS:
        raise InvalidArgument(
            f"{name} must be {form} of real numbers, got {_NOT_NUMBERS[kind]} "
            f"({_describe(x)})",
            argument=name,
        )
    try:
        v = np.asarray(x, dtype=np.float64)
    except OverflowError as err:  # a Python int beyond the float range (>= 1e309)
        raise InvalidArgument(
            f"{name} must be {form} of finite numbers, got an int too large for a "
            "float",
            argument=name,
        ) from err
    except (TypeError, ValueError) as err:
        raise InvalidArgument(
            f"{name} must be {form} of numbers, got {_describe(x)}", argument=name
        ) from err
    return v


def as_array(
    x: Any, shape: tuple[int | None, ...], name: str, *, finite: bool = True
) -> NDArray[np.float64]:
    """Return ``x`` as a float64 array whose shape matches ``shape``.

    ``None`` entries of ``shape`` accept any length along that axis.

    Raises:
        InvalidArgument: wrong shape, non-numeric, or (when ``finite``) NaN/inf.
    """
    form = "an array of shape (" + ", ".join(
        "m" if s is None else str(s) for s in shape
    )
    form += ",)" if len(shape) == 1 else ")"
    v = as_real_array(x, name, form)
    if v.ndim != len(shape) or any(
        s is not None and s != d for s, d in zip(shape, v.shape, strict=True)
    ):
        raise InvalidArgument(
            f"{name} must be {form}, got {_describe(x)}", argument=name
        )
    if finite and not np.isfinite(v).all():
        raise InvalidArgument(f"{name} must be finite (no NaN or inf)", argument=name)
    return v


def as_scalar(
    x: Any,
    name: str,
    *,
    positive: bool = False,
    nonnegative: bool = False,
) -> float:
    """Return ``x`` as a finite float, optionally > 0 or >= 0.

    Raises:
        InvalidArgument: not a real number, NaN/inf, or out of range.
    """
    if isinstance(x, (bool, np.bool_)) or isinstance(x, (str, bytes)) or x is None:
        raise InvalidArgument(
            f"{name} must be a real number, got {_describe(x)}", argument=name
        )
    try:
        v = float(x)
    except OverflowError as err:  # a Python int beyond the float range (>= 1e309)
        raise InvalidArgument(
            f"{name} must be finite, got an int too large for a float", argument=name
        ) from err
    except (TypeError, ValueError) as err:
        raise InvalidArgument(
            f"{name} must be a real number, got {_describe(x)}", argument=name
        ) from err
    if not math.isfinite(v):
        raise InvalidArgument(f"{name} must be finite, got {v}", argument=name)
    if positive and v <= 0:
        raise InvalidArgument(f"{name} must be > 0, got {v}", argument=name)
    if nonnegative and v < 0:
        raise InvalidArgument(f"{name} must be >= 0, got {v}", argument=name)
    return v


def as_count(x: Any, name: str, minimum: int = 1) -> int:
    """Return ``x`` as a Python int >= ``minimum`` (an int or numpy integer).

    Raises:
        InvalidArgument: a bool, a float (even 3.0), anything not an integer, or
            an integer below ``minimum``.
    """
    if type(x) is int and x >= minimum:
        return x
    if isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_)):
        if int(x) >= minimum:
            return int(x)
    raise InvalidArgument(
        f"{name} must be an integer >= {minimum}, got {x!r}", argument=name
    )


def trajectory_duration(traj: Any, name: str = "traj") -> float:
    """Return the duration [s] of anything with ``duration`` and ``sample(t)``.

    Raises:
        InvalidArgument: no ``duration`` or no callable ``sample``, or a duration
            that is negative or not finite.
    """
    if not hasattr(traj, "duration") or not callable(getattr(traj, "sample", None)):
        raise InvalidArgument(
            f"{name} must have a duration [s] and a sample(t) -> (q, qd, qdd) "
            f"method, got {type(traj).__name__}",
            argument=name,
        )
    return as_scalar(traj.duration, f"{name}.duration", nonnegative=True)


def as_transform(T: Any, name: str, *, tol: float = 1e-6) -> NDArray[np.float64]:
    """Return ``T`` as a 4x4 rigid transform (orthonormal rotation, det +1).

    Raises:
        InvalidArgument: wrong shape, NaN/inf, last row not (0, 0, 0, 1), or the
            rotation block not orthonormal with determinant +1 within ``tol``.
    """
    M = as_array(T, (4, 4), name)
    if not np.allclose(M[3], (0.0, 0.0, 0.0, 1.0), atol=tol, rtol=0):
        raise InvalidArgument(
            f"{name} must be a rigid transform: last row must be [0, 0, 0, 1], "
            f"got {M[3]}",
            argument=name,
        )
    R = M[:3, :3]
    err = np.abs(R.T @ R - np.eye(3)).max()
    if err > tol or np.linalg.det(R) < 0:
        raise InvalidArgument(
            f"{name} must be a rigid transform: its 3x3 rotation block is not "
            f"orthonormal with det +1 (|R^T R - I| = {err:.2e}, "
            f"det = {np.linalg.det(R):.3f})",
            argument=name,
        )
    return M


def check_bounds(lo: Any, hi: Any, n: int, name: str) -> NDArray[np.float64]:
    """Return an ``(n, 2)`` array of [min, max] bounds, checking min <= max.

    Raises:
        InvalidArgument: shape mismatch, NaN, or some min > max.
    """
    lo_v = as_array(
        np.broadcast_to(np.asarray(lo, dtype=float), (n,)), (n,), name, finite=False
    )
    hi_v = as_array(
        np.broadcast_to(np.asarray(hi, dtype=float), (n,)), (n,), name, finite=False
    )
    if np.isnan(lo_v).any() or np.isnan(hi_v).any():
        raise InvalidArgument(f"{name} must not contain NaN", argument=name)
    bad = np.flatnonzero(lo_v > hi_v)
    if bad.size:
        i = int(bad[0])
        raise InvalidArgument(
            f"{name} must have min <= max for every joint; joint {i} has "
            f"min {lo_v[i]} > max {hi_v[i]}",
            argument=name,
            index=i,
        )
    return np.column_stack([lo_v, hi_v])


def as_limit_vector(x: Any, n: int, name: str) -> NDArray[np.float64]:
    """Return a per-joint positive limit vector (scalar broadcasts); inf allowed.

    Raises:
        InvalidArgument: wrong length, NaN, or a value <= 0.
    """
    if isinstance(x, (str, bytes)):
        raise InvalidArgument(
            f"{name} must be a number or {n} numbers, got {_describe(x)}", argument=name
        )
    try:
        v = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise InvalidArgument(
            f"{name} must be a number or {n} numbers, got {_describe(x)}", argument=name
        ) from err
    if v.ndim == 0:
        v = np.full(n, float(v))
    if v.shape != (n,):
        raise InvalidArgument(
            f"{name} must be a number or a vector of length {n}, got {_describe(x)}",
            argument=name,
        )
    if np.isnan(v).any():
        raise InvalidArgument(f"{name} must not contain NaN", argument=name)
    bad = np.flatnonzero(v <= 0)
    if bad.size:
        i = int(bad[0])
        raise InvalidArgument(
            f"{name} must be > 0 for every joint; joint {i} has {v[i]}",
            argument=name,
            index=i,
        )
    return v.copy()


def as_output_path(path: Any, name: str = "path") -> str:
    """Return ``path`` as a string for a file to write, checking it can be written.

    The file is written exactly where the caller said (no suffix is added), so
    nothing outside the given path is ever touched. ``bytes`` and bytes
    ``os.PathLike`` paths are decoded with :func:`os.fsdecode`. Wrap the write
    itself in :func:`writing` so that an OS failure (a full disk, permissions)
    becomes an :class:`InvalidArgument` too.

    Raises:
        InvalidArgument: not a str/bytes/PathLike, empty, containing a NUL,
            ending with a path separator or naming an existing directory, a
            file name longer than 255 bytes, or a directory that does not exist.
    """
    if not isinstance(path, (str, bytes, os.PathLike)):
        raise InvalidArgument(
            f"{name} must be a file path (str or os.PathLike), got {_describe(path)}",
            argument=name,
        )
    try:
        text = os.fsdecode(os.fspath(path))
    except (TypeError, UnicodeDecodeError) as err:
        raise InvalidArgument(
            f"{name} must be a file path (str or os.PathLike), got {_describe(path)}",
            argument=name,
        ) from err
    shown = repr(text[:120] + ("..." if len(text) > 120 else ""))
    if "\0" in text:
        raise InvalidArgument(
            f"{name} must be a file path without NUL characters, got {shown}",
            argument=name,
        )
    seps = (os.sep, os.altsep) if os.altsep else (os.sep,)
    if not text or text.endswith(seps) or os.path.isdir(text):
        raise InvalidArgument(
            f"{name} must be a file path, got the directory or empty path {shown}",
            argument=name,
        )
    base = os.path.basename(text)
    if len(os.fsencode(base)) > _NAME_MAX:
        raise InvalidArgument(
            f"{name}: the file name must be at most {_NAME_MAX} bytes, got "
            f"{len(os.fsencode(base))} ({shown})",
            argument=name,
        )
    folder = os.path.dirname(os.path.abspath(text))
    if not os.path.isdir(folder):
        raise InvalidArgument(
            f"{name}: directory {folder[:200]!r} does not exist (create it first)",
            argument=name,
        )
    return text


@contextlib.contextmanager
def writing(path: str, name: str = "path") -> Iterator[None]:
    """Turn an ``OSError`` raised while writing ``path`` into an InvalidArgument.

    Example::

        target = as_output_path(path, "path")
        with writing(target, "path"), open(target, "wb") as fh:
            fh.write(data)

    Raises:
        InvalidArgument: the write failed (full disk, permission, ...); the
            message names the argument, the path and the OS reason.
    """
    try:
        yield
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise InvalidArgument(
            f"{name}: cannot write {path[:200]!r}: {reason}", argument=name
        ) from err


__all__ = [
    "as_output_path",
    "writing",
    "as_vector",
    "as_array",
    "as_scalar",
    "as_count",
    "trajectory_duration",
    "as_transform",
    "check_bounds",
    "as_limit_vector",
    "MAX_MAGNITUDE",
]
