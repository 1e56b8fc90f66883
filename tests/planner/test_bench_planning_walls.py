"""The planning benchmark's proof that some pairs have no path (shoulder walls)."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location(
        "bench_planning", ROOT / "benchmarks" / "bench_planning.py"
    )
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_planning"] = mod  # its dataclasses look themselves up
    spec.loader.exec_module(mod)
    yield mod
    del sys.modules["bench_planning"]


def test_every_configuration_inside_a_shoulder_wall_collides(bench):
    mesh = bench.MeshChecker(bench.SCENES["roboplan"])
    walls = bench.shoulder_walls(mesh)
    assert len(walls) == 1
    lo, hi = walls[0]
    assert 0.0 < lo < 0.2 and 2.9 < hi < np.pi  # the upper arm below the plate
    model, gm = mesh.model, mesh.gm
    data, gdata = model.createData(), pin.GeometryData(gm)
    rng = np.random.default_rng(0)
    q_lo, q_hi = model.lowerPositionLimit, model.upperPositionLimit
    for _ in range(1500):  # oracle: pinocchio's exact test on the meshes
        q = rng.uniform(q_lo, q_hi)
        q[1] = rng.uniform(lo, hi)
        assert pin.computeCollisions(model, data, gm, gdata, q, True)
    # just outside the wall the arm can be free (the wall is not the whole range)
    q = np.array([-0.8651, -0.5187, 0.2602, -2.4340, -0.5847, -3.1397])  # pair 3
    assert q[1] < lo and not pin.computeCollisions(model, data, gm, gdata, q, True)


def test_pairs_on_either_side_of_a_wall_are_separated(bench):
    walls = [(0.07, 3.07)]
    lim = (-np.pi, np.pi)
    # roboplan-scene pairs 4 and 24 of the benchmark (their q2 at start, goal)
    for qa2, qb2 in ((3.0915, -1.1775), (3.1388, -0.3880)):
        qa, qb = np.zeros(6), np.zeros(6)
        qa[1], qb[1] = qa2, qb2
        assert bench.separated(qa, qb, walls, lim)
        assert bench.separated(qb, qa, walls, lim)
    qa, qb = np.zeros(6), np.zeros(6)
    qa[1], qb[1] = -1.0, 0.05  # both on the same side
    assert not bench.separated(qa, qb, walls, lim)
    # joints that can go round the other way are never separated
    qa[1], qb[1] = 3.1, -1.0
    assert not bench.separated(qa, qb, walls, (-2 * np.pi, 2 * np.pi))
