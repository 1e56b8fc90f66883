"""The result of :func:`planner.ik` and its failure message."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


class PendingSigma:
    """σ_min not yet computed: the smallest over some Jacobians (SVD on demand).

    The Jacobians are given, or one is that of ``robot`` at ``at`` (evaluated
    on demand, with the calling thread's Data). An SVD of J (not the Gram
    matrix) keeps σ_min accurate below √eps·σ_max.
    """

    __slots__ = ("jacobians", "robot", "at")

    def __init__(
        self, jacobians: Sequence[Array], robot: Any = None, at: Array | None = None
    ) -> None:
        self.jacobians = tuple(jacobians)
        self.robot = robot
        self.at = at

    def value(self) -> float:
        """Return min over the Jacobians of their smallest singular value."""
        Js = self.jacobians
        if self.at is not None:
            Js = (*Js, self.robot.jacobian(self.at))
        smin = math.inf
        for J in Js:
            s = np.linalg.svd(J, compute_uv=False)
            v = float(s[-1]) if s.size == min(J.shape) else 0.0
            smin = min(smin, v)
        return smin


class _LazySigma:
    """Data descriptor of the ``sigma_min`` field (the lazy value).

    A :class:`PendingSigma` given to the constructor is turned into its value on
    the first read, then stored; anything else is stored as a float.
    """

    def __set_name__(self, owner: type, name: str) -> None:
        self.slot = "_" + name

    def __get__(self, obj: Any, owner: Any = None) -> Any:
        if obj is None:
            return math.nan  # the field's default
        v = obj.__dict__[self.slot]
        if type(v) is PendingSigma:
            v = v.value()
            obj.__dict__[self.slot] = v
        return v

    def __set__(self, obj: Any, value: Any) -> None:
        # (a data descriptor, so reads come here; IKResult.__init__ stores the
        # value itself and the class is frozen: nothing else sets it)
        obj.__dict__[self.slot] = _sigma_value(value)


def _sigma_value(value: Any) -> Any:
    return value if type(value) is PendingSigma else float(value)


@dataclass(frozen=True, init=False)
class IKResult:
    """Outcome of :func:`planner.ik`.

    Attributes:
        q: (n,) joint configuration [rad or m]; always within ``robot.qlim``. On
            failure, the best configuration found (smallest weighted error).
        success: True only if the pose error of ``fk(q)`` (recomputed for the
            returned ``q`` wherever it moved after its last evaluation) is
            within ``tol_pos`` and ``tol_rot``.
        iterations: Newton iterations over all attempts.
        pos_error: ``‖p_d − p(q)‖`` over the task's linear rows [m].
        rot_error: rotation angle between target and ``fk(q)`` over the task's
            angular rows [rad].
        sigma_min: the smaller σ_min of the task Jacobian at the start of the
            attempt that produced ``q`` and at ``q`` (units mix m and rad, like
            J's). Computed (by SVD) on first access for a success; pass a float
            or a :class:`PendingSigma` when constructing.
        message: what happened ("converged ...", or why it failed, e.g. the
            distance beyond the arm's reach).
        attempts: number of starts used.
        elapsed: wall time of the call [s].
    """

    q: Array
    success: bool
    iterations: int
    pos_error: float
    rot_error: float
    sigma_min: float = _LazySigma()  # type: ignore[assignment]
    message: str = ""
    attempts: int = 1
    elapsed: float = 0.0

    def __init__(
        self,
        q: Array,
        success: bool,
        iterations: int,
        pos_error: float,
        rot_error: float,
        sigma_min: Any = math.nan,
        message: str = "",
        attempts: int = 1,
        elapsed: float = 0.0,
    ) -> None:
        # the fields straight into the instance dict (a frozen dataclass's
        # generated __init__ makes one object.__setattr__ call per field)
        d = self.__dict__
        d["q"] = q
        d["success"] = success
        d["iterations"] = iterations
        d["pos_error"] = pos_error
        d["rot_error"] = rot_error
        d["_sigma_min"] = (
            sigma_min if type(sigma_min) is PendingSigma else float(sigma_min)
        )
        d["message"] = message
        d["attempts"] = attempts
        d["elapsed"] = elapsed

    def __getstate__(self) -> dict[str, Any]:
        # pickle the value of sigma_min, not the Jacobians (and robot) it needs
        state = dict(self.__dict__)
        state["_sigma_min"] = self.sigma_min
        return state


def reach(robot: Any) -> float:
    """Return an upper bound of the tool's distance from the first joint [m]."""
    model = robot.model
    total = 0.0
    for j in range(2, model.njoints):
        total += float(np.linalg.norm(model.jointPlacements[j].translation))
    lo, hi = robot.sampling_bounds()
    for j, kind in enumerate(robot.joint_types):
        if kind == "prismatic":
            total += max(abs(lo[j]), abs(hi[j]))
    tool = model.frames[robot.tool_frame_id].placement
    total += float(np.linalg.norm(tool.translation))
    return total


def failure_message(
    robot: Any,
    P: Any,
    S: Any,
    pe: float,
    re: float,
    smin: float,
    threshold: float,
    counts: tuple[int, int],
    timed_out: bool,
) -> str:
    """Return why :func:`planner.ik` failed: beyond reach, or the best error found.

    Args:
        robot: the Robot.
        P: the :class:`planner.ik.problem.Problem` (target ``T``, ``rows``).
        S: the :class:`planner.ik.attempt.Settings` (tolerances).
        pe: best position error [m].
        re: best rotation error [rad].
        smin: σ_min of the result.
        threshold: singular_threshold of the call.
        counts: (attempts, iterations).
        timed_out: the time budget ran out.
    """
    base = np.asarray(robot.model.jointPlacements[1].translation)
    T0 = np.asarray(getattr(robot, "base", np.eye(4)))
    origin = T0[:3, :3] @ base + T0[:3, 3]
    dist = float(np.linalg.norm(P.T[:3, 3] - origin))
    r = reach(robot)
    if P.pos_rows and dist > r + S.tol_pos:
        return (
            f"target unreachable: it is {dist:.4f} m from the first joint, "
            f"{dist - r:.4f} m beyond the arm's reach bound of {r:.4f} m"
        )
    why = "time budget exhausted" if timed_out else "no attempt converged"
    text = (
        f"{why} after {counts[0]} attempt(s), {counts[1]} iterations: best pose "
        f"error {pe:.3e} m (tol {S.tol_pos:.1e}), {re:.3e} rad (tol {S.tol_rot:.1e})"
    )
    if smin < threshold:
        text += f"; met sigma_min {smin:.2e} < {threshold:.2e} (near a singularity)"
    text += "; the target may be outside the workspace or the joint limits"
    return text
