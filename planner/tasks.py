"""Tasks composed from the motion primitives: :func:`pick_and_place`, :class:`Task`.

A :class:`Task` is a small script builder: it keeps the current configuration,
appends motions (``move_to`` = time-optimal joint motion, ``lin``/``circ`` =
Cartesian tool motions) and events (``grasp``/``release``), and :meth:`Task.build`
concatenates them into one :class:`~planner.trajectory.Trajectory` with labelled
segments. Every IK solve is warm-started from the previous configuration, so IK
branches stay continuous with the previous pose. A failure names the stage.

**In a scene** (``Task(..., scene=scene)``, ``pick_and_place(..., scene=...)``)
every stage is collision-checked with the scene's certified check:

* Cartesian stages (``lin``/``circ``) raise
  :class:`~planner.errors.PathInCollision` (stage, ``s``, time, pairs);
* a joint stage is the straight joint segment timed by :func:`planner.through`
  when :meth:`robots.Scene.check_motion` certifies it (``ptp``'s jerk-limited
  per-joint profiles would leave the certified segment, so ``transfer`` is not
  used in a scene), otherwise it is planned by :func:`planner.plan` (OMPL;
  ``seed``, ``time_budget``; a pose goal lets ``plan`` pick the IK solution);
* :meth:`Task.grasp` with an object attaches it to the tool
  (:meth:`robots.Scene.attach`) until :meth:`Task.release`: the stages in
  between check the held object against the world and are timed with the
  payload robot (``scene.robot``), so torque limits see its mass.

The user's scene is never modified: the task works on a copy made when the
task is created (``copy.copy(scene)``: same robot and obstacles, its own attached
objects); :attr:`Task.scene` is that copy.
"""

from __future__ import annotations

import copy
import dataclasses
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.scene import Scene
from robots.singularity import SINGULAR_THRESHOLD
from robots.validation import as_scalar, as_transform, as_vector

from .cartesian.motions import arc_motion, check_options, line_motion
from .cartesian.scene_check import check_scene_argument
from .checks import check_within_qlim
from .errors import IKFailure, PlanningError
from .ik import ik
from .joint_watch import watch_joint_motion
from .limits import Limits
from .plan import plan
from .ptp import ptp
from .task_objects import HeldObject, check_held, held_object
from .through import through
from .trajectory import Event, Segment, Trajectory

Array = NDArray[np.float64]


