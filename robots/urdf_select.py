"""Choose the arm inside a URDF tree: the tip frame, the kept and the locked joints.

Tip frame (``from_urdf(tip_frame=None)``): the first BODY or OP frame whose name
matches one of :data:`TIP_PATTERNS`, tried in that order (within one pattern, in
pinocchio's frame order, which is the URDF's depth-first order); when ``joints``
is given only frames that move with the last kept joint are candidates. When no
name matches: the end of the longest chain, i.e. the frame with the most movable
joints between it and the root, then the deepest in the frame tree, among frames
not carried by a hand joint (a name containing one of :data:`HAND_WORDS`, or a
mimic joint or the leader of one); with ``joints`` given, among the frames on
the last kept joint.

Arm joints: ``joints`` when given (names, or an SRDF group name); else the
movable joints between the root and the tip frame. They must lie on one branch.
Every other movable joint is locked (see :func:`lock_values`); a mimic joint
must be locked together with its leader (kept mimic joints are refused).
"""

from __future__ import annotations

import fnmatch
import math
from collections.abc import Mapping
from typing import Any

import pinocchio as pin

from .errors import InvalidURDF
from .srdf import SRDF, any_state_values, group_joints
from .urdf_checks import MOVABLE, JointInfo

#: Tip-frame name patterns (``fnmatch``, case-insensitive), in order of preference.
TIP_PATTERNS = (
    "tool0",
    "tcp",
    "*_tcp",
    "ee_link",
    "end_effector",
    "*_end_effector",
    "flange",
    "tool",
    "eef",
    "*_eef",
    "gripper",
    "*_gripper",
)
#: A movable joint whose name contains one of these is a hand joint (not an arm
#: joint when the tip is the end of the longest chain).
HAND_WORDS = ("finger", "gripper", "jaw")

_LINK_TYPES = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)


def _support(model: pin.Model, fid: int) -> list[int]:
    """Movable joint ids from the root to frame ``fid`` (root first)."""
    return [int(j) for j in model.supports[model.frames[fid].parentJoint]][1:]


def _depth(model: pin.Model, fid: int) -> int:
    depth = 0
    while fid != 0 and depth <= len(model.frames):
        fid = model.frames[fid].parentFrame
        depth += 1
    return depth


def _type_name(frame: pin.Frame) -> str:
    return str(frame.type).rsplit(".", 1)[-1]


def find_frame(model: pin.Model, tip_frame: Any) -> int:
    """Return the frame id named by ``tip_frame`` (a name or ``(name, type)``).

    Raises:
        InvalidURDF: no such frame (the message lists the link frames), or the
            name matches several frames (the message names them and their types;
            pass ``(name, "BODY")`` to choose).
    """
    want_type = None
    if isinstance(tip_frame, tuple) and len(tip_frame) == 2:
        tip_frame, want_type = tip_frame
    if not isinstance(tip_frame, str) or not (
        want_type is None or isinstance(want_type, str)
    ):
        raise InvalidURDF(
            f"tip_frame must be a frame name or (name, type), got {tip_frame!r}",
            argument="tip_frame",
        )
    hits = [
        i
        for i, f in enumerate(model.frames)
        if f.name == tip_frame and (want_type in (None, _type_name(f)))
    ]
    if not hits:
        names = [f.name for f in model.frames if f.type in _LINK_TYPES]
        raise InvalidURDF(
            f"tip_frame {tip_frame!r} is not a frame of the URDF"
            + (f" of type {want_type}" if want_type else "")
            + f"; link frames are {names}",
            argument="tip_frame",
        )
    if len(hits) > 1:
        kinds = ", ".join(
            f"{tip_frame!r} ({_type_name(model.frames[i])}, frame {i})" for i in hits
        )
        raise InvalidURDF(
            f"tip_frame {tip_frame!r} matches {len(hits)} frames: {kinds}; pass "
            f"tip_frame=({tip_frame!r}, TYPE) with TYPE one of those types (CLI: "
            f"--tip {tip_frame}@TYPE)",
            argument="tip_frame",
        )
    return hits[0]


