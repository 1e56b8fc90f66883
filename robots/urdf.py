"""URDF in: :func:`from_urdf` (pinocchio's parser); :func:`to_urdf` is re-exported.

``from_urdf`` loads any fixed-base URDF tree of revolute, continuous and
prismatic joints (fixed joints are merged by pinocchio), with grippers, branches
and mimic joints: the arm is a chain of its joints (``joints=``, or the chain
from the root to the tip frame), and every other movable joint is locked through
pinocchio's reduced model (:func:`pinocchio.buildReducedModel`, the collision
``GeometryModel`` reduced with it). The choice of tip frame and joints is
documented in :mod:`robots.urdf_select`, the value checks in
:mod:`robots.urdf_checks`, the derived acceleration and jerk limits in
:mod:`robots.limits_defaults`. Continuous joints are read as revolute joints
without position limits so that joint vectors stay of length ``n``.
"""

from __future__ import annotations

import math
import os
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .errors import InvalidURDF
from .limits_defaults import (
    JERK_RAMP_TIME,
    SOURCE_DERIVED_ACC,
    SOURCE_DERIVED_JERK,
    derived_limits,
)
from .srdf import SRDF, home_values, read_srdf
from .urdf_checks import check_values, parse_root, read_xml, unlimit_continuous
from .urdf_export import to_urdf
from .urdf_select import (
    _support,
    check_chain,
    default_tip,
    find_frame,
    lock_values,
    resolve_joints,
    rest_value,
)

if TYPE_CHECKING:
    from .robot import Robot

#: Name of the frame added at ``tip_frame · tool`` when ``tool`` is given.
TOOL_FRAME = "armtrack_tool"


class DerivedLimitsWarning(UserWarning):
    """A robot file gave no acceleration/jerk limits: armtrack derived them."""


def _package_dirs(package_dirs: Any, file_path: str | None) -> tuple[list[str], int]:
    """User dirs first, then the URDF's folder and its ancestors (``package://``).

    Returns the list and the number of user-given directories at its head.
    """
    if package_dirs is None:
        dirs: list[str] = []
    elif isinstance(package_dirs, (str, os.PathLike)):
        dirs = [os.fspath(package_dirs)]
    else:
        try:
            dirs = [os.fspath(d) for d in package_dirs]
        except TypeError as err:
            raise InvalidURDF(
                "package_dirs must be a directory path or a list of them, got "
                f"{package_dirs!r}",
                argument="package_dirs",
            ) from err
    for d in dirs:
        if not isinstance(d, str) or not os.path.isdir(d):
            raise InvalidURDF(
                f"package_dirs: {d!r} is not a directory", argument="package_dirs"
            )
    n_user = len(dirs)
    if file_path is not None:
        folder = os.path.dirname(os.path.abspath(file_path))
        for _ in range(8):
            dirs.append(folder)
            parent = os.path.dirname(folder)
            if parent == folder:
                break
            folder = parent
    return dirs, n_user


def _build_models(xml: str, collision: bool, dirs: list[str]) -> tuple[pin.Model, Any]:
    try:
        model = pin.buildModelFromXML(xml)
    except (RuntimeError, ValueError) as err:
        raise InvalidURDF(
            f"path: pinocchio could not build the URDF model: {err}", argument="path"
        ) from err
    if model.nq == 0:
        raise InvalidURDF("path: the URDF has no movable joint", argument="path")
    if model.nq != model.nv:
        raise InvalidURDF(
            "path: the URDF has multi-DOF joints (nq != nv)", argument="path"
        )
    geom = None
    if collision:
        try:
            geom = pin.buildGeomFromUrdfString(
                model, xml, pin.GeometryType.COLLISION, package_dirs=dirs
            )
        except (RuntimeError, ValueError) as err:
            raise InvalidURDF(
                f"path: the collision geometry does not load: {err} (searched "
                f"package_dirs {dirs}; pass package_dirs=[...] or collision=False)",
                argument="package_dirs",
            ) from err
    return model, geom


def _select(
    model: pin.Model,
    infos: Mapping[str, Any],
    tip_frame: Any,
    joints: Any,
    srdf: SRDF | None,
) -> tuple[list[int], int]:
    """Return (kept joint ids, tip frame id) of the full model."""
    if joints is not None:
        kept = resolve_joints(model, infos, joints, srdf)
        if tip_frame is None:
            tip = default_tip(model, infos, kept[-1])
        else:
            tip = find_frame(model, tip_frame)
            if kept[-1] not in _support(model, tip):
                raise InvalidURDF(
                    f"tip_frame {tip_frame!r} does not move with the last kept joint "
                    f"{model.names[kept[-1]]!r}",
                    argument="tip_frame",
                )
    else:
        tip = (
            default_tip(model, infos, None)
            if tip_frame is None
            else find_frame(model, tip_frame)
        )
        kept = _support(model, tip)
        if not kept:
            raise InvalidURDF(
                f"tip_frame {model.frames[tip].name!r} does not move (no movable "
                "joint between it and the root)",
                argument="tip_frame",
            )
    check_chain(model, kept, infos)
    return kept, tip


