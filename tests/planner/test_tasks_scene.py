"""pick_and_place and Task in a scene: collision-free with the held object, payload.

Oracles: dense samples (1 kHz) of the returned trajectory against scenes built
here — the user's scene outside the grasp–release window and a second scene
with the object attached over exactly that window; inverse dynamics of that
scene's payload robot (``Scene.robot``, tested against closed forms in
tests/robots) at the same samples against the torque limit; the user's scene
compared before and after.
"""

from __future__ import annotations

import numpy as np
import pytest

from planner import Limits, PathInCollision, Task, pick_and_place
from planner.task_objects import held_object
from planner.tasks import offset_along_tool_z
from robots import Box, Scene
from robots.errors import InvalidArgument

DOWN = np.diag([1.0, -1.0, -1.0])
OBJ = Box((0.05, 0.05, 0.06))
OBJ_IN_TOOL = np.eye(4)
OBJ_IN_TOOL[2, 3] = 0.03  # the box hangs below the flange (tool z points down)
MASS = 4.0
RATE = 1000.0


def _pose(p, R=DOWN) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def _bin(scene: Scene, name: str, cx: float, cy: float) -> None:
    """An open bin: 1 cm floor and walls, 22 cm inside, 8 cm high."""
    inner, wall, h = 0.22, 0.01, 0.08
    outer = inner + 2 * wall
    scene.add(
        Box((outer, outer, wall)),
        _pose((cx, cy, wall / 2), np.eye(3)),
        name=f"{name}_floor",
    )
    off = (inner + wall) / 2
    for k, (sx, sy, dx, dy) in enumerate(
        [
            (wall, outer, off, 0),
            (wall, outer, -off, 0),
            (inner, wall, 0, off),
            (inner, wall, 0, -off),
        ]
    ):
        scene.add(
            Box((sx, sy, h)),
            _pose((cx + dx, cy + dy, h / 2), np.eye(3)),
            name=f"{name}_wall{k}",
        )


PICK_XY, PLACE_XY = (-0.45, 0.28), (-0.45, -0.30)
Z_GRASP = 0.01 + 0.003 + 0.06  # floor top, 3 mm gap, object height


@pytest.fixture(scope="module")
def world(ur5):
    scene = Scene(ur5)
    scene.add(Box((1.6, 1.6, 0.04)), _pose((0, 0, -0.02), np.eye(3)), name="table")
    _bin(scene, "bin_a", *PICK_XY)
    _bin(scene, "bin_b", *PLACE_XY)
    scene.add(Box((0.3, 0.06, 0.3)), _pose((-0.45, 0.0, 0.15), np.eye(3)), name="wall")
    return scene


def _snapshot(scene: Scene):
    return (
        [(o.name, o.shape, o.pose.tobytes()) for o in scene.obstacles],
        list(scene.attached),
        scene.robot is scene.base_robot,
    )


def _pick_and_place(ur5, world, **kwargs):
    """Bin a to bin b from the default pose, holding OBJ (kwargs: the rest)."""
    kwargs = {"obj": OBJ, "obj_pose_in_tool": OBJ_IN_TOOL, "seed": 0, **kwargs}
    pick, place = _pose((*PICK_XY, Z_GRASP)), _pose((*PLACE_XY, Z_GRASP))
    return pick_and_place(
        ur5, pick, place, q_start=ur5.default_q, scene=world, **kwargs
    )


@pytest.fixture(scope="module")
def carried(ur5, world):
    """The pick-and-place with a 4 kg box, torque limits at 60 % (they bind)."""
    before = _snapshot(world)
    limits = Limits(torque=0.6 * ur5.tau_lim)
    traj = _pick_and_place(ur5, world, obj_mass=MASS, limits=limits)
    return traj, limits, before


def _held_scene(ur5, world) -> Scene:
    held = Scene(ur5)
    for o in world.obstacles:
        held.add(o.shape, o.pose, name=o.name)
    held.attach(OBJ, OBJ_IN_TOOL, name="box", mass=MASS)
    return held


def _window(traj):
    ev = {e.name: e.time for e in traj.events}
    return ev["grasp"], ev["release"]


def test_dense_samples_free_with_the_object_held_between_the_events(
    ur5, world, carried
):
    traj, _, _ = carried
    t_g, t_r = _window(traj)
    assert 0 < t_g < t_r < traj.duration
    assert traj.segment("lift").start == pytest.approx(t_g)
    assert traj.segment("lower").end == pytest.approx(t_r)
    held = _held_scene(ur5, world)
    t = np.linspace(0, traj.duration, int(traj.duration * RATE) + 1)
    Q = traj.sample(t)[0]
    inside = (t > t_g) & (t < t_r)
    bad = [
        (float(ti), (held if w else world).collisions(q))
        for ti, q, w in zip(t, Q, inside, strict=True)
        if (held if w else world).in_collision(q)
    ]
    assert bad == []
    # the held box really is carried: at the place pose it sits in bin b, its
    # centre 3 mm + half its height above the floor
    q_release = traj.sample(t_r)[0]
    box = [p for p in held.shapes(q_release) if p.kind == "attached"][0]
    assert np.allclose(box.pose[:3, 3], [*PLACE_XY, 0.01 + 0.003 + 0.03], atol=1e-5)


