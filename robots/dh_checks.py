"""Validation of one Denavit–Hartenberg row's numbers (used by :class:`DHLink`).

The bounds are public through :mod:`robots.dh`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import InvalidDHTable
from .validation import _describe

#: Magnitude bounds of a DH row (SI units), checked at construction. Beyond them
#: D(q), C and g overflow to inf/NaN or lose all precision; real arms are orders of
#: magnitude inside. Lengths: ``a``, ``d``, a prismatic ``offset``, ``com`` and
#: prismatic ``qlim`` [m]; angles: ``alpha``, ``theta``, a revolute ``offset`` and
#: revolute ``qlim`` [rad]; masses [kg]; inertias: entries of ``inertia`` and
#: ``motor_inertia`` [kg·m²]; ``gear_ratio``; the symmetric limits ``vlim``,
#: ``alim``, ``jlim``, ``tau_lim``.
MAX_LENGTH = 1e4
MAX_ANGLE = 1e4
MAX_MASS = 1e6
MAX_INERTIA = 1e6
MAX_GEAR_RATIO = 1e4
MAX_LIMIT = 1e12


def number(value: Any, field_name: str, form: str) -> float:
    """Return ``value`` as a float or raise InvalidDHTable saying ``form``."""
    if isinstance(value, (str, bytes, bool)) or value is None:
        raise InvalidDHTable(
            f"DHLink.{field_name} must be {form}, got {_describe(value)}",
            argument=field_name,
        )
    try:
        return float(value)
    except OverflowError as err:  # a Python int beyond the float range
        raise InvalidDHTable(
            f"DHLink.{field_name} must be {form}, got an int too large for a float",
            argument=field_name,
        ) from err
    except (TypeError, ValueError) as err:
        raise InvalidDHTable(
            f"DHLink.{field_name} must be {form}, got {_describe(value)}",
            argument=field_name,
        ) from err


def finite(value: Any, field_name: str, bound: float, unit: str) -> float:
    """Return a finite float with ``|v| <= bound`` or raise naming the field."""
    v = number(value, field_name, "a real number")
    if not math.isfinite(v) or abs(v) > bound:
        raise InvalidDHTable(
            f"DHLink.{field_name} must be finite with |{field_name}| <= {bound:g} "
            f"{unit}, got {v!r}",
            argument=field_name,
        )
    return v


def opt_pair(
    value: Any, field_name: str, bound: float, unit: str
) -> tuple[float, float] | None:
    """Return None or a finite ``(min, max)`` pair within ``bound``, min <= max."""
    if value is None:
        return None
    form = f"(min, max) [{unit}], finite, |value| <= {bound:g}"
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise InvalidDHTable(
            f"DHLink.{field_name} must be {form}, got {_describe(value)}",
            argument=field_name,
        )
    if len(value) != 2:
        raise InvalidDHTable(
            f"DHLink.{field_name} must be {form}, got {len(value)} values",
            argument=field_name,
        )
    lo, hi = (number(x, field_name, form) for x in value)
    for x in (lo, hi):
        if not (math.isfinite(x) and abs(x) <= bound):
            raise InvalidDHTable(
                f"DHLink.{field_name} must be {form}, got {x!r} (an unlimited "
                "joint has qlim=None)",
                argument=field_name,
            )
    if lo > hi:
        raise InvalidDHTable(
            f"DHLink.{field_name} must have min <= max, got min {lo} > max {hi}",
            argument=field_name,
        )
    return (lo, hi)


def opt_positive(value: Any, field_name: str) -> float | None:
    """Return None or a symmetric limit in ``(0, MAX_LIMIT]``."""
    if value is None:
        return None
    v = number(value, field_name, "a positive number or None")
    if not 0 < v <= MAX_LIMIT:  # also catches NaN and inf
        raise InvalidDHTable(
            f"DHLink.{field_name} must be > 0 and <= {MAX_LIMIT:g} (a symmetric "
            f"limit ±value; None for unlimited), got {v}",
            argument=field_name,
        )
    return v


def check_com(value: Any) -> tuple[float, float, float]:
    """Return the centre of mass as 3 floats within ``MAX_LENGTH`` [m]."""
    form = f"3 finite numbers [m] with |value| <= {MAX_LENGTH:g}"
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise InvalidDHTable(
            f"DHLink.com must be {form}, got {_describe(value)}", argument="com"
        )
    if len(value) != 3:
        raise InvalidDHTable(
            f"DHLink.com must be {form}, got {len(value)} values", argument="com"
        )
    x, y, z = (finite(c, "com", MAX_LENGTH, "m") for c in value)
    return (x, y, z)


def check_inertia(value: Any) -> NDArray[np.float64]:
    """Return a read-only symmetric PSD 3x3 inertia (3 moments -> diagonal)."""
    try:
        inertia = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as err:
        raise InvalidDHTable(
            "DHLink.inertia must be a 3x3 matrix (or 3 principal moments), "
            f"got {value!r}",
            argument="inertia",
        ) from err
    if inertia.shape == (3,):
        inertia = np.diag(inertia)
    if inertia.shape != (3, 3):
        raise InvalidDHTable(
            f"DHLink.inertia must be a 3x3 matrix (or 3 principal moments), got shape "
            f"{inertia.shape}",
            argument="inertia",
        )
    if not (np.isfinite(inertia).all() and np.abs(inertia).max() <= MAX_INERTIA):
        raise InvalidDHTable(
            f"DHLink.inertia must be finite with entries <= {MAX_INERTIA:g} kg·m²",
            argument="inertia",
        )
    scale = max(1.0, float(np.abs(inertia).max()))
    if np.abs(inertia - inertia.T).max() > 1e-9 * scale:
        raise InvalidDHTable(
            "DHLink.inertia must be symmetric, got\n" + np.array2string(inertia),
            argument="inertia",
        )
    inertia = 0.5 * (inertia + inertia.T)
    eig = np.linalg.eigvalsh(inertia)
    tol = 1e-12 * scale
    if eig[0] < -tol:
        raise InvalidDHTable(
            f"DHLink.inertia must be positive semi-definite, got eigenvalues {eig}",
            argument="inertia",
        )
    # The triangle inequality of principal moments (I1 + I2 >= I3) is not enforced:
    # published data (Corke's PUMA 560 link 3) violate it, and pinocchio accepts it.
    inertia.setflags(write=False)
    return inertia