def _reduce(
    model: pin.Model, geom: Any, locked: dict[str, float]
) -> tuple[pin.Model, Any]:
    q_ref = pin.neutral(model)
    ids = []
    for name, value in locked.items():
        j = model.getJointId(name)
        q_ref[model.idx_qs[j]] = value
        ids.append(int(j))
    if not ids:
        return model, geom
    renamed = _unique_frame_names(model)
    reduced = pin.buildReducedModel(model, ids, q_ref)
    for model_ in (model, reduced):
        for i, name in renamed.items():
            frame = model_.frames[i]
            frame.name = name
            model_.frames[i] = frame
    return reduced, None if geom is None else _reduce_geometry(model, reduced, geom)


def _unique_frame_names(model: pin.Model) -> dict[int, str]:
    """Rename (in place) non-joint frames whose name another frame has.

    ``buildReducedModel`` looks frames up by name and raises "Several frames
    match" when a fixed joint and its child link share a name (the Z1's
    ``gripperStator``). Returns {frame index: original name} to restore.
    """
    count: dict[str, int] = {}
    for f in model.frames:
        count[f.name] = count.get(f.name, 0) + 1
    renamed = {}
    for i, f in enumerate(model.frames):
        if count[f.name] > 1 and f.type != pin.FrameType.JOINT:
            renamed[i] = f.name
            f.name = f"{f.name}#armtrack{i}"
            model.frames[i] = f
    return renamed


def _reduce_geometry(full: pin.Model, reduced: pin.Model, geom: Any) -> Any:
    """Move each geometry object onto the reduced model's joints.

    ``buildReducedModel`` keeps every frame at its index (locked joints become
    fixed-joint frames), so an object on frame f moves to f's new parent joint
    with placement ``M_f^red · (M_f^full)⁻¹ · M_obj``. (Pinocchio's own geometry
    reduction looks frames up by name and fails when a fixed joint and its child
    link share a name, as the Z1's ``gripperStator`` does.)
    """
    same = reduced.nframes == full.nframes and all(
        a.name == b.name for a, b in zip(full.frames, reduced.frames, strict=True)
    )
    if not same:  # pragma: no cover - pinocchio changed its frame bookkeeping
        raise InvalidURDF(
            "path: cannot reduce the collision geometry with this pinocchio "
            "version; pass collision=False",
            argument="collision",
        )
    out = geom.copy()
    for obj in out.geometryObjects:
        f = obj.parentFrame
        obj.placement = (
            reduced.frames[f].placement
            * full.frames[f].placement.inverse()
            * obj.placement
        )
        obj.parentJoint = reduced.frames[f].parentJoint
    return out


def _clean_limits(model: pin.Model) -> None:
    """±1e10 (continuous) back to ±inf; zero effort/velocity means not given."""
    lo = np.array(model.lowerPositionLimit)
    hi = np.array(model.upperPositionLimit)
    lo[lo <= -1e9] = -np.inf
    hi[hi >= 1e9] = np.inf
    model.lowerPositionLimit = lo
    model.upperPositionLimit = hi
    eff = np.array(model.effortLimit)
    eff[eff <= 0] = np.inf
    model.effortLimit = eff
    vel = np.array(model.velocityLimit)
    vel[vel <= 0] = np.inf
    model.velocityLimit = vel


