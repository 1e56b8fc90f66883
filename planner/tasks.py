"""Tasks composed from the motion primitives: :func:`pick_and_place`, :class:`Task`.

A :class:`Task` is a small script builder: it keeps the current configuration,
appends motions (``move_to`` = time-optimal joint motion, ``lin``/``circ`` =
Cartesian tool motions) and events (``grasp``/``release``), and :meth:`Task.build`
concatenates them into one :class:`~planner.trajectory.Trajectory` with labelled
segments. Every IK solve is warm-started from the previous configuration, so IK
branches stay continuous with the previous pose. A failure names the stage.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.validation import as_scalar, as_transform, as_vector

from .checks import check_within_qlim
from .errors import IKFailure, PlanningError, SingularityWarning
from .limits import Limits
from .path import circ as _circ
from .path import lin as _lin
from .ptp import ptp
from .through import through
from .trajectory import Event, Segment, SigmaProfile, Trajectory

Array = NDArray[np.float64]


def offset_along_tool_z(T: Array, distance: float) -> Array:
    """Return ``T`` moved by ``distance`` [m] along its own z axis (negative: back)."""
    out = T.copy()
    out[:3, 3] = T[:3, 3] + distance * T[:3, 2]
    return out


class Task:
    """Build a multi-stage motion step by step.

    Args:
        robot: the robot.
        q_start: (n,) start configuration (default ``robot.default_q``).
        limits: joint limits for every stage (None: the robot's).
        transfer: ``"ptp"`` (jerk-limited ruckig, default) or ``"through"``
            (TOPP-RA along a straight joint path) for :meth:`move_to`.
        singular_threshold: σ_min threshold for the Cartesian stages (they raise
            or adapt, see ``on_singularity``) and for the joint-space stages
            (they warn with :class:`~planner.errors.SingularityWarning`).
        on_singularity: mode of the Cartesian stages (see :func:`planner.lin`).

    Raises:
        InvalidArgument: bad ``q_start`` or ``transfer``.
    """

    def __init__(
        self,
        robot: Any,
        q_start: Any = None,
        *,
        limits: Limits | None = None,
        transfer: str = "ptp",
        singular_threshold: float = 0.01,
        on_singularity: str = "raise",
    ) -> None:
        from robots.errors import InvalidArgument

        self.robot = robot
        q0 = robot.default_q if q_start is None else q_start
        self.q = as_vector(np.array(q0, dtype=float), robot.n, "q_start").copy()
        check_within_qlim(self.q, robot, "q_start")
        if transfer not in ("ptp", "through"):
            raise InvalidArgument(
                f"transfer must be 'ptp' or 'through', got {transfer!r}",
                argument="transfer",
            )
        self.limits = limits
        self.transfer = transfer
        self.singular_threshold = singular_threshold
        self.on_singularity = on_singularity
        self.parts: list[Trajectory] = []
        self._pending_events: list[str] = []
        self._events: list[tuple[int, str]] = []

    # ------------------------------------------------------------- helpers
    def solve(self, T: Any, stage: str) -> Array:
        """Return an IK solution of pose ``T`` continuous with the current q.

        Raises:
            IKFailure: the pose is unreachable (the message names the stage).
        """
        from .ik import ik

        T = as_transform(T, f"{stage} pose")
        res = ik(self.robot, T, self.q, restarts=0)
        if not res.success:
            # a farther branch is acceptable for a joint-space stage
            res = ik(self.robot, T, self.q, restarts=20, seed=0)
        if not res.success:
            raise IKFailure(
                f"{stage}: the pose is unreachable ({res.message}); tool position "
                f"{np.round(T[:3, 3], 4).tolist()}",
                argument=stage,
                stage=stage,
            )
        return res.q

    def _watch_joint_motion(self, traj: Trajectory, label: str) -> Trajectory:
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
        sig = np.array([self.robot.singularity(q).sigma_min for q in Q])
        k = int(np.argmin(sig))
        if sig[k] < self.singular_threshold:
            rep = self.robot.singularity(Q[k])
            kind = f" ({rep.kind} singularity)" if rep.kind else ""
            warnings.warn(
                f"{label}: the joint motion passes near a singularity{kind}: "
                f"sigma_min = {sig[k]:.2e} < {self.singular_threshold:g} at "
                f"t = {t[k]:.3f} s of the stage, q = {np.round(Q[k], 4).tolist()}; "
                "choose another IK branch or a via pose to avoid it",
                SingularityWarning,
                stacklevel=4,
            )
        out = traj.with_labels()
        out.sigma = SigmaProfile(t, t / max(traj.duration, 1e-300), sig)
        return out

    def _append(self, traj: Trajectory, label: str) -> None:
        traj = traj.with_labels(segments=[Segment(label, 0.0, traj.duration)])
        for name in self._pending_events:
            self._events.append((len(self.parts), name))
        self._pending_events = []
        self.parts.append(traj)
        self.q = traj.end_state[0]

    # -------------------------------------------------------------- stages
    def move_to(self, T: Any, label: str = "move") -> Task:
        """Append a time-optimal joint motion to an IK solution of pose ``T``."""
        q1 = self.solve(T, label)
        return self.move_joints(q1, label)

    def move_joints(self, q_goal: Any, label: str = "move") -> Task:
        """Append a time-optimal joint motion to ``q_goal`` (n,)."""
        q1 = as_vector(q_goal, self.robot.n, "q_goal")
        if np.abs(q1 - self.q).max() < 1e-12:
            return self
        try:
            if self.transfer == "ptp":
                traj = ptp(self.robot, self.q, q1, self.limits)
            else:
                traj = through(self.robot, np.stack([self.q, q1]), self.limits)
        except PlanningError as err:
            raise type(err)(f"{label}: {err}", argument=label, stage=label) from err
        self._append(self._watch_joint_motion(traj, label), label)
        return self

    def lin(self, T: Any, label: str = "lin") -> Task:
        """Append a straight tool line to pose ``T``."""
        try:
            traj = _lin(
                self.robot,
                self.q,
                T,
                self.limits,
                on_singularity=self.on_singularity,
                singular_threshold=self.singular_threshold,
                label=label,
            )
        except PlanningError as err:
            raise type(err)(
                f"{label}: {err}",
                argument=label,
                stage=label,
                **{k: v for k, v in vars(err).items() if k != "argument"},
            ) from err
        self._append(traj, label)
        return self

    def circ(self, via: Any, T: Any, label: str = "circ") -> Task:
        """Append a circular tool arc through ``via`` to pose ``T``."""
        try:
            traj = _circ(
                self.robot,
                self.q,
                via,
                T,
                self.limits,
                on_singularity=self.on_singularity,
                singular_threshold=self.singular_threshold,
                label=label,
            )
        except PlanningError as err:
            raise type(err)(
                f"{label}: {err}",
                argument=label,
                stage=label,
                **{k: v for k, v in vars(err).items() if k != "argument"},
            ) from err
        self._append(traj, label)
        return self

    def event(self, name: str) -> Task:
        """Mark an event (e.g. ``"grasp"``) at the current end of the motion."""
        self._pending_events.append(str(name))
        return self

    def build(self) -> Trajectory:
        """Return the whole motion as one Trajectory (segments and events).

        Raises:
            PlanningError: no motion was added.
        """
        if not self.parts:
            raise PlanningError("task: no motion was added", argument="task")
        out = Trajectory.concatenate(self.parts, atol=1e-6)
        starts = np.cumsum([0.0] + [p.duration for p in self.parts])
        events = [Event(name, float(starts[k])) for k, name in self._events]
        events += [Event(name, float(starts[-1])) for name in self._pending_events]
        return out.with_labels(events=events)


def pick_and_place(
    robot: Any,
    pick: Any,
    place: Any,
    *,
    q_start: Any = None,
    approach: float = 0.1,
    limits: Limits | None = None,
    transfer: str = "ptp",
    singular_threshold: float = 0.01,
) -> Trajectory:
    """Return a pick-and-place motion as one labelled Trajectory.

    Stages (segment labels): ``"approach"`` (time-optimal joint motion to
    ``approach`` metres back along the pick pose's tool z axis), ``"descend"``
    (straight line down to ``pick``), event ``"grasp"``, ``"lift"`` (straight
    line back up), ``"transfer"`` (time-optimal joint motion above the place
    pose), ``"lower"`` (straight line to ``place``), event ``"release"``,
    ``"retreat"`` (straight line back up). IK is warm-started from the previous
    configuration at every stage, so branches stay continuous.

    Args:
        robot: the robot.
        pick: 4x4 tool pose at the grasp.
        place: 4x4 tool pose at the release.
        q_start: (n,) start configuration (default ``robot.default_q``).
        approach: approach/retreat distance along the tool z axis [m] (> 0).
        limits: joint limits (None: the robot's).
        transfer: ``"ptp"`` or ``"through"`` for the joint-space stages.
        singular_threshold: σ_min threshold of the straight-line stages.

    Returns:
        The trajectory; ``segments`` and ``events`` name the stages.

    Raises:
        InvalidArgument: bad poses, ``q_start`` or ``approach``.
        IKFailure: a stage's pose is unreachable (the message names the stage).
        SingularPath: a straight-line stage passes a singularity (names it).
        PlanningError: another stage failure (names it).
    """
    T_pick = as_transform(pick, "pick")
    T_place = as_transform(place, "place")
    d = as_scalar(approach, "approach", positive=True)
    above_pick = offset_along_tool_z(T_pick, -d)
    above_place = offset_along_tool_z(T_place, -d)
    task = Task(
        robot,
        q_start,
        limits=limits,
        transfer=transfer,
        singular_threshold=singular_threshold,
    )
    task.move_to(above_pick, "approach")
    task.lin(T_pick, "descend").event("grasp")
    task.lin(above_pick, "lift")
    task.move_to(above_place, "transfer")
    task.lin(T_place, "lower").event("release")
    task.lin(above_place, "retreat")
    return task.build()