def _by_pattern(model: pin.Model, candidates: list[int]) -> int | None:
    for pattern in TIP_PATTERNS:
        for fid in candidates:
            if fnmatch.fnmatchcase(model.frames[fid].name.lower(), pattern):
                return fid
    return None


def hand_joints(model: pin.Model, infos: Mapping[str, JointInfo]) -> set[int]:
    """Joint ids of hand joints: named with a HAND_WORDS word, mimic or leader."""
    leaders = {i.mimic[0] for i in infos.values() if i.mimic}
    out = set()
    for j in range(1, model.njoints):
        name = model.names[j]
        info = infos.get(name)
        if (
            any(w in name.lower() for w in HAND_WORDS)
            or name in leaders
            or (info is not None and info.mimic)
        ):
            out.add(j)
    return out


def default_tip(
    model: pin.Model, infos: Mapping[str, JointInfo], last_kept: int | None
) -> int:
    """Return the default tip frame id (see the module docstring)."""
    links = [i for i, f in enumerate(model.frames) if f.type in _LINK_TYPES]
    if last_kept is not None:
        links = [i for i in links if last_kept in _support(model, i)]
    fid = _by_pattern(model, links)
    if fid is not None:
        return fid
    if last_kept is not None:
        pool = [i for i in links if model.frames[i].parentJoint == last_kept]
    else:
        hand = hand_joints(model, infos)
        pool = [i for i in links if not hand.intersection(_support(model, i))]
    if not pool:
        raise InvalidURDF(
            "tip_frame: no link frame qualifies as the default tip; pass tip_frame",
            argument="tip_frame",
        )
    return max(pool, key=lambda i: (len(_support(model, i)), _depth(model, i), -i))


def _chain_joints(infos: Mapping[str, JointInfo], base: str, tip: str) -> list[str]:
    """Movable joint names from link ``base`` down to link ``tip`` (SRDF chains)."""
    by_child = {i.child: i for i in infos.values()}
    out: list[str] = []
    link = tip
    while link != base:
        info = by_child.get(link)
        if info is None:
            raise InvalidURDF(
                f"joints: SRDF chain {base!r} -> {tip!r} is not a chain of the URDF",
                argument="joints",
            )
        if info.type in MOVABLE:
            out.append(info.name)
        link = info.parent
    return out[::-1]


def resolve_joints(
    model: pin.Model,
    infos: Mapping[str, JointInfo],
    joints: Any,
    srdf: SRDF | None,
) -> list[int]:
    """Return the kept joint ids for ``joints`` (names or an SRDF group name)."""
    if isinstance(joints, str):
        if srdf is None:
            raise InvalidURDF(
                f"joints={joints!r} names an SRDF group, but no srdf= was given; "
                "pass srdf=PATH or a list of joint names",
                argument="joints",
            )
        link_joint = {i.child: i.name for i in infos.values()}
        names = group_joints(
            srdf, joints, lambda b, t: _chain_joints(infos, b, t), link_joint
        )
    else:
        try:
            names = list(joints)
        except TypeError:
            names = [None]
        if not names or not all(isinstance(n, str) for n in names):
            raise InvalidURDF(
                f"joints must be a non-empty list of joint names or an SRDF group "
                f"name, got {joints!r}",
                argument="joints",
            )
    movable = [model.names[j] for j in range(1, model.njoints)]
    kept = []
    for name in dict.fromkeys(names):
        if name in infos and infos[name].type not in MOVABLE:
            continue  # fixed joints of SRDF groups
        if not model.existJointName(name):
            raise InvalidURDF(
                f"joints: {name!r} is not a joint of the URDF; movable joints are "
                f"{movable}",
                argument="joints",
            )
        kept.append(int(model.getJointId(name)))
    if not kept:
        raise InvalidURDF(f"joints {joints!r} has no movable joint", argument="joints")
    return sorted(kept)


