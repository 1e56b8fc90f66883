"""Pure geometry of the drawn scene: colours, rod and pose matrices, scene records."""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidArgument
from ..validation import as_array, as_scalar

Array = NDArray[np.float64]

ROOT = "/meshcat/armtrack"
"""Scene path under which the viewer draws everything."""

#: distinct link colours (0xRRGGBB), cycled when a robot has more links
PALETTE: tuple[int, ...] = (
    0x1F77B4,
    0xFF7F0E,
    0x2CA02C,
    0xD62728,
    0x9467BD,
    0x8C564B,
    0xE377C2,
    0x17BECF,
    0xBCBD22,
    0x7F7F7F,
)

BASE_COLOR = 0x555555
JOINT_COLOR_MIX = 0.55  # joint cylinders: link colour darkened by this factor
NAME_RE = re.compile(r"^[A-Za-z0-9_.\-]+$")


def rot_x90() -> Array:
    """Rotation taking meshcat's cylinder axis (+y) onto +z."""
    M = np.eye(4)
    M[1:3, 1:3] = [[0.0, -1.0], [1.0, 0.0]]
    return M


RX90 = rot_x90()


def rod_matrix(p0: Array, p1: Array) -> Array:
    """Pose (with scale along y) of a unit meshcat cylinder spanning p0 -> p1."""
    d = p1 - p0
    length = float(np.linalg.norm(d))
    M = np.eye(4)
    M[:3, 3] = 0.5 * (p0 + p1)
    if length < 1e-12:
        M[:3, :3] = np.diag([1.0, 1e-9, 1.0])
        return M
    y = d / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    M[:3, 0] = x
    M[:3, 1] = y * length
    M[:3, 2] = z
    return M


def shade(color: int, factor: float) -> int:
    """Darken a 0xRRGGBB colour by ``factor`` in [0, 1]."""
    r, g, b = (color >> 16) & 255, (color >> 8) & 255, color & 255
    return (int(r * factor) << 16) | (int(g * factor) << 8) | int(b * factor)


def rgb_int(rgba: Sequence[float]) -> int:
    """0xRRGGBB of an RGBA tuple in [0, 1]."""
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


@dataclass
class Kin:
    """World poses needed to place the parts at one configuration."""

    frames: Array  # (n + 1, 4, 4): world pose of frame 0 (base) and frames 1..n
    tool: Array  # (4, 4)
    joints: Array  # (n, 4, 4) pinocchio joint placements oMi (URDF visuals)
    q: Array  # (n,) the configuration


@dataclass
class Part:
    """One drawn object: its path, meshcat object and how to place it."""

    path: str
    obj: Any  # meshcat geometry Object
    place: Any  # callable(_Kin) -> (4, 4) world matrix (may carry scale)
    label: str = ""


@dataclass
class SceneRecord:
    """The latest meshcat command per path (what a replay needs, in order)."""

    objects: dict[str, dict[str, Any]] = field(default_factory=dict)
    transforms: dict[str, dict[str, Any]] = field(default_factory=dict)
    properties: dict[tuple[str, str], dict[str, Any]] = field(default_factory=dict)
    animation: dict[str, Any] | None = None


def quat_xyzw(R: Array) -> Array:
    """Unit quaternion [x, y, z, w] of a rotation matrix (Shepperd's method)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        w, x = 0.25 * s, (R[2, 1] - R[1, 2]) / s
        y, z = (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        w, x = (R[2, 1] - R[1, 2]) / s, 0.25 * s
        y, z = (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        w, x = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s
        y, z = 0.25 * s, (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        w, x = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s
        y, z = (R[1, 2] + R[2, 1]) / s, 0.25 * s
    q = np.array([x, y, z, w])
    return q / np.linalg.norm(q)


def decompose(M: Array) -> tuple[Array, Array, Array]:
    """Split M = [R S | t] into position, quaternion [x, y, z, w] and scale."""
    scale = np.linalg.norm(M[:3, :3], axis=0)
    R = M[:3, :3] / np.where(scale > 0, scale, 1.0)
    return M[:3, 3].copy(), quat_xyzw(R), scale


def sigma_colors(
    values: Any, threshold: float | None = None, *, upper: float | None = None
) -> Array:
    """Map values (e.g. σ_min along a path) to RGB colours, red → yellow → green.

    Values at or below ``threshold`` are pure red (near singular); values at or
    above ``upper`` are pure green (far from singular); in between the colour
    runs linearly red → yellow → green.

    Args:
        values: (m,) finite values.
        threshold: the red end (default: the smallest value).
        upper: the green end (default: the largest value; at least
            ``2 * threshold`` when a positive threshold is given).

    Returns:
        (m, 3) RGB in [0, 1].

    Raises:
        InvalidArgument: values not a finite vector, or bad threshold/upper.
    """
    v = as_array(values, (None,), "values")
    lo = float(v.min()) if threshold is None else as_scalar(threshold, "threshold")
    if upper is None:
        hi = float(v.max()) if v.size else lo + 1.0
        if threshold is not None and lo > 0:
            hi = max(hi, 2.0 * lo)
    else:
        hi = as_scalar(upper, "upper")
    if hi <= lo:
        hi = lo + max(abs(lo), 1.0) * 1e-9 + 1e-12
    u = np.clip((v - lo) / (hi - lo), 0.0, 1.0)
    rgb = np.empty((v.size, 3))
    rgb[:, 0] = np.clip(2.0 * (1.0 - u), 0.0, 1.0)
    rgb[:, 1] = np.clip(2.0 * u, 0.0, 1.0)
    rgb[:, 2] = 0.0
    return rgb


def rod_ends(i: int, axis: int, first: bool) -> Any:
    """Return ``kin -> (p0, p1)``: one of the two rods of link i between frames.

    The offset from frame i-1 to frame i is split along column ``axis`` of frame
    i-1 (2 = z: standard DH's ``d`` then ``a``; 0 = x: modified DH's ``a`` then
    ``d``): ``first`` is the rod along that axis, else the remainder.
    """

    def ends(k: Kin) -> tuple[Array, Array]:
        O0, O1 = k.frames[i - 1, :3, 3], k.frames[i, :3, 3]
        u = k.frames[i - 1, :3, axis]
        corner = O0 + float((O1 - O0) @ u) * u
        return (O0, corner) if first else (corner, O1)

    return ends


def check_name(name: Any) -> str:
    """Return a scene name (letters, digits, ``_.-``) or raise InvalidArgument."""
    if not isinstance(name, str) or not NAME_RE.match(name):
        raise InvalidArgument(
            "name must be a non-empty string of letters, digits, '_', '.', '-', "
            f"got {name!r}",
            argument="name",
        )
    return name


def check_color(color: Any) -> int:
    """Return a 0xRRGGBB colour as an int or raise InvalidArgument."""
    if (
        isinstance(color, bool)
        or not isinstance(color, (int, np.integer))
        or not 0 <= int(color) <= 0xFFFFFF
    ):
        raise InvalidArgument(
            f"color must be an integer 0xRRGGBB in [0, 0xFFFFFF], got {color!r}",
            argument="color",
        )
    return int(color)