def _staged(err: PlanningError, label: str) -> PlanningError:
    """Return a copy of ``err`` (same class and attributes) naming the stage."""
    out = copy.copy(err)
    text = str(err)
    out.args = (text if text.startswith(f"{label}: ") else f"{label}: {text}",)
    out.argument = label
    out.stage = label  # type: ignore[attr-defined]
    return out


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
        scene: a :class:`robots.Scene` of ``robot`` or None (no collision
            checks). The task works on a copy (see the module docstring).
        seed: seed of :func:`planner.plan` for joint stages that need planning.
        time_budget: search budget of each such :func:`planner.plan` call [s].

    Raises:
        InvalidArgument: bad ``q_start``, ``transfer``, ``scene``, ``seed`` or
            ``time_budget``.
    """

    def __init__(
        self,
        robot: Any,
        q_start: Any = None,
        *,
        limits: Limits | None = None,
        transfer: str = "ptp",
        singular_threshold: float = SINGULAR_THRESHOLD,
        on_singularity: str = "raise",
        scene: Any = None,
        seed: int | None = 0,
        time_budget: float = 5.0,
    ) -> None:
        self.robot = robot
        scene = check_scene_argument(robot, scene)
        if scene is not None and scene.base_robot is not robot:
            raise InvalidArgument(
                "scene must be built for this robot (Scene(robot)), not for its "
                "payload robot",
                argument="scene",
            )
        self.scene = None if scene is None else copy.copy(scene)
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
            raise InvalidArgument(
                f"seed must be an integer or None, got {seed!r}", argument="seed"
            )
        self.seed = seed
        self.time_budget = as_scalar(time_budget, "time_budget", positive=True)
        self.held: list[str] = []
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
        # checked once here, used by every Cartesian stage
        self._options, _ = check_options(
            on_singularity, singular_threshold, 0.005, 0.1, 5e-3, None, "lin"
        )
        self.singular_threshold = self._options.singular_threshold
        self.on_singularity = on_singularity
        self.parts: list[Trajectory] = []
        self._pending_events: list[str] = []
        self._events: list[tuple[int, str]] = []
        self._stage_scene: list[dict[str, Any]] = []

    # ------------------------------------------------------------- helpers
    @property
    def carrying_robot(self) -> Any:
        """The robot the stages are timed with (with the held objects' payload).

        ``scene.robot`` in a scene, else the robot.
        """
        return self.robot if self.scene is None else self.scene.robot

    def solve(self, T: Any, stage: str) -> Array:
        """Return an IK solution of pose ``T`` continuous with the current q.

        Raises:
            InvalidArgument: ``T`` is not a rigid 4x4 transform.
            IKFailure: the pose is unreachable (the message names the stage).
        """
        return self._solve(as_transform(T, f"{stage} pose"), stage)

    def _solve(self, T: Array, stage: str) -> Array:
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
        return watch_joint_motion(self.robot, traj, label, self.singular_threshold)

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
        return self._move_to(as_transform(T, f"{label} pose"), label)

    def _move_to(self, T: Array, label: str) -> Task:
        q1 = self._solve(T, label)
        if self.scene is not None and not self._free(q1):
            # let plan choose a collision-free IK solution in the start's aspect
            return self._planned(T, label)
        return self._move_joints(q1, label)

    def _free(self, q1: Array) -> bool:
        """Whether the straight joint segment to ``q1`` is certified free."""
        assert self.scene is not None
        return not self.scene.in_collision(q1) and self.scene.check_motion(self.q, q1)

    def move_joints(self, q_goal: Any, label: str = "move") -> Task:
        """Append a time-optimal joint motion to ``q_goal`` (n,)."""
        return self._move_joints(as_vector(q_goal, self.robot.n, "q_goal"), label)

    def _move_joints(self, q1: Array, label: str) -> Task:
        if np.abs(q1 - self.q).max() < 1e-12:
            return self
        if self.scene is not None:
            if not self._free(q1):
                return self._planned(q1, label)
            return self._straight(q1, label)
        try:
            if self.transfer == "ptp":
                traj = ptp(self.robot, self.q, q1, self.limits)
            else:
                traj = through(self.robot, np.stack([self.q, q1]), self.limits)
        except PlanningError as err:
            raise _staged(err, label) from err
        self._append(self._watch_joint_motion(traj, label), label)
        return self

    def _straight(self, q1: Array, label: str) -> Task:
        """The certified straight joint segment, timed with the payload robot."""
        assert self.scene is not None
        W = np.stack([self.q, q1])
        try:
            traj = through(self.carrying_robot, W, self.limits, label=label)
        except PlanningError as err:
            raise _staged(err, label) from err
        self._record(label, False, self.scene.certify_path(W).distance)
        self._append(self._watch_joint_motion(traj, label), label)
        return self

    def _record(self, label: str, planned: bool, distance: float) -> None:
        """Note a joint stage's smallest scene distance [m] for the metadata."""
        info = dict(stage=label, planned=planned, min_distance=float(distance))
        self._stage_scene.append(dict(info, held=list(self.held)))

    def _planned(self, goal: Array, label: str) -> Task:
        """A joint stage planned around the obstacles by :func:`planner.plan`."""
        assert self.scene is not None
        try:
            traj = plan(
                self.robot,
                self.q,
                goal,
                self.scene,
                time_budget=self.time_budget,
                clearance=self.singular_threshold,
                seed=self.seed,
                limits=self.limits,
            )
        except PlanningError as err:
            raise _staged(err, label) from err
        self._record(label, True, traj.metadata["plan"]["min_distance"])
        self._append(self._watch_joint_motion(traj, label), label)
        return self

    def _to_line(self, T_above: Array, T: Array, move: str, line: str) -> Task:
        """Move to ``T_above``, then the straight line to ``T``.

        When the line cannot be followed from the IK solution chosen for
        ``T_above`` (a redundant arm's solution on a joint bound, from where
        the line leaves the limits), the move is redone once to the solution
        of ``T_above`` found from the line's end (``T`` solved first, then
        ``T_above`` warm-started from it), and the line is tried again.
        """
        mark = (len(self.parts), len(self._events), len(self._stage_scene))
        q, pending = self.q, list(self._pending_events)
        self._move_to(T_above, move)
        try:
            return self._lin(T, line)
        except PlanningError as err:
            first = self.q
            del self.parts[mark[0] :], self._events[mark[1] :]
            del self._stage_scene[mark[2] :]
            self.q, self._pending_events = q, pending
            end = ik(self.robot, T, q, restarts=20, seed=0)
            back = ik(self.robot, T_above, end.q, restarts=0) if end.success else end
            if not back.success or np.abs(back.q - first).max() < 1e-6:
                raise err
            return self._move_joints(back.q, move)._lin(T, line)

    def lin(self, T: Any, label: str = "lin") -> Task:
        """Append a straight tool line to pose ``T``."""
        return self._lin(as_transform(T, "target"), label)

    def _lin(self, T: Array, label: str) -> Task:
        o = dataclasses.replace(self._options, label=label, scene=self.scene)
        try:
            q0, robot = self.q, self.carrying_robot
            traj = line_motion(robot, q0, robot.fk(q0), T, self.limits, o)
        except PlanningError as err:
            raise _staged(err, label) from err
        self._cartesian_done(traj, label)
        return self

    def _cartesian_done(self, traj: Trajectory, label: str) -> None:
        if self.scene is not None:
            info = dict(traj.metadata["scene"], planned=False, held=list(self.held))
            self._stage_scene.append(dict(info, stage=label))
        self._append(traj, label)

    def circ(self, via: Any, T: Any, label: str = "circ") -> Task:
        """Append a circular tool arc through ``via`` to pose ``T``."""
        Tv = as_transform(via, "via")
        T1 = as_transform(T, "target")
        o = dataclasses.replace(self._options, label=label, scene=self.scene)
        try:
            q0, robot = self.q, self.carrying_robot
            traj = arc_motion(robot, q0, robot.fk(q0), Tv, T1, self.limits, o)
        except PlanningError as err:
            raise _staged(err, label) from err
        self._cartesian_done(traj, label)
        return self

    def event(self, name: str) -> Task:
        """Mark an event (e.g. ``"grasp"``) at the current end of the motion."""
        self._pending_events.append(str(name))
        return self

    def grasp(self, obj: HeldObject | None = None) -> Task:
        """Mark the event ``"grasp"``; with ``obj``, attach it to the tool.

        From here until :meth:`release` the task's scene holds ``obj``
        (:meth:`robots.Scene.attach`): it is checked against the world and its
        mass is payload of the timing (``scene.robot``).

        Args:
            obj: the held object (see :class:`planner.task_objects.HeldObject`),
                or None (an event only). Needs a scene; without one the task
                makes ``Scene(robot)`` (the robot's self-collision pairs only).

        Raises:
            InvalidArgument: ``obj`` is not a HeldObject or is already held.
        """
        self.event("grasp")
        if obj is None:
            return self
        obj = check_held(obj, "obj")
        if self.scene is None:
            self.scene = Scene(self.robot)
        obj.attach_to(self.scene)
        self.held.append(obj.name)
        return self

    def release(self) -> Task:
        """Mark the event ``"release"`` and detach every held object."""
        self.event("release")
        for name in self.held:
            assert self.scene is not None
            self.scene.detach(name)
        self.held = []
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
        out = out.with_labels(events=events)
        if self._stage_scene:
            out.metadata["scene"] = {
                "min_distance": min(v["min_distance"] for v in self._stage_scene),
                "stages": list(self._stage_scene),
            }
        return out


def pick_and_place(
    robot: Any,
    pick: Any,
    place: Any,
    *,
    q_start: Any = None,
    approach: float = 0.1,
    limits: Limits | None = None,
    transfer: str = "ptp",
    singular_threshold: float = SINGULAR_THRESHOLD,
    scene: Any = None,
    obj: Any = None,
    obj_pose_in_tool: Any = None,
    obj_mass: float = 0.0,
    obj_com: Any = (0.0, 0.0, 0.0),
    obj_inertia: Any = None,
    seed: int | None = 0,
    time_budget: float = 5.0,
) -> Trajectory:
    """Return a pick-and-place motion as one labelled Trajectory.

    Stages (segment labels): ``"approach"`` (time-optimal joint motion to
    ``approach`` metres back along the pick pose's tool z axis), ``"descend"``
    (straight line down to ``pick``), event ``"grasp"``, ``"lift"`` (straight
    line back up), ``"transfer"`` (time-optimal joint motion above the place
    pose), ``"lower"`` (straight line to ``place``), event ``"release"``,
    ``"retreat"`` (straight line back up). IK is warm-started from the previous
    configuration at every stage, so branches stay continuous.

    With a ``scene`` every stage is certified collision-free (see the module
    docstring): the four straight lines raise
    :class:`~planner.errors.PathInCollision` when they are not free; the
    ``"approach"`` and ``"transfer"`` joint stages are the straight joint
    segment when it is certified free and are planned by :func:`planner.plan`
    otherwise. ``obj`` is attached to the tool from ``"grasp"`` to
    ``"release"`` (it collides with the world, and ``obj_mass``/``obj_com``/
    ``obj_inertia`` are payload of ``"lift"``, ``"transfer"`` and ``"lower"``).
    The held object must not itself be an obstacle of the scene and must keep
    a gap to the surfaces it rests on at pick and place (a touching pair is
    not certified free). ``scene`` itself is not modified (a copy is used).
    ``metadata["scene"]`` lists each stage's smallest distance [m], whether it
    was planned and what was held.

    Args:
        robot: the robot.
        pick: 4x4 tool pose at the grasp.
        place: 4x4 tool pose at the release.
        q_start: (n,) start configuration (default ``robot.default_q``).
        approach: approach/retreat distance along the tool z axis [m] (> 0).
        limits: joint limits (None: the robot's).
        transfer: ``"ptp"`` or ``"through"`` for the joint-space stages.
        singular_threshold: σ_min threshold of the straight-line stages (and
            the clearance of planned stages).
        scene: a :class:`robots.Scene` of ``robot``, or None.
        obj: the grasped object's shape (``robots.Box``, ...), or None.
        obj_pose_in_tool: 4x4 pose of the object in the tool frame at the grasp
            (default I).
        obj_mass: its mass [kg] (>= 0; 0: collision only).
        obj_com: (3,) its centre of mass in its own frame [m].
        obj_inertia: (3, 3) its inertia about the COM, its own axes [kg·m²]
            (default 0: a point mass).
        seed: seed of the planned stages (same seed, same result).
        time_budget: search budget of each planned stage [s].

    Returns:
        The trajectory; ``segments`` and ``events`` name the stages.

    Raises:
        InvalidArgument: bad poses, ``q_start``, ``approach``, ``scene`` or
            ``obj_*`` (named).
        PathInCollision: a straight-line stage is not collision-free.
        NoPathFound, EndpointInCollision, ...: a planned stage failed (see
            :func:`planner.plan`; the message names the stage).
        IKFailure: a stage's pose is unreachable (the message names the stage).
        SingularPath: a straight-line stage passes a singularity (names it).
        PlanningError: another stage failure (names it).
    """
    T_pick = as_transform(pick, "pick")
    T_place = as_transform(place, "place")
    d = as_scalar(approach, "approach", positive=True)
    above_pick = offset_along_tool_z(T_pick, -d)
    above_place = offset_along_tool_z(T_place, -d)
    held = None
    if obj is not None:
        held = held_object(
            obj,
            obj_pose_in_tool,
            mass=obj_mass,
            com=obj_com,
            inertia=obj_inertia,
            prefix="obj_",
        )
    task = Task(
        robot,
        q_start,
        limits=limits,
        transfer=transfer,
        singular_threshold=singular_threshold,
        scene=scene,
        seed=seed,
        time_budget=time_budget,
    )
    # every input is checked above and in Task(); the stages get checked values
    task._to_line(above_pick, T_pick, "approach", "descend").grasp(held)
    task._lin(above_pick, "lift")
    task._to_line(above_place, T_place, "transfer", "lower").release()
    task._lin(above_place, "retreat")
    return task.build()
