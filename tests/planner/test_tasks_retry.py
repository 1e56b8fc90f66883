"""pick_and_place redoes an approach whose IK solution cannot start the line.

A redundant arm (Baxter's left arm, 7 joints, from example-robot-data) can reach
the pose above the place pose with a joint on its bound, from where the 3 cm
line down leaves the joint limits. The task then solves the place pose first
and the pose above it from there, and follows the line from that solution.
Oracles: forward kinematics of the sampled trajectory (the tool on the straight
lines, the stage ends at the poses) and the joint limits at dense samples.
"""

from __future__ import annotations

import numpy as np
import pytest

from planner import pick_and_place
from planner.tasks import offset_along_tool_z
from tests.robots.erd import baxter_left_arm

# the seeded case in which the transfer IK put joint 2 on its bound (it failed)
Q_START = [-0.9286, -1.4148, 1.8295, 1.5279, -0.9746, 0.1186, 1.7406]
Q_PICK = [-0.1938, -1.3674, 1.3122, 1.8103, -1.3223, 0.3212, -0.8878]
Q_PLACE = [0.6616, -1.0662, 1.3598, 1.2922, 0.8272, 0.3385, -0.675]


@pytest.fixture(scope="module")
def baxter():
    return baxter_left_arm()


def _distance_to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    u = (b - a) / np.linalg.norm(b - a)
    rel = p - a
    return np.linalg.norm(rel - np.outer(rel @ u, u), axis=1)


def test_baxter_pick_and_place_redoes_the_transfer_onto_a_followable_branch(baxter):
    T_pick, T_place = baxter.fk(np.array(Q_PICK)), baxter.fk(np.array(Q_PLACE))
    traj = pick_and_place(baxter, T_pick, T_place, q_start=Q_START, approach=0.03)
    labels = [s.label for s in traj.segments]
    assert labels == ["approach", "descend", "lift", "transfer", "lower", "retreat"]
    seg = {s.label: s for s in traj.segments}
    above_place = offset_along_tool_z(T_place, -0.03)
    t = np.linspace(seg["lower"].start, seg["lower"].end, 400)
    Q = traj.sample(t)[0]
    P = np.array([baxter.fk(q)[:3, 3] for q in Q])
    # the lower stage is the straight line from above the place pose down to it
    assert _distance_to_segment(P, above_place[:3, 3], T_place[:3, 3]).max() < 1e-4
    np.testing.assert_allclose(P[0], above_place[:3, 3], atol=1e-6)
    np.testing.assert_allclose(baxter.fk(Q[-1]), T_place, atol=1e-6)
    # every stage within the joint limits (dense samples of the whole motion)
    Q_all = traj.sample(np.linspace(0.0, traj.duration, 4000))[0]
    lo, hi = baxter.qlim[:, 0], baxter.qlim[:, 1]
    assert (Q_all >= lo - 1e-9).all() and (Q_all <= hi + 1e-9).all()
    # the grasp and release events sit at the ends of descend and lower
    ev = {e.name: e.time for e in traj.events}
    assert ev["grasp"] == pytest.approx(seg["descend"].end)
    assert ev["release"] == pytest.approx(seg["lower"].end)
