"""Meshcat animation clips: each part's pose sampled along a trajectory."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidArgument
from ..validation import trajectory_duration
from .geometry import Kin, Part, decompose

Array = NDArray[np.float64]


def frame_times(traj: Any, fps: float) -> tuple[float, Array]:
    """``traj.duration`` and the frame times: every ``1/fps`` and the end.

    Raises:
        InvalidArgument: ``traj`` lacks ``duration``/``sample`` or its duration
            is negative or not finite.
    """
    duration = trajectory_duration(traj)
    count = int(math.floor(duration * fps + 1e-9)) + 1
    times = np.arange(count) / fps
    if duration - times[-1] > 1e-9:
        times = np.append(times, duration)
    return duration, times


def sample_positions(traj: Any, times: Array, n: int) -> Array:
    """Return ``q`` (m, n) of ``traj`` at ``times`` (m,), vectorised when it can.

    Raises:
        InvalidArgument: samples of the wrong shape, ragged or not finite.
    """
    try:
        Q = np.asarray(traj.sample(times)[0], dtype=float)
    except Exception:  # noqa: BLE001 - fall back to scalar sampling
        Q = None
    if Q is None or Q.shape != (times.size, n):
        rows = []
        for t in times:
            rows.append(np.asarray(traj.sample(float(t))[0], dtype=float))
        try:
            Q = np.array(rows, dtype=float)
        except ValueError as err:
            raise InvalidArgument(
                f"traj.sample(t) must return q of shape ({n},), got ragged samples",
                argument="traj",
            ) from err
    if Q.shape != (times.size, n):
        raise InvalidArgument(
            f"traj.sample(t) must return q of shape ({n},) (or ({times.size}, {n}) "
            f"for {times.size} times), got shape {Q.shape}",
            argument="traj",
        )
    if not np.isfinite(Q).all():
        bad = int(np.flatnonzero(~np.isfinite(Q).all(axis=1))[0])
        raise InvalidArgument(
            f"traj.sample(t) returned a non-finite q at t = {times[bad]:.6g} s",
            argument="traj",
        )
    return Q


def held_interval(traj: Any, duration: float) -> tuple[float, float] | None:
    """``(t_grasp, t_release)`` from ``traj.events``, or None without a grasp.

    The first event named ``"grasp"`` and the first ``"release"`` after it (the
    end of the trajectory when there is none) — the events that
    :func:`planner.pick_and_place` and the ``Task`` builder mark.
    """
    events = sorted(
        (float(e.time), str(e.name))
        for e in getattr(traj, "events", ()) or ()
        if hasattr(e, "time") and hasattr(e, "name")
    )
    grasp = next((t for t, name in events if name == "grasp"), None)
    if grasp is None:
        return None
    grasp = min(max(grasp, 0.0), duration)
    release = next((t for t, n in events if n == "release" and t >= grasp), duration)
    return grasp, min(release, duration)


def held_frames(
    times: Array, frames: Sequence[Kin], hold: tuple[float, float], kin_at: Any
) -> tuple[list[Kin], Kin]:
    """The frames that place a held object, and the one it rests at first.

    Outside ``hold`` the object rests where the tool was at the grasp (before)
    and at the release (after): the frames there are the tool's at those times
    (``kin_at(t)``); inside they are ``frames``.
    """
    at_grasp, at_release = kin_at(hold[0]), kin_at(hold[1])
    out = [
        at_grasp if t < hold[0] else at_release if t > hold[1] else kin
        for t, kin in zip(times, frames, strict=True)
    ]
    return out, at_grasp


def part_clip(
    mc: Any, part: Part, frames: Sequence[Kin], times: Array, fps: float
) -> Any:
    """Return the meshcat AnimationClip of one part over the sampled ``frames``.

    Position, quaternion (kept on one hemisphere so slerp takes the short way)
    and scale tracks keyed at ``times * fps``.
    """
    poses = [decompose(part.place(kin)) for kin in frames]
    keys = [float(t * fps) for t in times]
    pos = [list(map(float, f[0])) for f in poses]
    quats = [f[1] for f in poses]
    for k in range(1, len(quats)):
        if float(quats[k] @ quats[k - 1]) < 0:
            quats[k] = -quats[k]
    scl = [list(map(float, f[2])) for f in poses]
    track = mc.animation.AnimationTrack
    clip = mc.animation.AnimationClip(fps=fps)
    clip.tracks = {
        "position": track("position", "vector3", keys, pos),
        "quaternion": track(
            "quaternion", "quaternion", keys, [list(map(float, q)) for q in quats]
        ),
        "scale": track("scale", "vector3", keys, scl),
    }
    return clip


def animation_clips(
    mc: Any,
    parts: Sequence[Part],
    held: tuple[Sequence[Part], tuple[float, float] | None],
    times: Array,
    frames: Sequence[Kin],
    fps: float,
    kin_at: Any,
) -> tuple[dict[str, Any], Kin | None]:
    """The clip of every part (by its path), and where held objects rest first.

    ``held`` is ``(parts of held objects, (t_grasp, t_release) or None)``: with
    an interval those parts are placed by :func:`held_frames` (``kin_at(t)``
    gives the frames at a time) and the second value is their frames before
    the grasp; otherwise every part follows ``frames`` and it is None.
    """
    held_parts, hold = held
    placing = {id(p): frames for p in parts}
    rest = None
    if hold is not None:
        held_at, rest = held_frames(times, frames, hold, kin_at)
        placing.update({id(p): held_at for p in held_parts})
    clips = {p.path: part_clip(mc, p, placing[id(p)], times, fps) for p in parts}
    return clips, rest
