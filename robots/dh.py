r"""Denavit–Hartenberg links, link transforms and :func:`from_dh`.

Conventions (Spong, Hutchinson & Vidyasagar, *Robot Modeling and Control*, §3.2):

* **standard** (default): ``A_i = Rot_z(θ_i) Trans_z(d_i) Trans_x(a_i) Rot_x(α_i)``;
  frame *i* sits at the far end of link *i*, joint *i* moves about/along
  ``z_{i-1}``.
* **modified** (Craig):
  ``A_i = Rot_x(α_{i-1}) Trans_x(a_{i-1}) Rot_z(θ_i) Trans_z(d_i)``;
  row *i* holds ``(a_{i-1}, α_{i-1}, d_i, θ_i)`` and frame *i* sits on joint *i*.

For a revolute joint ``θ_i = q_i + offset + theta`` (the row's ``theta`` is a
constant added to the offset, so a table copied from a book with ``θ_i`` written as
the variable can put 0 there). For a prismatic joint ``d_i = q_i + offset + d``.
Lengths in metres, angles in radians, masses in kg, inertias in kg·m².
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .errors import InvalidArgument, InvalidDHTable

JointType = Literal["revolute", "prismatic"]
_JOINT_TYPES = ("revolute", "prismatic")
#: Default collision radius of a DH link [m] (see :mod:`robots.collision`).
DEFAULT_RADIUS = 0.05


def _finite(value: Any, field_name: str, row: int | None) -> float:
    where = f" (row {row})" if row is not None else ""
    if isinstance(value, (str, bytes, bool)) or value is None:
        raise InvalidDHTable(
            f"DHLink.{field_name}{where} must be a real number, got {value!r}",
            argument=field_name,
        )
    try:
        v = float(value)
    except (TypeError, ValueError) as err:
        raise InvalidDHTable(
            f"DHLink.{field_name}{where} must be a real number, got {value!r}",
            argument=field_name,
        ) from err
    if not math.isfinite(v):
        raise InvalidDHTable(
            f"DHLink.{field_name}{where} must be finite, got {v}", argument=field_name
        )
    return v


def _opt_pair(value: Any, field_name: str) -> tuple[float, float] | None:
    if value is None:
        return None
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as err:
        raise InvalidDHTable(
            f"DHLink.{field_name} must be (min, max), got {value!r}",
            argument=field_name,
        ) from err
    if arr.shape != (2,) or np.isnan(arr).any():
        raise InvalidDHTable(
            f"DHLink.{field_name} must be (min, max) with no NaN, got {value!r}",
            argument=field_name,
        )
    if arr[0] > arr[1]:
        raise InvalidDHTable(
            f"DHLink.{field_name} must have min <= max, "
            f"got min {arr[0]} > max {arr[1]}",
            argument=field_name,
        )
    return (float(arr[0]), float(arr[1]))


def _opt_positive(value: Any, field_name: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, (str, bytes, bool)):
        raise InvalidDHTable(
            f"DHLink.{field_name} must be a positive number or None, got {value!r}",
            argument=field_name,
        )
    try:
        v = float(value)
    except (TypeError, ValueError) as err:
        raise InvalidDHTable(
            f"DHLink.{field_name} must be a positive number or None, got {value!r}",
            argument=field_name,
        ) from err
    if not v > 0:  # also catches NaN
        raise InvalidDHTable(
            f"DHLink.{field_name} must be > 0 (a symmetric limit ±value), got {v}",
            argument=field_name,
        )
    return v


@dataclass(frozen=True)
class DHLink:
    """One row of a Denavit–Hartenberg table plus the link's inertial data.

    Args:
        a: link length a_i [m].
        alpha: link twist α_i [rad].
        d: link offset d_i [m] (constant part for a prismatic joint).
        theta: joint angle θ_i [rad] (constant part for a revolute joint).
        joint: ``"revolute"`` or ``"prismatic"``.
        offset: added to q_i (θ_i = q_i + offset + theta, or d_i = q_i + offset + d).
        qlim: (min, max) joint position limits [rad or m]; None -> unlimited.
        vlim: symmetric velocity limit [rad/s or m/s]; None -> unlimited.
        alim: symmetric acceleration limit [rad/s² or m/s²]; None -> unlimited.
        tau_lim: symmetric torque/force limit [N·m or N]; None -> unlimited.
        mass: link mass [kg], >= 0.
        com: centre of mass in the link's own DH frame *i* [m].
        inertia: 3x3 inertia about the COM, axes of frame *i* [kg·m²]; symmetric
            positive semi-definite (the triangle inequality of principal moments
            is not enforced: published data such as the PUMA 560's violate it).
        motor_inertia: rotor inertia [kg·m²]; the reflected inertia
            ``motor_inertia * gear_ratio**2`` is added to D's diagonal.
        gear_ratio: gear reduction (> 0).
        jlim: symmetric jerk limit [rad/s³ or m/s³]; None -> unlimited.
        radius: collision radius [m] of the link's capsules (around its ``a`` and
            ``d`` segments, see :mod:`robots.collision`), >= 0; 0 gives the link
            no collision geometry.
    """

    a: float
    alpha: float
    d: float
    theta: float
    joint: JointType = "revolute"
    offset: float = 0.0
    qlim: tuple[float, float] | None = None
    vlim: float | None = None
    alim: float | None = None
    tau_lim: float | None = None
    mass: float = 0.0
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: NDArray[np.float64] = field(default_factory=lambda: np.zeros((3, 3)))
    motor_inertia: float = 0.0
    gear_ratio: float = 1.0
    jlim: float | None = None
    radius: float = DEFAULT_RADIUS

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("a", "alpha", "d", "theta", "offset"):
            set_(self, name, _finite(getattr(self, name), name, None))
        if self.joint not in _JOINT_TYPES:
            raise InvalidDHTable(
                f"DHLink.joint must be 'revolute' or 'prismatic', got {self.joint!r}",
                argument="joint",
            )
        set_(self, "qlim", _opt_pair(self.qlim, "qlim"))
        for name in ("vlim", "alim", "tau_lim", "jlim"):
            set_(self, name, _opt_positive(getattr(self, name), name))
        mass = _finite(self.mass, "mass", None)
        if mass < 0:
            raise InvalidDHTable(
                f"DHLink.mass must be >= 0, got {mass}", argument="mass"
            )
        set_(self, "mass", mass)
        try:
            com = np.asarray(self.com, dtype=float)
        except (TypeError, ValueError) as err:
            raise InvalidDHTable(
                f"DHLink.com must be 3 numbers, got {self.com!r}", argument="com"
            ) from err
        if com.shape != (3,) or not np.isfinite(com).all():
            raise InvalidDHTable(
                f"DHLink.com must be 3 finite numbers, got {self.com!r}", argument="com"
            )
        set_(self, "com", tuple(float(c) for c in com))
        set_(self, "inertia", _check_inertia(self.inertia))
        mi = _finite(self.motor_inertia, "motor_inertia", None)
        if mi < 0:
            raise InvalidDHTable(
                f"DHLink.motor_inertia must be >= 0, got {mi}", argument="motor_inertia"
            )
        set_(self, "motor_inertia", mi)
        gr = _finite(self.gear_ratio, "gear_ratio", None)
        if gr <= 0:
            raise InvalidDHTable(
                f"DHLink.gear_ratio must be > 0, got {gr}", argument="gear_ratio"
            )
        set_(self, "gear_ratio", gr)
        radius = _finite(self.radius, "radius", None)
        if radius < 0:
            raise InvalidDHTable(
                f"DHLink.radius must be >= 0 [m], got {radius}", argument="radius"
            )
        set_(self, "radius", radius)

    @property
    def is_revolute(self) -> bool:
        """True for a revolute joint."""
        return self.joint == "revolute"

    def transform(self, q: float, convention: str = "standard") -> NDArray[np.float64]:
        """Return the link transform A_i(q) as a 4x4 array (see module docstring)."""
        if self.is_revolute:
            theta, d = self.theta + self.offset + q, self.d
        else:
            theta, d = self.theta, self.d + self.offset + q
        if convention == "standard":
            return dh_standard(self.a, self.alpha, d, theta)
        if convention == "modified":
            return dh_modified(self.a, self.alpha, d, theta)
        raise InvalidArgument(
            f"convention must be 'standard' or 'modified', got {convention!r}",
            argument="convention",
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, DHLink):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, f), getattr(other, f))
            if f == "inertia"
            else getattr(self, f) == getattr(other, f)
            for f in self.__dataclass_fields__
        )

    __hash__ = None  # type: ignore[assignment]


def _check_inertia(value: Any) -> NDArray[np.float64]:
    try:
        inertia = np.array(value, dtype=float)
    except (TypeError, ValueError) as err:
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
    if not np.isfinite(inertia).all():
        raise InvalidDHTable("DHLink.inertia must be finite", argument="inertia")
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


def dh_standard(a: float, alpha: float, d: float, theta: float) -> NDArray[np.float64]:
    """Return ``Rot_z(θ) Trans_z(d) Trans_x(a) Rot_x(α)`` as a 4x4 array."""
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def dh_modified(a: float, alpha: float, d: float, theta: float) -> NDArray[np.float64]:
    """Return ``Rot_x(α) Trans_x(a) Rot_z(θ) Trans_z(d)`` as a 4x4 array."""
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -d * sa],
            [st * sa, ct * sa, ca, d * ca],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def as_links(links: Sequence[DHLink] | Any) -> list[DHLink]:
    """Validate a DH table given as a sequence of :class:`DHLink`.

    Raises:
        InvalidDHTable: empty, or an element that is not a DHLink.
    """
    if isinstance(links, (str, bytes)) or not hasattr(links, "__iter__"):
        raise InvalidDHTable(
            f"links must be a sequence of DHLink, got {type(links).__name__}",
            argument="links",
        )
    out = list(links)
    if not out:
        raise InvalidDHTable(
            "links must contain at least one DHLink, got none", argument="links"
        )
    for i, link in enumerate(out):
        if not isinstance(link, DHLink):
            raise InvalidDHTable(
                f"links[{i}] must be a DHLink, got {type(link).__name__}",
                argument="links",
                row=i,
            )
    return out