def test_transfer_is_planned_because_the_direct_move_hits_the_wall(ur5, world, carried):
    traj, _, _ = carried
    stages = {s["stage"]: s for s in traj.metadata["scene"]["stages"]}
    assert stages["transfer"]["planned"] and stages["transfer"]["held"] == ["object"]
    assert stages["descend"]["held"] == [] and stages["lower"]["held"] == ["object"]
    seg = traj.segment("transfer")
    qa, qb = traj.sample(seg.start)[0], traj.sample(seg.end)[0]
    held = _held_scene(ur5, world)
    # the straight joint segment between the same ends collides (dense oracle)
    s = np.linspace(0, 1, 2001)[:, None]
    assert any(held.in_collision(q) for q in qa + s * (qb - qa))
    assert traj.metadata["scene"]["min_distance"] > 0


def test_torque_limits_hold_with_the_payload(ur5, world, carried):
    traj, limits, _ = carried
    t_g, t_r = _window(traj)
    payload_robot = _held_scene(ur5, world).robot
    assert payload_robot is not ur5
    t = np.arange(0.0, traj.duration, 1.0 / RATE)
    Q, QD, QDD = traj.sample(t)
    inside = (t > t_g) & (t < t_r)
    for ti, q, qd, qdd, w in zip(t, Q, QD, QDD, inside, strict=True):
        model = payload_robot if w else ur5
        tau = model.inverse_dynamics(q, qd, qdd)
        assert np.all(np.abs(tau) <= limits.torque * (1 + 1e-6)), (ti, tau)


def test_timing_without_the_payload_would_break_the_limits(ur5, world, carried):
    """The oracle above is not vacuous: timed as if empty, the 4 kg box would
    need more torque than the limit allows."""
    _, limits, _ = carried
    light = _pick_and_place(ur5, world, obj_mass=0.0, limits=limits)
    t_g, t_r = _window(light)
    payload_robot = _held_scene(ur5, world).robot
    t = np.arange(t_g, t_r, 1.0 / RATE)
    Q, QD, QDD = light.sample(t)
    worst = max(
        float(np.max(np.abs(payload_robot.inverse_dynamics(*x)) / limits.torque))
        for x in zip(Q, QD, QDD, strict=True)
    )
    assert worst > 1.01


def test_users_scene_is_unchanged(world, carried):
    _, _, before = carried
    assert _snapshot(world) == before
    assert world.attached == ()


def test_held_object_checked_from_the_grasp_on(ur5, world):
    """A box 3 cm taller than the gap reaches into bin a's floor: the lift (the
    first stage that holds it) raises, naming the box and the floor."""
    tall = np.eye(4)
    tall[2, 3] = 0.03 + 0.0045  # bottom 1.5 mm inside the floor at the grasp
    with pytest.raises(PathInCollision) as info:
        _pick_and_place(ur5, world, obj_pose_in_tool=tall)
    e = info.value
    assert e.stage == "lift" and ("object", "bin_a_floor") in [
        tuple(sorted(p, key=lambda n: n != "object")) for p in e.pairs
    ]
    assert e.s == pytest.approx(0.0, abs=1e-9)


def test_task_builder_attaches_and_detaches(ur5, world):
    above = _pose((-0.45, 0.28, Z_GRASP + 0.1))
    down = offset_along_tool_z(above, 0.1)
    task = Task(ur5, ur5.default_q, scene=world, seed=1)
    task.move_to(above, "approach").lin(down, "descend")
    task.grasp(held_object(OBJ, OBJ_IN_TOOL, mass=1.0, name="part"))
    assert [a.name for a in task.scene.attached] == ["part"]
    assert task.scene.robot is not ur5
    task.lin(above, "lift").release()
    assert task.scene.attached == () and task.scene.robot is ur5
    traj = task.build()
    stages = [(s["stage"], s["held"]) for s in traj.metadata["scene"]["stages"]]
    assert stages == [("approach", []), ("descend", []), ("lift", ["part"])]
    assert [e.name for e in traj.events] == ["grasp", "release"]
    assert world.attached == ()


def test_bad_object_arguments_are_named(ur5, world):
    pick, place = _pose((*PICK_XY, Z_GRASP)), _pose((*PLACE_XY, Z_GRASP))
    cases = [
        ({"obj": "box"}, "obj"),
        ({"obj": OBJ, "obj_mass": -1.0}, "obj_mass"),
        ({"obj": OBJ, "obj_com": [0, 0]}, "obj_com"),
        ({"obj": OBJ, "obj_inertia": np.diag([1.0, -1.0, 1.0])}, "obj_inertia"),
        ({"obj": OBJ, "obj_pose_in_tool": np.ones((4, 4))}, "obj_pose_in_tool"),
        ({"scene": "world"}, "scene"),
        ({"scene": world, "seed": 1.5}, "seed"),
    ]
    for kwargs, name in cases:
        with pytest.raises(InvalidArgument) as info:
            pick_and_place(ur5, pick, place, **kwargs)
        assert info.value.argument == name, kwargs
        assert name in str(info.value)


def test_task_circ_in_a_scene_names_the_stage(ur5):
    """A Task arc through a ball raises PathInCollision labelled with the stage."""
    q0 = np.array([0.0, -1.6, 1.6, -1.57, -1.57, 0.0])
    T0 = ur5.fk(q0)
    via, end = T0.copy(), T0.copy()
    via[:3, 3] += [0.1, 0.1, 0.0]
    end[:3, 3] += [0.2, 0.0, 0.0]
    scene = Scene(ur5)
    scene.add(Box((0.04, 0.04, 0.04)), _pose(via[:3, 3], np.eye(3)), name="cube")
    with pytest.raises(PathInCollision) as info:
        Task(ur5, q0, scene=scene).circ(via, end, "swoop")
    assert info.value.stage == "swoop" and str(info.value).startswith("swoop: ")
    assert not str(info.value).startswith("swoop: swoop")
    assert info.value.pairs == scene.collisions(info.value.q)
