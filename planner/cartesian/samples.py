"""Joint samples of a Cartesian path, and what following and continuation share.

:class:`CartesianSamples` is the result of solving a sampled tool path to joint
space; :class:`SampleList` collects it sample by sample. The helpers compute
the tool pose error (``[p_d − p; log(R_d Rᵀ)]``), unwrap revolute joints toward
a reference and build the errors that name the path parameter and pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..errors import PlanningError, SingularPath

Array = NDArray[np.float64]


@dataclass
class CartesianSamples:
    """A Cartesian path solved to joint space sample by sample.

    Attributes:
        s: (m,) path parameter in [0, 1].
        poses: (m, 4, 4) target tool poses.
        q: (m, n) joint solutions (continuous: no branch flips).
        sigma_min: (m,) σ_min of the task Jacobian at each solution.
        pos_error: (m,) tool position error [m].
        rot_error: (m,) tool rotation error [rad].
        deviation: largest position error accepted (``"damp"``) [m].
        singular: (m,) True where σ_min < threshold.
    """

    s: Array
    poses: Array
    q: Array
    sigma_min: Array
    pos_error: Array
    rot_error: Array
    deviation: float = 0.0
    singular: Array = field(default_factory=lambda: np.zeros(0, bool))


class SampleList:
    """Accepted samples, appended in path order (``build`` makes the result)."""

    def __init__(self, q: Array, s: float, T: Array, sigma: float) -> None:
        self.qs = [q.copy()]
        self.ss = [float(s)]
        self.Ts = [T]
        self.sig = [float(sigma)]
        self.perr = [0.0]
        self.rerr = [0.0]

    def append(
        self, q: Array, s: float, T: Array, sigma: float, pe: float, re: float
    ) -> None:
        """Append one sample (joint solution, parameter, target, σ_min, errors)."""
        self.qs.append(q)
        self.ss.append(s)
        self.Ts.append(T)
        self.sig.append(sigma)
        self.perr.append(pe)
        self.rerr.append(re)

    def extrapolate(self, sk: float) -> Array | None:
        """Linear extrapolation of the last two samples to ``sk`` (None: one sample)."""
        qs, ss = self.qs, self.ss
        if len(qs) < 2 or not ss[-1] > ss[-2]:
            return None
        return qs[-1] + (qs[-1] - qs[-2]) * (sk - ss[-1]) / (ss[-1] - ss[-2])

    def build(self, threshold: float, deviation: float = 0.0) -> CartesianSamples:
        """Return the :class:`CartesianSamples` (``singular``: σ_min < threshold)."""
        sig = np.array(self.sig)
        return CartesianSamples(
            s=np.array(self.ss),
            poses=np.array(self.Ts),
            q=np.array(self.qs),
            sigma_min=sig,
            pos_error=np.array(self.perr),
            rot_error=np.array(self.rerr),
            deviation=deviation,
            singular=sig < threshold,
        )


def task_rows(robot: Any) -> list[int]:
    """Return the rows of the 6-row task the robot controls (all six by default)."""
    rows = getattr(robot, "task_rows", None)
    return list(range(6)) if rows is None else list(rows)


def pose_error(T: Array, Td: Array) -> Array:
    """Return the (6,) error ``[p_d − p; log(R_d Rᵀ)]`` of pose T toward Td [m, rad]."""
    e = np.empty(6)
    e[:3] = Td[:3, 3] - T[:3, 3]
    e[3:] = pin.log3(Td[:3, :3] @ T[:3, :3].T)
    return e


def revolute_mask(robot: Any, n: int) -> Array:
    """Return the (n,) bool mask of revolute joints."""
    types = getattr(robot, "joint_types", ("revolute",) * n)
    return np.array([t == "revolute" for t in types])


class Unwrap:
    """Shift revolute joints by multiples of 2π toward a reference, within qlim.

    Args:
        robot: the robot (its joint types and ``qlim`` are read once).
    """

    def __init__(self, robot: Any) -> None:
        ql = robot.qlim
        self.lo, self.hi = ql[:, 0].copy(), ql[:, 1].copy()
        self.rev = revolute_mask(robot, self.lo.size)

    def __call__(self, q: Array, ref: Array) -> Array:
        """Return ``q`` with each revolute joint moved by whole turns toward ``ref``."""
        k = np.round((ref - q) * (0.5 / math.pi))
        cand = q + (2.0 * math.pi) * k
        ok = self.rev & (k != 0) & (self.lo <= cand) & (cand <= self.hi)
        if not ok.any():
            return q.copy()
        out = q.copy()
        out[ok] = cand[ok]
        return out


def limit_reason(x: Array, lo: Array, hi: Array) -> str:
    """Say which joint of ``x`` leaves [lo, hi] first (x must leave them)."""
    j = int(np.flatnonzero((x < lo) | (x > hi))[0])
    return (
        f"the continuous IK branch leaves robot.qlim (joint {j + 1} (index {j}) "
        f"would reach {x[j]:.4g}, limits [{lo[j]:.4g}, {hi[j]:.4g}])"
    )


def singular_error(
    robot: Any,
    sk: float,
    T: Array,
    q: Array,
    threshold: float,
    reason: str = "",
    sigma: float | None = None,
    advice: str = "use on_singularity='slow' or 'damp', or re-plan around it",
) -> SingularPath:
    """Return the :class:`SingularPath` of sample ``sk`` (pose T, solution q)."""
    rep = robot.singularity(q, threshold) if threshold > 0 else robot.singularity(q)
    sigma = float(rep.sigma_min) if sigma is None else sigma
    kind = rep.kind
    rel = "<" if sigma < threshold else "near"
    return SingularPath(
        f"the Cartesian path passes a singularity at s = {sk:.4f}: σ_min = "
        f"{sigma:.3g} {rel} singular_threshold = {threshold:g}"
        + (f" ({kind} singularity)" if kind else "")
        + (f"; {reason}" if reason else "")
        + f", tool position {np.round(T[:3, 3], 4).tolist()}; {advice}",
        argument="target",
        s=sk,
        pose=T.copy(),
        sigma_min=sigma,
        threshold=threshold,
        kind=kind,
    )


def follow_error(sk: float, T: Array, why: str) -> PlanningError:
    """Return the :class:`PlanningError` of a path that cannot be followed at sk."""
    return PlanningError(
        f"target: the Cartesian path cannot be followed at s = {sk:.4f} "
        f"(tool position {np.round(T[:3, 3], 4).tolist()}): {why}",
        argument="target",
        s=sk,
        pose=T.copy(),
    )
