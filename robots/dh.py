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
import pinocchio as pin
from numpy.typing import NDArray

from .dh_checks import (
    MAX_ANGLE,
    MAX_GEAR_RATIO,
    MAX_INERTIA,
    MAX_LENGTH,
    MAX_MASS,
    check_com,
    check_inertia,
    finite,
    opt_pair,
    opt_positive,
)
from .errors import InvalidArgument, InvalidDHTable
from .robot import MAX_JOINTS, Robot
from .validation import _describe, as_transform, as_vector

JointType = Literal["revolute", "prismatic"]
_JOINT_TYPES = ("revolute", "prismatic")
#: Default collision radius of a DH link [m] (see :mod:`robots.collision`).
DEFAULT_RADIUS = 0.05


@dataclass(frozen=True)
class DHLink:
    """One row of a Denavit–Hartenberg table plus the link's inertial data.

    Args:
        a: link length a_i [m].
        alpha: link twist α_i [rad].
        d: link offset d_i [m] (constant part for a prismatic joint).
        theta: joint angle θ_i [rad] (constant part for a revolute joint);
            default 0.
        joint: ``"revolute"`` or ``"prismatic"``.
        offset: added to q_i (θ_i = q_i + offset + theta, or d_i = q_i + offset + d).
        qlim: (min, max) joint position limits [rad or m], finite; None ->
            unlimited (a continuous revolute joint). Infinite values are refused:
            write None for no limit, or e.g. ``(-2π, 2π)`` for a bounded turn count.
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

    Every number must be finite and within the bounds of :mod:`robots.dh_checks`
    (:data:`MAX_LENGTH` m, :data:`MAX_ANGLE` rad, :data:`MAX_MASS` kg,
    :data:`MAX_INERTIA` kg·m², :data:`MAX_GEAR_RATIO`, :data:`MAX_LIMIT` for the
    symmetric limits); beyond them the dynamics would overflow.

    Raises:
        InvalidDHTable: a field that is not a number of the expected form, is
            non-finite, out of its bound or range, naming the field.
    """

    a: float
    alpha: float
    d: float
    theta: float = 0.0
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
        if self.joint not in _JOINT_TYPES:
            raise InvalidDHTable(
                f"DHLink.joint must be 'revolute' or 'prismatic', got "
                f"{_describe(self.joint)}",
                argument="joint",
            )
        rev = self.joint == "revolute"
        for name, bound, unit in (
            ("a", MAX_LENGTH, "m"),
            ("alpha", MAX_ANGLE, "rad"),
            ("d", MAX_LENGTH, "m"),
            ("theta", MAX_ANGLE, "rad"),
            ("offset", *((MAX_ANGLE, "rad") if rev else (MAX_LENGTH, "m"))),
        ):
            set_(self, name, finite(getattr(self, name), name, bound, unit))
        qbound, qunit = (MAX_ANGLE, "rad") if rev else (MAX_LENGTH, "m")
        set_(self, "qlim", opt_pair(self.qlim, "qlim", qbound, qunit))
        for name in ("vlim", "alim", "tau_lim", "jlim"):
            set_(self, name, opt_positive(getattr(self, name), name))
        for name, bound, unit in (
            ("mass", MAX_MASS, "kg"),
            ("motor_inertia", MAX_INERTIA, "kg·m²"),
        ):
            v = finite(getattr(self, name), name, bound, unit)
            if v < 0:
                raise InvalidDHTable(
                    f"DHLink.{name} must be >= 0, got {v}", argument=name
                )
            set_(self, name, v)
        set_(self, "com", check_com(self.com))
        set_(self, "inertia", check_inertia(self.inertia))
        gr = finite(self.gear_ratio, "gear_ratio", MAX_GEAR_RATIO, "")
        if gr <= 0:
            raise InvalidDHTable(
                f"DHLink.gear_ratio must be > 0, got {gr}", argument="gear_ratio"
            )
        set_(self, "gear_ratio", gr)
        radius = finite(self.radius, "radius", MAX_LENGTH, "m")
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
        InvalidDHTable: empty, longer than :data:`robots.robot.MAX_JOINTS`, or an
            element that is not a DHLink.
    """
    if isinstance(links, (str, bytes)) or not hasattr(links, "__iter__"):
        raise InvalidDHTable(
            f"links must be a sequence of DHLink, got {type(links).__name__}",
            argument="links",
        )
    out = list(links)
    if len(out) > MAX_JOINTS:
        raise InvalidDHTable(
            f"links has {len(out)} rows; armtrack handles at most "
            f"MAX_JOINTS = {MAX_JOINTS} joints",
            argument="links",
        )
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


def _se3(T: NDArray[np.float64]) -> pin.SE3:
    return pin.SE3(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def _rot_x(alpha: float) -> pin.SE3:
    c, s = math.cos(alpha), math.sin(alpha)
    return pin.SE3(
        np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=float), np.zeros(3)
    )


def _rot_z(theta: float) -> pin.SE3:
    c, s = math.cos(theta), math.sin(theta)
    return pin.SE3(
        np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=float), np.zeros(3)
    )


def _trans(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([x, y, z], dtype=float))


def from_dh(
    links: Sequence[DHLink],
    *,
    name: str = "",
    gravity: Any = (0.0, 0.0, -9.81),
    base: Any = None,
    tool: Any = None,
    convention: str = "standard",
    structure: str | None = None,
    default_q: Any = None,
    task_rows: Sequence[int] | None = None,
) -> Robot:
    """Build a :class:`Robot` from a Denavit–Hartenberg table.

    Args:
        links: the DH rows, joint 1 first (see :mod:`robots.dh` for conventions).
        name: robot name.
        gravity: (3,) gravity vector in the world frame [m/s²].
        base: 4x4 pose of DH frame 0 in the world frame (default identity).
        tool: 4x4 transform from the last DH frame (flange) to the tool frame.
        convention: ``"standard"`` (Spong, default) or ``"modified"`` (Craig).
        structure: optional structure tag used to name singularities
            (``"elbow_spherical_wrist"``, ``"ur"``...).
        default_q: a home configuration (n,), finite and inside each row's qlim;
            default zeros.
        task_rows: rows of the 6xn Jacobian that form the task (default all six):
            distinct integers 0..5, e.g. ``(0, 1)`` for a planar arm positioning
            its tool in x-y. IK and singularity measures use these rows.

    Returns:
        The robot; its pinocchio model has one 1-DOF joint per row, frames
        ``dh1..dhn`` at the DH frames and ``tool`` at the tool.

    Raises:
        InvalidDHTable: an element is not a DHLink, the table is empty, or it
            has more than :data:`robots.robot.MAX_JOINTS` rows.
        InvalidArgument: bad gravity, base, tool, convention, default_q or
            task_rows.
    """
    rows = as_links(links)
    if convention not in ("standard", "modified"):
        raise InvalidArgument(
            f"convention must be 'standard' or 'modified', got {convention!r}",
            argument="convention",
        )
    g = as_vector(gravity, 3, "gravity")
    T_base = np.eye(4) if base is None else as_transform(base, "base")
    T_tool = np.eye(4) if tool is None else as_transform(tool, "tool")

    model, tool_fid, link_frames = _dh_model(rows, convention, g, T_base, T_tool)
    model.name = name or "dh_robot"
    q_home = None if default_q is None else _home(default_q, rows)
    rows_task = None if task_rows is None else _task_rows(task_rows)

    def _lim(attr: str) -> NDArray[np.float64]:
        return np.array(
            [getattr(L, attr) if getattr(L, attr) is not None else np.inf for L in rows]
        )

    return Robot(
        model,
        tool_frame_id=tool_fid,
        link_frame_ids=link_frames,
        joint_types=[L.joint for L in rows],
        name=name or "dh_robot",
        links=rows,
        convention=convention,
        base=T_base,
        tool=T_tool,
        alim=_lim("alim"),
        jlim=_lim("jlim"),
        structure=structure,
        default_q=q_home,
        task_rows=rows_task,
    )


def _dh_model(
    rows: list[DHLink],
    convention: str,
    g: NDArray[np.float64],
    T_base: NDArray[np.float64],
    T_tool: NDArray[np.float64],
) -> tuple[pin.Model, int, list[int]]:
    """Return the pinocchio model, its tool frame id and the DH frame ids."""
    model = pin.Model()
    model.gravity = pin.Motion(np.concatenate([g, np.zeros(3)]))
    parent, parent_frame, pre = 0, 0, _se3(T_base)
    link_frames: list[int] = []
    post = pin.SE3.Identity()
    for i, L in enumerate(rows):
        parent, parent_frame, fid, post = _add_row(
            model, L, i, pre, parent, parent_frame, convention
        )
        link_frames.append(fid)
        pre = post if convention == "standard" else pin.SE3.Identity()
    tool = pin.Frame(
        "tool", parent, link_frames[-1], post * _se3(T_tool), pin.FrameType.OP_FRAME
    )
    tool_fid = model.addFrame(tool)
    model.armature = np.array([L.motor_inertia * L.gear_ratio**2 for L in rows])
    return model, tool_fid, link_frames


def _add_row(
    model: pin.Model,
    L: DHLink,
    i: int,
    pre: pin.SE3,
    parent: int,
    parent_frame: int,
    convention: str,
) -> tuple[int, int, int, pin.SE3]:
    """Add DH row ``i`` as joint, body and frames; return (joint, body, dh, post)."""
    if convention == "standard":
        post = _trans(x=L.a) * _rot_x(L.alpha)
        fixed_pre = pre
    else:
        fixed_pre = pre * _rot_x(L.alpha) * _trans(x=L.a)
        post = pin.SE3.Identity()
    if L.is_revolute:
        placement = fixed_pre * _rot_z(L.theta + L.offset) * _trans(z=L.d)
        jmodel = pin.JointModelRZ()
    else:
        placement = fixed_pre * _rot_z(L.theta) * _trans(z=L.d + L.offset)
        jmodel = pin.JointModelPZ()
    lo, hi = L.qlim if L.qlim is not None else (-np.inf, np.inf)
    vmax = L.vlim if L.vlim is not None else np.inf
    tmax = L.tau_lim if L.tau_lim is not None else np.inf
    jid = model.addJoint(
        parent,
        jmodel,
        placement,
        f"joint{i + 1}",
        np.array([tmax]),
        np.array([vmax]),
        np.array([lo]),
        np.array([hi]),
    )
    inertia_i = pin.Inertia(L.mass, np.array(L.com), np.array(L.inertia))
    model.appendBodyToJoint(jid, post.act(inertia_i), pin.SE3.Identity())
    jframe = model.addJointFrame(jid, parent_frame)
    body = model.addFrame(
        pin.Frame(f"link{i + 1}", jid, jframe, pin.SE3.Identity(), pin.FrameType.BODY)
    )
    fid = model.addFrame(
        pin.Frame(f"dh{i + 1}", jid, body, post, pin.FrameType.OP_FRAME)
    )
    return jid, body, fid, post


def _home(default_q: Any, rows: list[DHLink]) -> NDArray[np.float64]:
    """Validate a home configuration: length n, finite, inside each row's qlim."""
    q = as_vector(default_q, len(rows), "default_q")
    for i, L in enumerate(rows):
        if L.qlim is not None and not L.qlim[0] <= q[i] <= L.qlim[1]:
            raise InvalidArgument(
                f"default_q of joint {i + 1} (index {i}) is {q[i]:g}, outside its "
                f"qlim [{L.qlim[0]:g}, {L.qlim[1]:g}]",
                argument="default_q",
                index=i,
            )
    return q


def _task_rows(task_rows: Any) -> tuple[int, ...]:
    """Validate task rows: distinct integers in 0..5 (rows of the 6xn Jacobian)."""
    if isinstance(task_rows, (str, bytes)) or not hasattr(task_rows, "__iter__"):
        raise InvalidArgument(
            f"task_rows must be a sequence of Jacobian row indices 0..5, got "
            f"{task_rows!r}",
            argument="task_rows",
        )
    out: list[int] = []
    for r in task_rows:
        if isinstance(r, bool) or not isinstance(r, (int, np.integer)):
            raise InvalidArgument(
                f"task_rows must hold integers 0..5, got {r!r}", argument="task_rows"
            )
        if not 0 <= int(r) <= 5:
            raise InvalidArgument(
                f"task_rows entries must be 0..5 (rows [vx vy vz wx wy wz] of J), "
                f"got {int(r)}",
                argument="task_rows",
            )
        out.append(int(r))
    if not out or len(set(out)) != len(out):
        raise InvalidArgument(
            f"task_rows must be distinct and non-empty, got {out}",
            argument="task_rows",
        )
    return tuple(out)