def _default_q(
    model: pin.Model, srdf: SRDF | None, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    """SRDF home/ready/default values, else 0, else mid-range (checked)."""
    names = [model.names[j] for j in range(1, model.njoints)]
    home = home_values(srdf, names)
    q = np.array([rest_value(a, b) for a, b in zip(lo, hi, strict=True)])
    for i, name in enumerate(names):
        if name in home:
            if not lo[i] - 1e-9 <= home[name] <= hi[i] + 1e-9:
                raise InvalidURDF(
                    f"srdf: group_state value {home[name]:.6g} of joint {name!r} "
                    f"(joint {i + 1} (index {i})) is outside its limits "
                    f"[{lo[i]:.6g}, {hi[i]:.6g}]",
                    argument="srdf",
                    index=i,
                )
            q[i] = min(max(home[name], lo[i]), hi[i])
    return q


def _limits(
    model: pin.Model, q_home: np.ndarray, alim: Any, jlim: Any, name: str
) -> tuple[np.ndarray, np.ndarray, dict[str, str]]:
    from .validation import as_limit_vector

    n = model.nv
    lim = np.column_stack([model.lowerPositionLimit, model.upperPositionLimit])
    lo = np.where(np.isfinite(lim[:, 0]), lim[:, 0], -math.pi)
    hi = np.where(np.isfinite(lim[:, 1]), lim[:, 1], math.pi)
    a_der, j_der, fallback = derived_limits(model, lo, hi, q_home)
    source = {
        "position": "URDF <limit lower upper> (continuous joints: unlimited)",
        "velocity": "URDF <limit velocity>" + _absent(model.velocityLimit),
        "torque": "URDF <limit effort>" + _absent(model.effortLimit),
    }
    a = a_der if alim is None else as_limit_vector(alim, n, "alim")
    if jlim is not None:
        j = as_limit_vector(jlim, n, "jlim")
    else:
        j = j_der if alim is None else a / JERK_RAMP_TIME
    source["acceleration"] = "given (alim=)" if alim is not None else SOURCE_DERIVED_ACC
    source["jerk"] = "given (jlim=)" if jlim is not None else SOURCE_DERIVED_JERK
    if fallback and alim is None:
        source["acceleration"] += (
            "; fallback constant for joints "
            + ", ".join(str(i + 1) for i in fallback)
            + " (no effort limit or no inertia)"
        )
    if alim is None or jlim is None:
        warnings.warn(
            f"{name}: the URDF gives no acceleration/jerk limits; armtrack derived "
            f"them (alim {np.array2string(a, precision=3)}, jlim "
            f"{np.array2string(j, precision=1)}); see robot.limits_source, or pass "
            "alim=/jlim=",
            DerivedLimitsWarning,
            stacklevel=3,
        )
    return a, j, source


def _absent(values: Any) -> str:
    """'; absent (unlimited) for joints 2, 3' where a limit is inf, else ''."""
    missing = [str(i + 1) for i, v in enumerate(values) if not math.isfinite(v)]
    return f"; absent (unlimited) for joints {', '.join(missing)}" if missing else ""


def _add_tool(model: pin.Model, tip: int, T: np.ndarray) -> int:
    frame = model.frames[tip]
    M = frame.placement * pin.SE3(
        np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3])
    )
    return int(
        model.addFrame(
            pin.Frame(TOOL_FRAME, frame.parentJoint, tip, M, pin.FrameType.OP_FRAME)
        )
    )


