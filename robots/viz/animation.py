"""Meshcat animation clips: each part's pose sampled along a trajectory."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidArgument
from .geometry import Kin, Part, decompose

Array = NDArray[np.float64]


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
