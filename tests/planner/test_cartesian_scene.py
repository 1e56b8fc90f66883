"""lin/circ in a scene: the trajectory is certified, a collision is named.

Oracles: the same motion planned without the scene (the scene only checks, so
the trajectory is the same) sampled at 2 kHz with ``Scene.in_collision``; the
path parameter from the closed-form projection onto the line; the pair from
``Scene.collisions`` at the reported configuration.
"""

from __future__ import annotations

import numpy as np
import pytest

from planner import PathInCollision, circ, lin
from robots import Box, Scene, Sphere, models
from robots.errors import InvalidArgument

Q0 = np.array([0.0, -1.6, 1.6, -1.57, -1.57, 0.0])
RATE = 2000.0  # Hz, dense re-check


def _translate(T: np.ndarray, d) -> np.ndarray:
    out = T.copy()
    out[:3, 3] += d
    return out


def _at(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _dense(traj, rate: float = RATE):
    t = np.linspace(0.0, traj.duration, int(np.ceil(traj.duration * rate)) + 1)
    return t, traj.sample(t)[0]


def test_lin_through_a_ball_names_pair_s_and_time(ur5):
    T0 = ur5.fk(Q0)
    T1 = _translate(T0, [0.0, 0.25, 0.0])
    scene = Scene(ur5)
    scene.add(Sphere(0.03), _at(0.5 * (T0[:3, 3] + T1[:3, 3])), name="ball")
    with pytest.raises(PathInCollision) as info:
        lin(ur5, Q0, T1, scene=scene)
    e = info.value
    assert e.stage == "lin"
    assert ("ball" in e.pairs[0]) and e.pairs == scene.collisions(e.q)
    assert "ball" in str(e) and f"s = {e.s:.4f}" in str(e)
    # s is the tool's position on the line (closed-form projection)
    p0, p1 = T0[:3, 3], T1[:3, 3]
    p = ur5.fk(e.q)[:3, 3]
    s_proj = float((p - p0) @ (p1 - p0) / ((p1 - p0) @ (p1 - p0)))
    assert abs(e.s - s_proj) < 1e-4
    assert 0.0 < e.s < 0.5
    # the same trajectory without the scene: the first colliding 2 kHz sample
    traj = lin(ur5, Q0, T1)
    t, Q = _dense(traj)
    hit = np.array([scene.in_collision(q) for q in Q])
    first = int(np.argmax(hit))
    assert hit.any() and not hit[:first].any()
    assert t[first] - 1.0 / RATE - 1e-6 <= e.time <= t[first] + 1e-6
    # the reported configuration is the trajectory's at the reported time
    q_t = traj.sample(e.time)[0]
    assert np.abs(q_t - e.q).max() < 1e-3


def test_free_lin_passes_and_dense_samples_are_free(ur5):
    T0 = ur5.fk(Q0)
    T1 = _translate(T0, [0.0, 0.25, 0.0])
    scene = Scene(ur5)
    # a ball 5 cm below the tool's link and a table below the robot
    mid = 0.5 * (T0[:3, 3] + T1[:3, 3])
    scene.add(Sphere(0.03), _at(mid + [0.0, 0.0, -0.12]), name="b")
    scene.add(Box((2.0, 2.0, 0.04)), _at([0, 0, -0.03]), name="table")
    traj = lin(ur5, Q0, T1, scene=scene)
    ref = lin(ur5, Q0, T1)
    assert traj.duration == pytest.approx(ref.duration, rel=1e-12)
    t, Q = _dense(traj)
    d = np.array([scene.distance(q) for q in Q])
    assert d.min() > 0.0
    rep = traj.metadata["scene"]
    assert rep["samples"] >= 2 and rep["chord_bound"] == 5e-5
    assert rep["min_distance"] > 0.0
    # the reported smallest distance is a distance the path attains (within the
    # chord bound of the dense minimum, either side)
    assert abs(rep["min_distance"] - d.min()) < 5e-3


def test_circ_through_a_box_raises_and_free_circ_passes(ur5):
    T0 = ur5.fk(Q0)
    Tv = _translate(T0, [0.1, 0.1, 0.0])
    T1 = _translate(T0, [0.2, 0.0, 0.0])
    scene = Scene(ur5)
    traj = circ(ur5, Q0, Tv, T1, scene=scene)
    _, Q = _dense(traj)
    assert not any(scene.in_collision(q) for q in Q)
    scene.add(Box((0.04, 0.04, 0.04)), _at(Tv[:3, 3]), name="cube")
    with pytest.raises(PathInCollision) as info:
        circ(ur5, Q0, Tv, T1, scene=scene)
    e = info.value
    assert e.stage == "circ" and e.pairs == scene.collisions(e.q)
    assert any("cube" in pair for pair in e.pairs)
    assert 0.0 < e.s < 1.0 and 0.0 < e.time


def test_start_in_collision_raises_at_s_zero(ur5):
    T0 = ur5.fk(Q0)
    scene = Scene(ur5)
    scene.add(Sphere(0.02), _at(T0[:3, 3]), name="blob")
    with pytest.raises(PathInCollision) as info:
        lin(ur5, Q0, _translate(T0, [0, 0.1, 0]), scene=scene)
    assert info.value.s == pytest.approx(0.0, abs=1e-9)
    assert info.value.time == pytest.approx(0.0, abs=1e-9)


def test_scene_argument_checked(ur5):
    T1 = _translate(ur5.fk(Q0), [0, 0.1, 0])
    with pytest.raises(InvalidArgument, match="scene") as info:
        lin(ur5, Q0, T1, scene="table")
    assert info.value.argument == "scene"
    other = Scene(models.ur5())
    with pytest.raises(InvalidArgument, match="scene"):
        lin(ur5, Q0, T1, scene=other)


def test_lin_in_a_scene_is_timed_with_the_attached_payload(ur5):
    """A 5 kg part held in the scene: inverse dynamics of the payload robot at
    2 kHz stays within the torque limit; the empty-scene timing would not."""
    from planner import Limits

    T0 = ur5.fk(Q0)
    T1 = _translate(T0, [0.0, 0.0, 0.25])
    scene = Scene(ur5)
    scene.attach(Box((0.04, 0.04, 0.04)), _at([0, 0, 0.06]), name="part", mass=5.0)
    # fast joints, so that the torque limit is what binds
    limits = Limits(
        velocity=4 * ur5.vlim, acceleration=8 * ur5.alim, torque=0.6 * ur5.tau_lim
    )
    held = lin(ur5, Q0, T1, limits, scene=scene)
    empty = lin(ur5, Q0, T1, limits, scene=Scene(ur5))

    def worst(traj):
        t, _ = _dense(traj)
        Q, QD, QDD = traj.sample(t)
        tau = np.array(
            [scene.robot.inverse_dynamics(*x) for x in zip(Q, QD, QDD, strict=True)]
        )
        return float(np.max(np.abs(tau) / limits.torque))

    assert worst(held) <= 1 + 1e-6
    assert worst(empty) > 1.01