def from_urdf(
    path: Any,
    *,
    tip_frame: Any = None,
    tool: Any = None,
    joints: Any = None,
    lock: Mapping[str, float] | None = None,
    srdf: Any = None,
    package_dirs: Any = None,
    gravity: Any = (0.0, 0.0, -9.81),
    alim: Any = None,
    jlim: Any = None,
    collision: bool = True,
) -> Robot:
    """Build a :class:`Robot` from a URDF file (or an XML string).

    Args:
        path: path to a ``.urdf`` file, or the URDF XML text itself (a string
            starting with ``<``, after an optional byte-order mark).
        tip_frame: the frame the tool is attached to: a frame name of any type, or
            ``(name, type)`` when the name is shared (e.g. ``("gripperStator",
            "BODY")``). Default: see :mod:`robots.urdf_select` (``tool0``,
            ``tcp``, ``*_tcp``, ``ee_link``, ... else the end of the longest chain).
        tool: 4x4 offset from the tip frame to the tool frame (default identity).
        joints: the arm joints to keep: a list of joint names, or the name of an
            SRDF group (needs ``srdf``). Default: the movable joints between the
            root and the tip frame. Every other movable joint is locked.
        lock: {joint name: value} [rad or m] for locked joints; others are locked
            at their SRDF group_state value, else 0, else mid-range.
        srdf: SRDF path or XML: groups, group_states (``default_q`` from "home",
            "ready" or "default") and ``disable_collisions`` pairs.
        package_dirs: directories where ``package://`` meshes resolve; the URDF's
            folder and its ancestors are searched after them.
        gravity: (3,) gravity in the world (URDF root) frame [m/s²].
        alim: (n,) acceleration limits [rad/s² or m/s²]; default derived (see
            :mod:`robots.limits_defaults`; a :class:`DerivedLimitsWarning` says so).
        jlim: (n,) jerk limits [rad/s³ or m/s³]; default derived likewise (from
            ``alim`` when that is given).
        collision: load the ``<collision>`` geometry into
            ``robot.collision_model`` (a pinocchio ``GeometryModel``).

    Returns:
        The robot. ``robot.tip_frame``, ``robot.locked_joints``,
        ``robot.limits_source``, ``robot.viscous``/``robot.coulomb`` (URDF
        ``<dynamics damping friction>``), ``robot.collision_model`` and
        ``robot.disabled_collision_pairs`` describe what was loaded.

    Raises:
        InvalidURDF: naming what is wrong: the file (missing, not XML, more than
            ``MAX_URDF_JOINTS`` movable joints, a floating joint, a missing mesh),
            a link or joint value (lower > upper, bad mass/inertia, zero axis), a
            ``joints`` entry (unknown, on two branches, a kept mimic joint), a
            locked joint outside its limits, an unknown or ambiguous ``tip_frame``.
    """
    from .robot import Robot
    from .validation import as_transform, as_vector

    full, geom, infos, sem, file_path, user_dirs = _parse(
        path, srdf, package_dirs, collision
    )
    g = as_vector(gravity, 3, "gravity")
    kept, tip = _select(full, infos, tip_frame, joints, sem)
    locked = [j for j in range(1, full.njoints) if j not in kept]
    locked_values = lock_values(full, infos, locked, lock, sem)
    tip_name, tip_type = full.frames[tip].name, full.frames[tip].type
    model, geom = _reduce(full, geom, locked_values)
    model.gravity = pin.Motion(np.concatenate([g, np.zeros(3)]))
    _clean_limits(model)
    tool_id = int(model.getFrameId(tip_name, tip_type))
    T_tool = np.eye(4) if tool is None else as_transform(tool, "tool")
    if tool is not None:
        tool_id = _add_tool(model, tool_id, T_tool)
    lim = np.column_stack([model.lowerPositionLimit, model.upperPositionLimit])
    q_home = _default_q(model, sem, lim[:, 0], lim[:, 1])
    a, j, source = _limits(model, q_home, alim, jlim, model.name)
    return Robot(
        model,
        tool_frame_id=tool_id,
        joint_types=_joint_types(model),
        name=model.name,
        convention="urdf",
        urdf_path=file_path,
        package_dirs=user_dirs or None,  # the viewer confines meshes to these
        tool=T_tool,
        alim=a,
        jlim=j,
        default_q=q_home,
        limits_source=source,
        tip_frame=tip_name,
        locked_joints=locked_values,
        **_extras(model, geom, sem),
    )


def _parse(path: Any, srdf: Any, package_dirs: Any, collision: Any) -> tuple:
    """Read and check the files; return the full model and what describes it.

    Returns:
        (full pinocchio model, GeometryModel or None, {joint name: JointInfo},
        SRDF or None, URDF file path or None, the user's package dirs).
    """
    xml, file_path = read_xml(path)
    root = parse_root(xml)
    infos = check_values(root)
    unlimit_continuous(root)
    xml = ET.tostring(root, encoding="unicode")
    sem = None if srdf is None else read_srdf(srdf)
    dirs, n_user = _package_dirs(package_dirs, file_path)
    if not isinstance(collision, bool):
        raise InvalidURDF("collision must be True or False", argument="collision")
    full, geom = _build_models(xml, collision, dirs)
    return full, geom, infos, sem, file_path, dirs[:n_user]


def _extras(model: pin.Model, geom: Any, sem: SRDF | None) -> dict[str, Any]:
    """Robot keywords: joint frames, URDF friction, collision geometry, SRDF pairs."""
    return {
        "link_frame_ids": [
            model.getFrameId(model.names[k], pin.FrameType.JOINT)
            for k in range(1, model.njoints)
        ],
        "viscous": np.array(model.damping, dtype=float),
        "coulomb": np.array(model.friction, dtype=float),
        "collision_model": geom,
        "disabled_collision_pairs": () if sem is None else sem.disabled_collisions,
    }


def _joint_types(model: pin.Model) -> list[str]:
    out = []
    for j in range(1, model.njoints):
        short = model.joints[j].shortname()
        if short.startswith("JointModelP"):
            out.append("prismatic")
        elif short.startswith("JointModelR"):
            out.append("revolute")
        else:
            raise InvalidURDF(f"path: unsupported joint type {short}", argument="path")
    for j in range(1, model.njoints):
        if model.parents[j] != j - 1:
            raise InvalidURDF(
                f"path: joint {model.names[j]!r} is not on the chain of the arm",
                argument="joints",
            )
    return out


__all__ = ["DerivedLimitsWarning", "from_urdf", "to_urdf"]
