"""pick_and_place and the Task builder on ur5."""

from __future__ import annotations

import numpy as np
import pytest

from planner import SingularPath, Task, lin, pick_and_place
from planner.errors import IKFailure
from robots import ArmtrackError, models

STAGES = ["approach", "descend", "lift", "transfer", "lower", "retreat"]


def _poses(robot):
    q = robot.default_q
    pick = robot.fk(q + np.array([0.3, 0.2, -0.3, 0.1, 0.0, 0.2]))
    place = robot.fk(q + np.array([-0.6, 0.1, -0.2, 0.1, 0.0, -0.3]))
    return pick, place


def test_pick_and_place_produces_every_stage(ur5) -> None:
    pick, place = _poses(ur5)
    traj = pick_and_place(ur5, pick, place, approach=0.1)
    assert [s.label for s in traj.segments] == STAGES
    segs = {s.label: s for s in traj.segments}
    for a, b in zip(traj.segments[:-1], traj.segments[1:], strict=True):
        assert b.start == pytest.approx(a.end, abs=1e-12)
    assert traj.segments[-1].end == pytest.approx(traj.duration)
    ev = {e.name: e.time for e in traj.events}
    assert ev["grasp"] == pytest.approx(segs["descend"].end)
    assert ev["release"] == pytest.approx(segs["lower"].end)
    # the tool is at the pick/place poses at the events, 0.1 m back along the
    # tool z axis before and after
    np.testing.assert_allclose(ur5.fk(traj.sample(ev["grasp"])[0]), pick, atol=1e-6)
    np.testing.assert_allclose(ur5.fk(traj.sample(ev["release"])[0]), place, atol=1e-6)
    for T, t in (
        (pick, segs["approach"].end),
        (pick, segs["lift"].end),
        (place, segs["transfer"].end),
        (place, segs["retreat"].end),
    ):
        p = ur5.fk(traj.sample(t)[0])[:3, 3]
        np.testing.assert_allclose(p, T[:3, 3] - 0.1 * T[:3, 2], atol=1e-6)
    # at rest at the events, continuous and within limits on 1 kHz samples
    _, qd, _ = traj.sample(ev["grasp"])
    np.testing.assert_allclose(qd, 0.0, atol=1e-9)
    t = np.arange(0.0, traj.duration, 1e-3)
    q, qd, qdd = traj.sample(t)
    assert (np.abs(qd) <= ur5.vlim * (1 + 1e-6)).all()
    assert (np.abs(qdd) <= ur5.alim * (1 + 1e-6)).all()
    assert (np.abs(np.diff(q, axis=0)) <= ur5.vlim * 1e-3 * (1 + 1e-6)).all()
    # the descent is a straight tool line
    tt = t[(t > segs["descend"].start) & (t < segs["descend"].end)]
    P = np.array([ur5.fk(x)[:3, 3] for x in traj.sample(tt)[0]])
    rel = P - pick[:3, 3]
    z = pick[:3, 2]
    assert np.linalg.norm(rel - np.outer(rel @ z, z), axis=1).max() <= 2e-5


def test_task_builder_with_two_picks(ur5) -> None:
    pick, place = _poses(ur5)
    pick2 = pick.copy()
    pick2[:3, 3] += [0.05, -0.05, 0.0]

    def back(T):
        return T @ np.array(
            [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -0.08], [0, 0, 0, 1.0]]
        )

    task = Task(ur5)
    for k, P in enumerate((pick, pick2)):
        task.move_to(back(P), f"approach{k}").lin(P, f"descend{k}").event("grasp")
        task.lin(back(P), f"lift{k}").move_to(back(place), f"transfer{k}")
        task.lin(place, f"lower{k}").event("release").lin(back(place), f"retreat{k}")
    traj = task.build()
    assert [e.name for e in traj.events] == ["grasp", "release"] * 2
    assert len(traj.segments) == 12
    np.testing.assert_allclose(
        ur5.fk(traj.sample(traj.events[2].time)[0]), pick2, atol=1e-6
    )


def test_unreachable_stage_is_named(ur5) -> None:
    pick, place = _poses(ur5)
    far = place.copy()
    far[:3, 3] = [3.0, 0.0, 0.5]
    with pytest.raises(IKFailure, match="transfer: the pose is unreachable"):
        pick_and_place(ur5, pick, far)


def test_singular_stage_is_named() -> None:
    robot = models.elbow_6dof()
    qa = np.array([0.0, 0.6, -1.2, 0.2, 0.3, 0.1])
    qb = qa.copy()
    qb[4] = -0.3
    with pytest.raises(SingularPath, match="descend: the Cartesian path passes") as err:
        Task(robot, qa).lin(robot.fk(qb), "descend")
    assert err.value.kind == "wrist"