def check_chain(model: pin.Model, kept: list[int], infos: Mapping[str, JointInfo]):
    """Refuse kept joints on two branches, kept mimic joints, split mimic pairs."""
    for a, b in zip(kept, kept[1:], strict=False):
        if a not in model.supports[b]:
            raise InvalidURDF(
                f"joints: {model.names[a]!r} and {model.names[b]!r} are on different "
                "branches of the URDF tree; the kept joints must form one chain",
                argument="joints",
            )
    names = {model.names[j] for j in kept}
    for info in infos.values():
        if info.mimic is None:
            continue
        if info.name in names:
            raise InvalidURDF(
                f"joints: joint {info.name!r} mimics {info.mimic[0]!r}; armtrack "
                "does not keep mimic joints as arm joints (select the arm joints, "
                "e.g. joints=[...] without it, so the hand is locked)",
                argument="joints",
            )
        if info.mimic[0] in names:
            raise InvalidURDF(
                f"joints: {info.mimic[0]!r} is kept but its mimic joint "
                f"{info.name!r} would be locked; lock both (leave "
                f"{info.mimic[0]!r} out of joints)",
                argument="joints",
            )


def lock_values(
    model: pin.Model,
    infos: Mapping[str, JointInfo],
    locked: list[int],
    lock: Any,
    srdf: SRDF | None,
) -> dict[str, float]:
    """Return {joint name: value} for every locked joint, checked against limits.

    Value: ``lock[name]``; else the SRDF group_state value (home, ready, default,
    then any state naming the joint); else 0, or mid-range where 0 is outside
    the limits. A mimic joint follows its leader: ``multiplier · q + offset``.
    """
    lock = _check_lock(model, infos, locked, lock)
    names = [model.names[j] for j in locked]
    from_srdf = any_state_values(srdf, names)
    out: dict[str, float] = {}
    for j in locked:
        name = model.names[j]
        lo = model.lowerPositionLimit[model.idx_qs[j]]
        hi = model.upperPositionLimit[model.idx_qs[j]]
        source = "lock" if name in lock else "srdf" if name in from_srdf else None
        if source == "lock":
            out[name] = lock[name]
        elif source == "srdf":
            out[name] = from_srdf[name]
        else:
            out[name] = rest_value(lo, hi)
    for j in locked:
        info = infos.get(model.names[j])
        if info is not None and info.mimic is not None:
            leader, mult, off = info.mimic
            out[info.name] = mult * out[leader] + off
    for j in locked:
        name = model.names[j]
        lo = model.lowerPositionLimit[model.idx_qs[j]]
        hi = model.upperPositionLimit[model.idx_qs[j]]
        v = out[name]
        tol = 1e-9 * max(1.0, abs(v))
        if not lo - tol <= v <= hi + tol:
            raise InvalidURDF(
                f"lock: locked joint {name!r} at {v:.6g} is outside its limits "
                f"[{lo:.6g}, {hi:.6g}]",
                argument="lock",
            )
    return out


def rest_value(lo: float, hi: float) -> float:
    """0 when inside ``[lo, hi]``, else mid-range (the finite bound if one is inf)."""
    if lo <= 0.0 <= hi:
        return 0.0
    if math.isfinite(lo) and math.isfinite(hi):
        return 0.5 * (lo + hi)
    return lo if math.isfinite(lo) else hi


def _check_lock(
    model: pin.Model, infos: Mapping[str, JointInfo], locked: list[int], lock: Any
) -> dict[str, float]:
    if lock is None:
        return {}
    if not isinstance(lock, Mapping):
        raise InvalidURDF(
            f"lock must be a mapping {{joint name: value}}, got {type(lock).__name__}",
            argument="lock",
        )
    locked_names = {model.names[j] for j in locked}
    out = {}
    for name, value in lock.items():
        if name not in locked_names:
            why = (
                "is kept (an arm joint)"
                if model.existJointName(str(name))
                else ("is not a movable joint of the URDF")
            )
            raise InvalidURDF(
                f"lock: joint {name!r} {why}; locked joints are {sorted(locked_names)}",
                argument="lock",
            )
        if infos.get(name) is not None and infos[name].mimic is not None:
            raise InvalidURDF(
                f"lock: joint {name!r} mimics {infos[name].mimic[0]!r}; lock the "
                "leader, the mimic follows it",
                argument="lock",
            )
        try:
            v = float(value)
        except (TypeError, ValueError):
            v = math.nan
        if isinstance(value, bool) or not math.isfinite(v):
            raise InvalidURDF(
                f"lock: the value of {name!r} must be a finite number, got {value!r}",
                argument="lock",
            )
        out[name] = v
    return out
