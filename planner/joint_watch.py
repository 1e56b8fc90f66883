"""σ_min along a joint-space motion, and the warning when it nears a singularity."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import SingularityWarning
from .trajectory import SigmaProfile, Trajectory

Array = NDArray[np.float64]


def watch_joint_motion(
    robot: Any, traj: Trajectory, label: str, threshold: float
) -> Trajectory:
    """Attach σ_min along a joint-space stage; warn if it nears a singularity.

    A joint-space motion may pass a singular configuration without harm to
    the joints, but the tool loses a direction there; armtrack never lets
    that go unnoticed: the σ_min profile joins the trajectory's and a
    :class:`~planner.errors.SingularityWarning` names the stage, time, σ_min
    and kind.
    """
    m = max(50, int(np.ceil(traj.duration * 200)))
    t = np.linspace(0.0, traj.duration, m)
    Q, _, _ = traj.sample(t)
    sig = sigma_min_batch(robot, Q)
    k = int(np.argmin(sig))
    if sig[k] < threshold:
        rep = robot.singularity(Q[k])
        kind = f" ({rep.kind} singularity)" if rep.kind else ""
        warnings.warn(
            f"{label}: the joint motion passes near a singularity{kind}: "
            f"sigma_min = {sig[k]:.2e} < {threshold:g} at "
            f"t = {t[k]:.3f} s of the stage, q = {np.round(Q[k], 4).tolist()}; "
            "choose another IK branch or a via pose to avoid it",
            SingularityWarning,
            stacklevel=5,
        )
    out = traj.with_labels()
    out.sigma = SigmaProfile(t, t / max(traj.duration, 1e-300), sig)
    return out


def sigma_min_batch(robot: Any, Q: Array) -> Array:
    """Return (m,) σ_min of the task Jacobian at each of the (m, n) configurations.

    The same measure as ``robot.singularity(q).sigma_min`` (smallest singular
    value of the rows ``robot.task_rows`` of the tool Jacobian), one batched SVD.
    """
    J = np.array([robot.jacobian(q) for q in Q])
    rows = getattr(robot, "task_rows", None)
    if rows is not None:
        J = J[:, list(rows)]
    return np.linalg.svd(J, compute_uv=False)[:, -1]