def test_bad_task_input(ur5) -> None:
    pick, place = _poses(ur5)
    with pytest.raises(ArmtrackError, match="approach must be > 0"):
        pick_and_place(ur5, pick, place, approach=0.0)
    with pytest.raises(ArmtrackError, match="pick must be a rigid transform"):
        pick_and_place(ur5, np.eye(4) * 2, place)
    with pytest.raises(ArmtrackError, match="transfer must be"):
        Task(ur5, transfer="teleport")
    with pytest.raises(ArmtrackError, match="no motion was added"):
        Task(ur5).build()


def test_joint_stage_near_a_singularity_warns_and_is_profiled():
    # Picking behind the UR5 from its home pose makes the nearest IK branch swing
    # the wrist centre over the base axis (shoulder singularity) during the
    # joint-space approach: the plan must say so, not pass it silently.
    import warnings

    from planner import SingularityWarning

    robot = models.ur5()
    down = np.diag([1.0, -1.0, -1.0])
    pick, place = np.eye(4), np.eye(4)
    pick[:3, :3] = place[:3, :3] = down
    pick[:3, 3] = (0.45, -0.20, 0.10)
    place[:3, 3] = (0.20, 0.45, 0.20)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        traj = pick_and_place(robot, pick, place, q_start=robot.default_q)
    msgs = [
        str(w.message) for w in caught if issubclass(w.category, SingularityWarning)
    ]
    assert any(m.startswith("approach:") and "shoulder" in m for m in msgs), msgs
    # the profile covers the joint stages: compare with an independent dense sampling
    approach = traj.segment("approach")
    ts = np.linspace(approach.start, approach.end, 2000)
    Q, _, _ = traj.sample(ts)
    dense = min(robot.singularity(q).sigma_min for q in Q)
    in_stage = (traj.sigma.t >= approach.start) & (traj.sigma.t <= approach.end)
    assert in_stage.sum() >= 50
    assert traj.sigma.sigma_min[in_stage].min() < 0.01
    assert abs(traj.sigma.sigma_min[in_stage].min() - dense) < 5e-3


def test_regular_pick_and_place_does_not_warn():
    import warnings

    from planner import SingularityWarning

    robot = models.ur5()
    pick, place = np.eye(4), np.eye(4)
    pick[:3, :3] = place[:3, :3] = np.diag([1.0, -1.0, -1.0])
    pick[:3, 3] = (-0.50, 0.10, 0.15)
    place[:3, 3] = (-0.25, -0.45, 0.15)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SingularityWarning)
        traj = pick_and_place(robot, pick, place, q_start=robot.default_q)
    assert traj.sigma.sigma_min.min() > 0.01


def test_pick_and_place_checks_each_pose_once(ur5, monkeypatch) -> None:
    """The poses are validated at the public boundary only, not per stage."""
    import planner.cartesian.motions as motions
    import planner.tasks as tasks
    import robots.validation as validation

    seen = []

    def counting(T, name, **kw):
        seen.append(name)
        return validation.as_transform(T, name, **kw)

    monkeypatch.setattr(tasks, "as_transform", counting)
    monkeypatch.setattr(motions, "as_transform", counting)
    pick, place = _poses(ur5)
    traj = pick_and_place(ur5, pick, place)
    assert sorted(seen) == ["pick", "place"]
    # and the stages still reach the checked poses
    ends = {s.label: s.end for s in traj.segments}
    np.testing.assert_allclose(ur5.fk(traj.sample(ends["descend"])[0]), pick, atol=1e-6)
    np.testing.assert_allclose(ur5.fk(traj.sample(ends["lower"])[0]), place, atol=1e-6)


def test_a_stage_error_keeps_its_class_and_attributes() -> None:
    robot = models.elbow_6dof()
    qa = np.array([0.0, 0.6, -1.2, 0.2, 0.3, 0.1])
    qb = qa.copy()
    qb[4] = -0.3
    with pytest.raises(SingularPath) as direct:
        lin(robot, qa, robot.fk(qb))
    with pytest.raises(SingularPath) as staged:
        Task(robot, qa).lin(robot.fk(qb), "descend")
    d, s = direct.value, staged.value
    assert str(s) == f"descend: {d}"
    assert s.stage == "descend" and s.argument == "descend"
    assert (s.s, s.sigma_min, s.kind, s.threshold) == (
        d.s,
        d.sigma_min,
        d.kind,
        d.threshold,
    )
    np.testing.assert_array_equal(s.pose, d.pose)
